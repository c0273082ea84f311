// RunRegister: the stage from a manifest on disk to its output folder.
#include <algorithm>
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
#include "register/valid_masks.h"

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

// The encoding tag a registered image carries: the originals' own, where the format can say it
// (a heuristic's verdict or an assumption is in capture.json, never laundered into tags).
std::optional<Encoding> TagFor(const fs::path& target, const Encoding& encoding) {
  if (encoding.source.rfind("file tags", 0) != 0) return std::nullopt;
  const std::string ext = LowerExtension(target);
  if (ext == ".png") return encoding;
  if ((ext == ".jpg" || ext == ".jpeg") && encoding.transfer == Transfer::kSrgb) return encoding;
  return std::nullopt;
}

// Resamples one original onto the reference and writes it under its own name, same depth.
void WriteRegistered(const ImageRegistration& r, const cv::Mat& decoded, const fs::path& target,
                     int flags, const Encoding& encoding) {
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
  ImageWriteOptions options;
  options.jpeg_quality = kJpegQuality;
  options.encoding_tag = TagFor(target, encoding);
  if (ext == ".exr") WriteExrImage(target, out, false);
  else
    WriteImageAtomic(target, out, options);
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
          WriteRegistered(
              im, result.originals.empty() ? cv::Mat() : result.originals[static_cast<size_t>(k)],
              dir / im.path.filename(), flags, result.summary.encoding);
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex);
        if (static_cast<size_t>(k) < bad_index) bad_index = static_cast<size_t>(k), bad = e.what();
      }
      progress.Advance();
    }
  });
  if (!bad.empty()) throw InputError(bad);
}
// DIR/masks/NAME (NAME.png for images that are not PNGs): one name per image, as in images/.
fs::path MaskName(const fs::path& image) {
  const std::string name = image.filename().string();
  return LowerExtension(image) == ".png" ? name : name + ".png";
}

bool InCapture(const ImageRegistration& im, bool keep_flagged) {
  return im.status != RegisterStatus::kFailed &&
         (im.status != RegisterStatus::kSuspect || keep_flagged);
}

// Every registered image's validity mask (reg::ValidInReference) into dir, their share of the
// frame, their common part over the registered capture's images (valid_common.png beside dir),
// and copies at the working scale for the overlays. An image whose mask leaves nothing valid
// becomes suspect (the fit refuses such a mask).
void WriteMasks(RegisterResult& result, const fs::path& dir, const RegisterOptions& o) {
  EnsureDirectory(dir);
  const size_t n = result.images.size();
  const reg::KernelSupport support = reg::SupportOf(o.interpolation);
  cv::Mat static_full;
  if (!result.static_region.empty())
    cv::resize(result.static_region, static_full, result.size, 0, 0, cv::INTER_NEAREST);
  const cv::Size work = result.working.empty() || result.working.front().empty()
                            ? result.size
                            : result.working.front().size();
  result.valid_working.assign(n, cv::Mat());
  cv::Mat common(result.size, CV_8U, cv::Scalar(255));
  std::mutex mutex;
  Progress progress("register: masks", static_cast<long>(n), o.quiet);
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& r) {
    for (int k = r.start; k < r.end; ++k) {
      ImageRegistration& im = result.images[static_cast<size_t>(k)];
      if (im.status == RegisterStatus::kFailed) continue;
      const cv::Mat own =
          result.input_masks.empty() ? cv::Mat() : result.input_masks[static_cast<size_t>(k)];
      const cv::Mat source =
          reg::SourceValidity(own, static_full, o.disc, im.reference_from_image, result.size);
      const cv::Mat valid =
          reg::ValidInReference(source, result.size, result.size, im.reference_from_image, support);
      const fs::path path = dir / MaskName(im.path);
      WriteImageAtomic(path, valid);
      im.valid_mask = fs::absolute(path);
      const int count = cv::countNonZero(valid);
      im.valid_fraction = count / static_cast<double>(valid.total());
      cv::Mat small = valid;
      if (work != result.size) {
        cv::resize(valid, small, work, 0, 0, cv::INTER_AREA);
        small = small > 250;  // Every full pixel in it valid, near enough for a picture.
      }
      result.valid_working[static_cast<size_t>(k)] = small;
      std::lock_guard lock(mutex);
      if (count > 0 && InCapture(im, o.keep_flagged)) common &= valid;
      progress.Advance();
    }
  });
  RegisterSummary& s = result.summary;
  std::vector<double> fractions;
  for (ImageRegistration& im : result.images) {
    if (im.status != RegisterStatus::kFailed && im.valid_fraction == 0) {
      --(im.status == RegisterStatus::kOk         ? s.ok
         : im.status == RegisterStatus::kFallback ? s.fallback
                                                  : s.suspect);
      ++s.suspect;
      im.status = RegisterStatus::kSuspect;
      im.reason += std::string(im.reason.empty() ? "" : "; ") +
                   "no pixel of it is valid in the reference frame (beyond its frame, static or "
                   "outside --disc)";
    }
    if (InCapture(im, o.keep_flagged)) fractions.push_back(im.valid_fraction);
  }
  WriteImageAtomic(dir.parent_path() / "valid_common.png", common);
  if (!fractions.empty()) {
    s.valid_fraction_min = *std::min_element(fractions.begin(), fractions.end());
    double total = 0;
    for (double f : fractions) total += f;
    s.valid_fraction_mean = total / static_cast<double>(fractions.size());
    s.valid_fraction_common = cv::countNonZero(common) / static_cast<double>(common.total());
  }
  if (s.valid_fraction_common == 0 && !fractions.empty())
    s.warnings.push_back("no pixel is valid in every registered image (" +
                         (dir.parent_path() / "valid_common.png").string() + " is empty)");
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
  s.seconds_write = std::chrono::duration<double>(Clock::now() - t).count();
  t = Clock::now();
  WriteMasks(result, out_dir / "masks", options);
  s.seconds_masks += std::chrono::duration<double>(Clock::now() - t).count();
  t = Clock::now();
  WriteCapture(out_dir / "capture.json",
               RegisteredCapture(capture, result, out_dir, options.keep_flagged));
  s.seconds_write += std::chrono::duration<double>(Clock::now() - t).count();
  t = Clock::now();
  if (options.overlays) reg::WriteOverlays(out_dir / "overlays", result, options.quiet);
  s.seconds_overlays = std::chrono::duration<double>(Clock::now() - t).count();
  s.seconds_total += s.seconds_write + s.seconds_masks + s.seconds_overlays;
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
