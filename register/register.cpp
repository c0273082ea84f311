// RegisterImages: reads the images, runs the methods in order (steps.h) and returns transforms
// in full-size pixels.
#include "register/register.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "capture/codecs/image_io.h"
#include "capture/valid_mask.h"
#include "register/relit.h"
#include "register/steps.h"
#include "register/transform.h"

namespace ptm {
namespace {
using Clock = std::chrono::steady_clock;

std::string SizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

// Decodes every image once (in parallel) into its working grey; checks sizes and types against
// the reference.
void ReadWorking(reg::Work& w) {
  const std::vector<CaptureImage>& in = w.capture->images;
  const size_t n = in.size(), ref = static_cast<size_t>(w.reference);
  const cv::Mat first = ReadImage(in[ref].path);
  w.size = first.size();
  w.encoded = first.depth() == CV_8U || first.depth() == CV_16U;
  w.scale = reg::WorkingScale(w.size, w.options->work_size);
  w.feature_scale = w.options->feature_size > 0
                        ? std::min(1.0, w.options->feature_size / (w.scale * std::max(w.size.width, w.size.height)))
                        : 1.0;
  const double bytes = static_cast<double>(first.total() * first.elemSize()) * static_cast<double>(n);
  const bool keep = bytes <= w.options->keep_decoded_mb * 1048576.0;
  if (keep) w.originals.resize(n);
  reg::DecideEncodingBeforeReading(w, first.depth());
  // The images' own validity masks, checked before any work (a capture-wide one read once).
  w.input_masks.resize(n);
  const cv::Mat shared =
      w.capture->valid_mask.empty() ? cv::Mat() : ReadValidMask(w.capture->valid_mask, w.size);
  std::mutex mutex;
  size_t bad_index = n;
  std::string bad;
  Progress progress("register: read", static_cast<long>(n), w.options->quiet);
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& r) {
    for (int k = r.start; k < r.end; ++k) {
      const size_t i = static_cast<size_t>(k);
      std::string problem;
      try {
        const cv::Mat image = i == ref ? first : ReadImage(in[i].path);
        if (image.size() != w.size)
          problem = in[i].path.string() + ": size " + SizeText(image.size()) + " differs from the reference " +
                    in[ref].path.filename().string() + " (" + SizeText(w.size) +
                    "); every image of a capture must have one size";
        else if (image.type() != first.type())
          problem = in[i].path.string() + ": depth or channel count differs from the reference " +
                    in[ref].path.filename().string();
        else {
          w.grey[i] =
              reg::ToWorkingGrey(image, w.scale, w.greys_decoded ? w.encoding : Encoding::Linear());
          const CaptureImage& c = in[i];
          w.input_masks[i] = c.valid_mask.empty() ? shared : ReadValidMask(c.valid_mask, w.size);
          if (keep) w.originals[i] = image;
          if (w.methods.features) w.feature_images[i] = reg::FeatureImages(image, w.scale * w.feature_scale);
        }
      } catch (const InputError& e) {
        problem = e.what();
      }
      if (!problem.empty()) {
        std::lock_guard lock(mutex);
        if (i < bad_index) bad_index = i, bad = problem;
      }
      progress.Advance();
    }
  });
  if (!bad.empty()) throw InputError(bad);
}

std::string FormatPx(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", v);
  return text;
}

// The user's mask and disc at the working scale (255: use).
cv::Mat WorkingMask(const reg::Work& w) {
  const cv::Size work = w.grey.front().size();
  cv::Mat use(work, CV_8U, cv::Scalar(255));
  if (const std::optional<reg::Disc>& disc = w.options->disc) {
    const Eigen::Vector2d& c = disc->center_px;
    // A usage error (exit 1), found once the reference's size is known, before anything is written.
    if (!(c.x() >= 0 && c.y() >= 0 && c.x() <= w.size.width - 1 && c.y() <= w.size.height - 1))
      throw UsageError(
          "--disc centre (" + FormatPx(c.x()) + ", " + FormatPx(c.y()) +
          ") lies outside the reference image " +
          w.capture->images[static_cast<size_t>(w.reference)].path.filename().string() + " (" +
          SizeText(w.size) + ")");
    const reg::Disc scaled{{w.scale * (c.x() + 0.5) - 0.5, w.scale * (c.y() + 0.5) - 0.5},
                           w.scale * disc->radius_px};
    use = reg::DiscMask(scaled, work);
  }
  if (w.options->mask.empty()) return use;
  const cv::Mat m = ReadImage(w.options->mask);
  if (m.size() != w.size)
    throw InputError(w.options->mask.string(), "mask is " + SizeText(m.size()) +
                                                   " but the images are " + SizeText(w.size));
  cv::Mat grey, small;
  if (m.channels() == 3) cv::cvtColor(m, grey, cv::COLOR_BGR2GRAY);
  else grey = m;
  cv::resize(grey > 0, small, work, 0, 0, cv::INTER_AREA);
  return (small > 127) & use;
}

void CheckTextures(reg::Work& w) {
  std::vector<reg::TextureCheck> checks(w.grey.size());
  cv::parallel_for_(cv::Range(0, static_cast<int>(w.grey.size())), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i)
      checks[static_cast<size_t>(i)] =
          reg::CheckTexture(w.grey[static_cast<size_t>(i)], w.mask, w.options->min_contrast);
  });
  for (size_t i = 0; i < w.grey.size(); ++i) {
    const reg::TextureCheck& t = checks[i];
    if (t.ok) continue;
    if (static_cast<int>(i) == w.reference)
      throw InputError(w.capture->images[i].path.string(),
                       "the reference image cannot be registered to: " + t.reason +
                           " (choose another with --reference)");
    w.Fail(i, t.reason);
  }
}

void Finish(reg::Work& w, RegisterResult* result) {
  const double s = w.scale;
  RegisterSummary& sum = result->summary;
  for (size_t i = 0; i < w.images.size(); ++i) {
    ImageRegistration& im = w.images[i];
    im.reference_from_image = reg::ScaleTransform(w.transform[i], 1 / s);
    if (w.methods.turntable || (w.methods.nominal && w.capture->kind == CaptureKind::kTurntable))
      im.turntable_deg = w.angle_deg[i];
    else if (w.capture->kind == CaptureKind::kTurntable)
      im.turntable_deg = reg::RotationDeg(im.reference_from_image);
    if (im.method.empty()) {
      for (const std::string& p : w.parts[i]) im.method += (im.method.empty() ? "" : "+") + p;
      if (im.method.empty()) im.method = im.status == RegisterStatus::kFailed ? "none" : "identity";
    }
    if (static_cast<int>(i) == w.reference) im.method = "reference";
    for (cv::Point2f& p : im.inliers_image_px) p = (p + cv::Point2f(0.5f, 0.5f)) / s - cv::Point2f(0.5f, 0.5f);
    for (cv::Point2f& p : im.inliers_reference_px) p = (p + cv::Point2f(0.5f, 0.5f)) / s - cv::Point2f(0.5f, 0.5f);
    ++(im.status == RegisterStatus::kOk         ? sum.ok
       : im.status == RegisterStatus::kFallback ? sum.fallback
       : im.status == RegisterStatus::kSuspect  ? sum.suspect
                                                : sum.failed);
  }
  sum.images = static_cast<int>(w.images.size());
  sum.reference = w.reference;
  sum.methods = w.methods.Describe();
  sum.working_scale = s;
  if (w.methods.turntable || w.methods.nominal)
    sum.center_px = Eigen::Vector2d((w.center.x() + 0.5) / s - 0.5, (w.center.y() + 0.5) / s - 0.5);
  sum.relit_iterations = w.relit_iterations;
  sum.relit_last_update_px = w.relit_last_update_px;
  sum.static_fraction = w.static_fraction;
  if (!w.still.empty())
    sum.static_fraction_masks = cv::countNonZero(w.still) / static_cast<double>(w.still.total());
  // The static region for the masks is the masks' cost, not the estimation's.
  sum.seconds_masks = w.seconds_still;
  sum.seconds_relit -= w.seconds_still;
  sum.turntable_report = w.turntable_report;
  sum.search_report = w.search_report;
  sum.input = w.encoding.Name();
  sum.encoding = w.encoding;
  sum.encoding_report = w.encoding_report;
  sum.warnings = std::move(w.warnings);
  result->input_masks = std::move(w.input_masks);
  result->static_region = std::move(w.still);
  result->size = w.size;
  result->images = std::move(w.images);
  result->working = std::move(w.grey);
  result->originals = std::move(w.originals);
  w.feature_images.clear();
  result->predictions = std::move(w.predictions);
}
}  // namespace

std::string ToString(RegisterStatus status) {
  switch (status) {
    case RegisterStatus::kOk: return "ok";
    case RegisterStatus::kFallback: return "fallback";
    case RegisterStatus::kSuspect: return "suspect";
    case RegisterStatus::kFailed: return "failed";
  }
  return "failed";
}

bool ParseRegisterStatus(const std::string& text, RegisterStatus* status) {
  for (RegisterStatus s : {RegisterStatus::kOk, RegisterStatus::kFallback, RegisterStatus::kSuspect,
                           RegisterStatus::kFailed})
    if (text == ToString(s)) return *status = s, true;
  return false;
}

void RegisterOptions::Check() const {
  reg::CheckFeatureOptions(features);
  reg::CheckTurntableOptions(turntable);
  reg::RelitBasis basis;
  if (!reg::ParseRelitBasis(relit_basis, &basis))
    throw UsageError("--relit-basis '" + relit_basis + "': robust, linear or quadratic");
  if (reference < 0) throw UsageError("--reference must not be negative");
  if (ecc.pyramid_levels < 1 || ecc.pyramid_levels > 8 || relit_levels < 1 || relit_levels > 8)
    throw UsageError("--levels and --relit-levels must be 1..8");
  if (ecc.iterations < 1) throw UsageError("--ecc-iterations must be at least 1");
  if (!(ecc.epsilon > 0)) throw UsageError("--ecc-epsilon must be positive");
  if (ecc.smoothing < 1 || ecc.smoothing % 2 == 0) throw UsageError("--ecc-smoothing must be odd");
  if (relit_align != "gn" && relit_align != "ecc")
    throw UsageError("--relit-align '" + relit_align + "': gn or ecc");
  if (relit_steps < 1) throw UsageError("--relit-steps must be at least 1");
  if (relit_iterations < 1) throw UsageError("--relit-iterations must be at least 1");
  if (!(relit_tolerance_px > 0)) throw UsageError("--relit-tolerance must be positive");
  if (!(outlier_sigmas > 0)) throw UsageError("--outlier-sigmas must be positive");
  if (work_size != 0 && work_size < 64) throw UsageError("--work-size must be 0 or at least 64");
  if (feature_size != 0 && feature_size < 64)
    throw UsageError("--feature-size must be 0 or at least 64");
  if (relit_fine_iterations < 1) throw UsageError("--relit-fine-iterations must be at least 1");
  if (!(min_contrast >= 0)) throw UsageError("--min-contrast must not be negative");
  if (!(max_nominal_gap_deg > 0)) throw UsageError("--max-nominal-gap must be positive");
  if (!(max_ecc_jump_px > 0)) throw UsageError("--max-ecc-jump must be positive");
  if (interpolation != "linear" && interpolation != "cubic" && interpolation != "lanczos")
    throw UsageError("--interpolation '" + interpolation + "': linear, cubic or lanczos");
  if (threads < 0) throw UsageError("--threads must not be negative");
  Encoding parsed;
  if (encoding != "auto" && !ParseEncoding(encoding, &parsed))
    throw UsageError("--encoding '" + encoding +
                     "': auto, srgb, linear or 'gamma G' (G in (0.2, 5])");
  if (disc && !(std::isfinite(disc->center_px.x()) && std::isfinite(disc->center_px.y()) &&
                disc->radius_px >= 1 && std::isfinite(disc->radius_px)))
    throw UsageError("--disc: give x,y,r in reference pixels, r at least 1");
  if (keep_decoded_mb < 0) throw UsageError("--keep-decoded must not be negative");
  if (!(outlier_residuals > 0)) throw UsageError("--outlier-residuals must be positive");
  if (!(max_model_residual_px > 0)) throw UsageError("--max-model-residual must be positive");
  if (!(min_ok_fraction >= 0 && min_ok_fraction <= 1))
    throw UsageError("--min-ok-fraction must be in [0, 1]");
}

RegisterResult RegisterImages(const Capture& capture, const RegisterOptions& o) {
  o.Check();
  // --threads: OpenCV's pool for the duration (restored after, also on an exception).
  struct ThreadGuard {
    int before = cv::getNumThreads();
    explicit ThreadGuard(int threads) { if (threads > 0) cv::setNumThreads(threads); }
    ~ThreadGuard() { cv::setNumThreads(before); }
  } guard(o.threads);
  const auto start = Clock::now();
  if (o.reference >= static_cast<int>(capture.images.size()))
    throw UsageError("--reference " + std::to_string(o.reference) + ": the capture has " +
                     std::to_string(capture.images.size()) + " images");
  reg::Work w;
  w.capture = &capture;
  w.options = &o;
  w.methods = reg::ResolveMethods(o.methods, capture.kind);
  w.reference = o.reference;
  const size_t n = capture.images.size();
  w.grey.resize(n), w.feature_images.resize(n), w.images.resize(n), w.parts.resize(n), w.matches.resize(n), w.ecc.resize(n);
  w.transform.assign(n, cv::Matx33d::eye());
  w.has_estimate.assign(n, false);
  w.angle_deg.assign(n, 0);
  for (size_t i = 0; i < n; ++i) w.images[i].path = capture.images[i].path;
  RegisterResult result;
  RegisterSummary& sum = result.summary;
  ReadWorking(w);
  sum.seconds_read = SecondsSince(start);
  w.mask = WorkingMask(w);
  w.center = o.center_px ? Eigen::Vector2d(w.scale * (o.center_px->x() + 0.5) - 0.5,
                                           w.scale * (o.center_px->y() + 0.5) - 0.5)
                         : Eigen::Vector2d((w.grey[0].cols - 1) / 2.0, (w.grey[0].rows - 1) / 2.0);
  w.center_known = o.center_px.has_value();
  CheckTextures(w);
  w.has_estimate[static_cast<size_t>(w.reference)] = true;
  if (capture.kind == CaptureKind::kTurntable) StartNominal(w);
  auto t = Clock::now();
  if (w.methods.search) RunAngleSearch(w);
  sum.seconds_search = SecondsSince(t), t = Clock::now();
  if (w.methods.features) RunFeatures(w);
  sum.seconds_features = SecondsSince(t), t = Clock::now();
  if (w.methods.ecc) RunPairwiseEcc(w);
  sum.seconds_ecc = SecondsSince(t), t = Clock::now();
  if (w.methods.turntable) RunTurntable(w);
  sum.seconds_turntable = SecondsSince(t), t = Clock::now();
  for (size_t i = 0; i < n; ++i)
    if (w.Active(i) && !w.has_estimate[i])
      w.Fail(i, w.images[i].notes.empty() ? "no method placed this image" : w.images[i].notes);
  ChooseEncoding(w);  // After alignment: the Lambertian test needs the images aligned.
  if (w.methods.relit) RunRelit(w);
  else SelfCheck(w, {});  // What can be checked without the relit model's predictions.
  sum.seconds_relit = SecondsSince(t);
  Finish(w, &result);
  if (!w.methods.relit)
    sum.unchecked_note =
        "without the relit method no image was checked against its prediction: ok only says that "
        "the methods asked for converged" +
        std::string(w.methods.turntable ? " and agreed with the turntable model" : "");
  sum.seconds_total = SecondsSince(start);
  return result;
}

}  // namespace ptm
