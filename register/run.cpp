// RunRegister: the stage from a manifest on disk to its output folder.
#include <chrono>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "capture/codecs/image_io.h"
#include "capture/manifest.h"
#include "register/overlays.h"
#include "register/register.h"
#include "register/registration_io.h"

namespace ptm {
namespace fs = std::filesystem;
namespace {
using Clock = std::chrono::steady_clock;
constexpr int kJpegQuality = 95;  // Registered JPEGs are re-encoded (resampling changes them).

int InterpolationFlag(const std::string& name) {
  if (name == "linear") return cv::INTER_LINEAR;
  if (name == "lanczos") return cv::INTER_LANCZOS4;
  return cv::INTER_CUBIC;
}

// Two originals with one file name would overwrite each other in DIR/images.
void CheckDistinctNames(const Capture& capture, const fs::path& capture_path) {
  std::map<std::string, fs::path> seen;
  for (const CaptureImage& im : capture.images) {
    const auto [it, inserted] = seen.emplace(im.path.filename().string(), im.path);
    if (!inserted)
      throw InputError(capture_path.string(), "two images share the file name " +
                                                  im.path.filename().string() + " (" +
                                                  it->second.string() + ", " + im.path.string() +
                                                  "); registered images are written by name");
  }
}

// Resamples one original onto the reference and writes it under its own name, same depth.
void WriteRegistered(const ImageRegistration& r, const cv::Mat& decoded, const fs::path& target,
                     int flags) {
  const cv::Mat image = decoded.empty() ? ReadImage(r.path) : decoded;
  cv::Mat out;
  const cv::Matx33d& m = r.reference_from_image;
  const bool affine = m(2, 0) == 0 && m(2, 1) == 0 && m(2, 2) == 1;
  if (affine)
    cv::warpAffine(image, out, cv::Mat(m.get_minor<2, 3>(0, 0)), image.size(), flags,
                   cv::BORDER_CONSTANT, cv::Scalar::all(0));
  else
    cv::warpPerspective(image, out, cv::Mat(m), image.size(), flags, cv::BORDER_CONSTANT,
                        cv::Scalar::all(0));
  const std::string ext = LowerExtension(target);
  if (ext == ".exr") WriteExrImage(target, out, false);
  else if (ext == ".jpg" || ext == ".jpeg")
    WriteImageAtomic(target, out, kJpegQuality);
  else WriteImageAtomic(target, out);
}

void WriteImages(const RegisterResult& result, const fs::path& dir, const RegisterOptions& o) {
  EnsureDirectory(dir);
  const int flags = InterpolationFlag(o.interpolation);
  std::mutex mutex;
  size_t bad_index = result.images.size();
  std::string bad;
  Progress progress("register: write", static_cast<long>(result.images.size()), o.quiet);
  cv::parallel_for_(cv::Range(0, static_cast<int>(result.images.size())), [&](const cv::Range& r) {
    for (int k = r.start; k < r.end; ++k) {
      const ImageRegistration& im = result.images[static_cast<size_t>(k)];
      try {
        if (im.status != RegisterStatus::kFailed)
          WriteRegistered(im, result.originals.empty() ? cv::Mat() : result.originals[static_cast<size_t>(k)],
                          dir / im.path.filename(), flags);
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex);
        if (static_cast<size_t>(k) < bad_index) bad_index = static_cast<size_t>(k), bad = e.what();
      }
      progress.Advance();
    }
  });
  if (!bad.empty()) throw InputError(bad);
}
}  // namespace

RegisterSummary RunRegister(const fs::path& capture_path, const fs::path& out_dir,
                            const RegisterOptions& options, RegisterResult* result_out) {
  options.Check();
  const Capture capture = ReadCapture(capture_path);
  CheckDistinctNames(capture, capture_path);
  RegisterResult result = RegisterImages(capture, options);
  RegisterSummary& s = result.summary;
  auto t = Clock::now();
  WriteImages(result, out_dir / "images", options);
  result.originals.clear();
  WriteCapture(out_dir / "capture.json",
               RegisteredCapture(capture, result, out_dir, options.keep_flagged));
  s.seconds_write = std::chrono::duration<double>(Clock::now() - t).count();
  t = Clock::now();
  if (options.overlays) reg::WriteOverlays(out_dir / "overlays", result, options.quiet);
  s.seconds_overlays = std::chrono::duration<double>(Clock::now() - t).count();
  s.seconds_total += s.seconds_write + s.seconds_overlays;
  for (const ImageRegistration& im : result.images)
    if (im.status == RegisterStatus::kFailed)
      s.warnings.push_back(im.path.filename().string() + " failed: " + im.reason);
    else if (im.status == RegisterStatus::kSuspect)
      s.warnings.push_back(im.path.filename().string() + " is suspect" +
                           (options.keep_flagged ? " (kept: --keep-flagged): " : " (left out of capture.json): ") +
                           im.reason);
    else if (im.status == RegisterStatus::kFallback)
      s.warnings.push_back(im.path.filename().string() + " fell back: " + im.reason);
  // Last, so a registration.json on disk means the other files are complete.
  WriteFileAtomic(out_dir / "registration.json",
                  RegistrationJson(result, capture, capture_path, out_dir, options).dump(2) + "\n");
  const RegisterSummary summary = s;
  if (result_out) *result_out = std::move(result);
  return summary;
}

}  // namespace ptm
