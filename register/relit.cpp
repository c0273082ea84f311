#include "register/relit.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "register/align.h"
#include "register/transform.h"

namespace ptm::reg {
namespace {
constexpr int kGridSide = 3;            // Evidence points per side of the common region.
constexpr double kEvidenceSigmaPx = 0.1;  // Expected error of one relit ECC (working pixels).
constexpr int kMinCommonPixels = 100;   // Fewer pixels in common: nothing to register on.
// A pixel the model explains this much better unturned than turned is static background.
constexpr double kStaticRatio = 0.5;
constexpr int kInterpolation = cv::INTER_CUBIC;  // Linear measured 1.5x the error.
constexpr int kBandRows = 16;  // Rows resampled at a time by Sample (every image's band in cache).

// Pixels of the reference frame every active image covers (and the mask allows).
cv::Mat CommonFootprint(const std::vector<RelitImage>& images, const cv::Mat& mask) {
  cv::Mat valid = mask.clone();
  const cv::Mat ones(images.front().grey.size(), CV_8U, cv::Scalar(255));
  for (const RelitImage& im : images) {
    if (!im.active) continue;
    cv::Mat footprint;
    cv::warpAffine(ones, footprint, ToMat(im.reference_from_image, 2), mask.size(),
                   cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
    valid &= footprint;
  }
  // Cubic resampling reads two pixels beyond: keep away from the footprints' edges.
  cv::erode(valid, valid, cv::Mat(), cv::Point(-1, -1), 2);
  return valid;
}

// Evidence points: a grid over the bounding box of `valid`, in the reference frame.
std::vector<cv::Point2d> GridPoints(const cv::Mat& valid) {
  const cv::Rect box = cv::boundingRect(valid);
  std::vector<cv::Point2d> q;
  for (int a = 0; a < kGridSide; ++a)
    for (int b = 0; b < kGridSide; ++b)
      q.emplace_back(box.x + (box.width - 1) * (a + 0.5) / kGridSide,
                     box.y + (box.height - 1) * (b + 0.5) / kGridSide);
  return q;
}

cv::Matx33d Shift(double x, double y) { return {1, 0, x, 0, 1, y, 0, 0, 1}; }

// The pixel indices [begin, end) of `pixels` (raster order, as cv::findNonZero gives them) in
// each band of kBandRows rows from the first pixel's row.
std::vector<size_t> BandStarts(const std::vector<cv::Point>& pixels) {
  std::vector<size_t> starts{0};
  if (pixels.empty()) return starts;
  const int top = pixels.front().y;
  for (size_t q = 0; q < pixels.size(); ++q)
    while (pixels[q].y >= top + kBandRows * static_cast<int>(starts.size())) starts.push_back(q);
  starts.push_back(pixels.size());
  return starts;
}

// SamplePixels (relit.h). Band by band:
// the band of every image is resampled into a small buffer and the band's pixels gathered from
// those, so nothing is resampled outside the pixels' bounding box, and the samples are written
// in order (gathering from one whole-frame warp per image would stride through every pixel's
// row of samples once per image).
void SampleImpl(const std::vector<RelitImage>& images, const std::vector<size_t>& active,
                const std::vector<cv::Point>& pixels, SampleMatrix* samples) {
  const long m = static_cast<long>(active.size());
  SampleMatrix& y = *samples;
  y.resize(static_cast<long>(pixels.size()), m);
  if (pixels.empty()) return;
  int left = pixels.front().x, right = left;
  for (const cv::Point& q : pixels) left = std::min(left, q.x), right = std::max(right, q.x);
  const std::vector<size_t> starts = BandStarts(pixels);
  const int top = pixels.front().y, bands = static_cast<int>(starts.size()) - 1;
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    std::vector<cv::Mat> warped(static_cast<size_t>(m));
    for (int b = range.start; b < range.end; ++b) {
      const size_t first = starts[static_cast<size_t>(b)], last = starts[static_cast<size_t>(b) + 1];
      if (first == last) continue;
      const int y0 = top + b * kBandRows, rows = pixels[last - 1].y - y0 + 1;
      for (long k = 0; k < m; ++k) {
        const RelitImage& im = images[active[static_cast<size_t>(k)]];
        cv::warpAffine(im.grey, warped[static_cast<size_t>(k)],
                       ToMat(Shift(-left, -y0) * im.reference_from_image, 2),
                       cv::Size(right - left + 1, rows), kInterpolation, cv::BORDER_CONSTANT, 0);
      }
      for (size_t q = first; q < last; ++q) {
        float* row = y.row(static_cast<long>(q)).data();
        const int r = pixels[q].y - y0, c = pixels[q].x - left;
        for (long k = 0; k < m; ++k) row[k] = warped[static_cast<size_t>(k)].ptr<float>(r)[c];
      }
    }
  });
}

// The predictions and trusted masks (255 where the sample is used) as reference-frame images,
// one per active image, written into `pred` and `trusted` (reused when their size is right).
void ScatterPredictions(const SampleMatrix& pred, const UseMatrix& use,
                        const std::vector<cv::Point>& pixels, cv::Size size,
                        std::vector<cv::Mat>* pred_images, std::vector<cv::Mat>* trusted) {
  const size_t m = static_cast<size_t>(pred.cols());
  pred_images->resize(m), trusted->resize(m);
  for (size_t k = 0; k < m; ++k) {
    (*pred_images)[k].create(size, CV_32F), (*pred_images)[k].setTo(0);
    (*trusted)[k].create(size, CV_8U), (*trusted)[k].setTo(0);
  }
  const std::vector<size_t> starts = BandStarts(pixels);
  cv::parallel_for_(cv::Range(0, static_cast<int>(starts.size()) - 1), [&](const cv::Range& range) {
    for (size_t q = starts[static_cast<size_t>(range.start)]; q < starts[static_cast<size_t>(range.end)]; ++q) {
      const float* p = pred.row(static_cast<long>(q)).data();
      const uint8_t* u = use.row(static_cast<long>(q)).data();
      const cv::Point& at = pixels[q];
      for (size_t k = 0; k < m; ++k) {
        (*pred_images)[k].ptr<float>(at.y)[at.x] = p[k];
        (*trusted)[k].ptr<uint8_t>(at.y)[at.x] = u[k] ? 255 : 0;
      }
    }
  });
}

// Per pixel, the median over the images of |sample - prediction|.
cv::Mat MedianResidual(const std::vector<RelitImage>& images, const std::vector<size_t>& active,
                       const std::vector<cv::Point>& pixels, cv::Size size, const RelitOptions& o) {
  SampleMatrix y;
  SampleImpl(images, active, pixels, &y);
  std::vector<Eigen::Vector3d> lights;
  for (size_t i : active) {
    const double angle = RotationDeg(images[i].reference_from_image);
    lights.push_back(o.turn_lights ? RotateAboutZ(images[i].light, -angle) : images[i].light);
  }
  SampleMatrix pred;
  UseMatrix use;
  PredictOptions po;
  po.basis = o.basis;
  po.outlier_sigmas = o.outlier_sigmas;
  PredictSamples(y, lights, po, &pred, &use);
  cv::Mat out(size, CV_32F, cv::Scalar(0));
  std::vector<float> r(static_cast<size_t>(y.cols()));
  for (size_t q = 0; q < pixels.size(); ++q) {
    for (long k = 0; k < y.cols(); ++k)
      r[static_cast<size_t>(k)] = std::abs(y(static_cast<long>(q), k) - pred(static_cast<long>(q), k));
    std::nth_element(r.begin(), r.begin() + static_cast<long>(r.size() / 2), r.end());
    out.at<float>(pixels[q]) = r[r.size() / 2];
  }
  return out;
}

// Turntable mode: the refitted model from every converged image's evidence.
void RefitTurntable(std::vector<RelitImage>& images, const std::vector<size_t>& active,
                    const std::vector<EccResult>& ecc, const std::vector<cv::Point2d>& grid,
                    int reference, const RelitOptions& o, Eigen::Vector2d* center,
                    RelitSummary* summary) {
  std::vector<ModelEvidence> evidence;
  std::vector<double> angles(images.size(), 0);
  for (size_t i = 0; i < images.size(); ++i) angles[i] = images[i].angle_deg;
  for (size_t i : active) {
    if (!ecc[i].converged) continue;
    ModelEvidence e;
    e.image = static_cast<int>(i);
    e.sigma_px = kEvidenceSigmaPx;
    const cv::Matx33d image_from_model = ecc[i].reference_from_image.inv();
    for (const cv::Point2d& q : grid) e.p.push_back(Apply(image_from_model, q)), e.q.push_back(q);
    evidence.push_back(std::move(e));
  }
  const TurntableFit fit = FitTurntable(reference, *center, angles, {}, evidence, o.solve);
  *center = fit.center_px;
  summary->report = fit.report;
  for (size_t i : active) {
    images[i].angle_deg = fit.angles_deg[i];
    images[i].residual_px = fit.rms_px[i];
    images[i].reference_from_image = TurntableReferenceFromImage(images[i].angle_deg, *center);
  }
}

// Free mode: each image's transform, re-anchored on the reference's (the model frame drifts).
void RefitFree(std::vector<RelitImage>& images, const std::vector<size_t>& active,
               const std::vector<EccResult>& ecc, int reference) {
  const size_t r = static_cast<size_t>(reference);
  const cv::Matx33d reference_from_model =
      ecc[r].converged ? ecc[r].reference_from_image.inv() : cv::Matx33d::eye();
  for (size_t i : active)
    if (ecc[i].converged)
      images[i].reference_from_image = reference_from_model * ecc[i].reference_from_image;
  images[r].reference_from_image = cv::Matx33d::eye();
}
}  // namespace

cv::Mat StaticRegion(const std::vector<RelitImage>& images, const cv::Mat& mask,
                     const RelitOptions& o) {
  std::vector<size_t> active;
  for (size_t i = 0; i < images.size(); ++i)
    if (images[i].active) active.push_back(i);
  const cv::Size size = images.front().grey.size();
  const cv::Mat valid = CommonFootprint(images, mask);
  std::vector<cv::Point> pixels;
  cv::findNonZero(valid, pixels);
  cv::Mat none(size, CV_8U, cv::Scalar(0));
  if (static_cast<int>(pixels.size()) < kMinCommonPixels) return none;
  std::vector<RelitImage> unturned = images;
  for (RelitImage& im : unturned) im.reference_from_image = cv::Matx33d::eye();
  const cv::Mat turned = MedianResidual(images, active, pixels, size, o);
  const cv::Mat still = MedianResidual(unturned, active, pixels, size, o);
  cv::Mat region = (still < kStaticRatio * turned) & valid;
  // Specks are noise; a static region is large. Open, then grow a little over its edge.
  const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5));
  cv::morphologyEx(region, region, cv::MORPH_OPEN, disc);
  cv::dilate(region, region, disc);
  return region;
}

RelitSummary RefineRelit(std::vector<RelitImage>& images, int reference, const cv::Mat& mask,
                         Eigen::Vector2d center_px, const RelitOptions& o,
                         std::vector<cv::Mat>* predictions) {
  RelitSummary summary;
  const size_t n = images.size();
  const cv::Size size = images.front().grey.size();
  std::vector<size_t> active;
  for (size_t i = 0; i < n; ++i)
    if (images[i].active) active.push_back(i);
  // Reused from iteration to iteration (fresh pages are dear): samples, predictions, and the
  // predictions and trusted masks as images, one per active image.
  SampleMatrix y, pred;
  UseMatrix use;
  std::vector<cv::Mat> pred_images, trusted;
  size_t capacity = 0;
  PredictOptions po;
  po.basis = o.basis;
  po.outlier_sigmas = o.outlier_sigmas;
  EccOptions eo = o.ecc;
  eo.motion = o.turntable ? Motion::kEuclidean : o.ecc.motion;
  eo.smoothing = 1;
  eo.pyramid_levels = 1;
  const bool gauss_newton = o.gauss_newton && (eo.motion == Motion::kEuclidean ||
                                               eo.motion == Motion::kTranslation);
  AlignOptions ao;
  ao.rotation = eo.motion == Motion::kEuclidean;
  ao.steps = o.align_steps;
  ao.tolerance_px = 0.1 * o.tolerance_px;
  Progress progress("register: relit", static_cast<long>(o.iterations), o.quiet);
  for (int iteration = 0; iteration < o.iterations; ++iteration) {
    const cv::Mat valid = CommonFootprint(images, mask);
    std::vector<cv::Point> pixels;
    cv::findNonZero(valid, pixels);
    if (static_cast<int>(pixels.size()) < kMinCommonPixels)
      throw NumericalError("relit model: the images have almost no region in common");
    // Eigen reallocates the sample matrices on any change of size, and fresh memory is dear:
    // the count never shrinks within a level, the last pixel repeated (sampled, predicted and
    // written twice, to the same values).
    capacity = std::max(capacity, pixels.size());
    pixels.resize(capacity, pixels.back());
    SampleImpl(images, active, pixels, &y);
    std::vector<Eigen::Vector3d> lights;
    for (size_t i : active) {
      // Free motion of a turntable capture: the turn is the rotation of the transform.
      const double angle = o.turntable ? images[i].angle_deg : RotationDeg(images[i].reference_from_image);
      lights.push_back(o.turn_lights ? RotateAboutZ(images[i].light, -angle) : images[i].light);
    }
    PredictSamples(y, lights, po, &pred, &use);
    ScatterPredictions(pred, use, pixels, size, &pred_images, &trusted);

    std::vector<EccResult> ecc(n);
    cv::parallel_for_(cv::Range(0, static_cast<int>(active.size())), [&](const cv::Range& range) {
      for (int k = range.start; k < range.end; ++k) {
        const size_t i = active[static_cast<size_t>(k)];
        const cv::Mat& pred_image = pred_images[static_cast<size_t>(k)];
        cv::Mat& trust = trusted[static_cast<size_t>(k)];
        // Shadow and highlight edges blur into their neighbours: one pixel of margin.
        cv::erode(trust, trust, cv::Mat());
        if (gauss_newton) {
          const AlignResult a = AlignToPrediction(images[i].grey, pred_image, trust,
                                                  images[i].reference_from_image, ao);
          ecc[i].converged = a.converged, ecc[i].reason = a.reason, ecc[i].score = a.score;
          ecc[i].reference_from_image = a.reference_from_image;
        } else {
          ecc[i] = RunEcc(images[i].grey, pred_image, trust, images[i].reference_from_image, eo);
        }
      }
    });

    std::vector<cv::Matx33d> before(n);
    for (size_t i : active) {
      before[i] = images[i].reference_from_image;
      images[i].converged = ecc[i].converged;
      images[i].reason = ecc[i].reason;
      if (ecc[i].converged) images[i].score = ecc[i].score;
      ++images[i].iterations;
    }
    if (o.turntable)
      RefitTurntable(images, active, ecc, GridPoints(valid), reference, o, &center_px, &summary);
    else
      RefitFree(images, active, ecc, reference);
    summary.last_update_px = 0;
    for (size_t i : active) {
      images[i].last_move_px = CornerDisplacement(before[i], images[i].reference_from_image, size).max_px;
      summary.last_update_px = std::max(summary.last_update_px, images[i].last_move_px);
    }
    summary.iterations = iteration + 1;
    progress.Advance();
    if (summary.last_update_px < o.tolerance_px) break;
  }
  summary.center_px = center_px;
  if (predictions) {
    predictions->assign(n, cv::Mat());
    for (size_t k = 0; k < active.size() && k < pred_images.size(); ++k)
      (*predictions)[active[k]] = pred_images[k];
  }
  return summary;
}

void SamplePixels(const std::vector<RelitImage>& images, const std::vector<size_t>& active,
                  const std::vector<cv::Point>& pixels, SampleMatrix* samples) {
  SampleImpl(images, active, pixels, samples);
}

void SampleCommon(const std::vector<RelitImage>& images, const cv::Mat& mask, SampleMatrix* samples,
                  std::vector<Eigen::Vector3d>* lights) {
  std::vector<size_t> active;
  for (size_t i = 0; i < images.size(); ++i)
    if (images[i].active) active.push_back(i);
  std::vector<cv::Point> pixels;
  cv::findNonZero(CommonFootprint(images, mask), pixels);
  SampleImpl(images, active, pixels, samples);
  if (!lights) return;
  lights->clear();
  for (size_t i : active)
    lights->push_back(RotateAboutZ(images[i].light, -RotationDeg(images[i].reference_from_image)));
}

double LitCorrelation(const cv::Mat& grey, const cv::Matx33d& reference_from_image,
                      const cv::Mat& prediction, const cv::Mat& mask) {
  cv::Mat warped, footprint;
  cv::warpAffine(grey, warped, ToMat(reference_from_image, 2), prediction.size(), kInterpolation,
                 cv::BORDER_CONSTANT, 0);
  cv::warpAffine(cv::Mat(grey.size(), CV_8U, cv::Scalar(255)), footprint,
                 ToMat(reference_from_image, 2), prediction.size(), cv::INTER_NEAREST,
                 cv::BORDER_CONSTANT, 0);
  cv::erode(footprint, footprint, cv::Mat(), cv::Point(-1, -1), 2);
  cv::Mat use = footprint & (prediction > 0);
  if (!mask.empty()) use &= mask;
  const int count = cv::countNonZero(use);
  if (count < kMinCommonPixels) return -1;
  // Shadowed, in the prediction or in the image (a cast shadow the model does not predict):
  // below the dark share of the median over the region.
  const auto median = [&use](const cv::Mat& m) {
    std::vector<float> values;
    for (int r = 0; r < use.rows; ++r)
      for (int c = 0; c < use.cols; ++c)
        if (use.at<uint8_t>(r, c)) values.push_back(m.at<float>(r, c));
    std::nth_element(values.begin(), values.begin() + static_cast<long>(values.size() / 2), values.end());
    return values[values.size() / 2];
  };
  const double dark = PredictOptions().dark_fraction;
  const float lit_prediction = static_cast<float>(dark * median(prediction)),
              lit_image = static_cast<float>(dark * median(warped));
  use &= (prediction > lit_prediction) & (warped > lit_image);
  if (cv::countNonZero(use) < kMinCommonPixels) return -1;
  cv::Scalar mw, sw, mp, sp;
  cv::meanStdDev(warped, mw, sw, use);
  cv::meanStdDev(prediction, mp, sp, use);
  if (sw[0] <= 0 || sp[0] <= 0) return -1;
  cv::Mat a = warped - mw[0], b = prediction - mp[0];
  const double cov = cv::mean(a.mul(b), use)[0];
  return cov / (sw[0] * sp[0]);
}

std::vector<AngleTrial> TryAngles(const std::vector<RelitImage>& images, size_t which,
                                  const std::vector<double>& angles_deg, const cv::Mat& mask,
                                  const Eigen::Vector2d& center_px, const RelitOptions& o) {
  std::vector<size_t> active;
  size_t column = 0;
  for (size_t i = 0; i < images.size(); ++i)
    if (images[i].active) {
      if (i == which) column = active.size();
      active.push_back(i);
    }
  // The region the others have in common: the image tried covers it or leaves zeros there
  // (dark samples: not fitted, not trusted).
  std::vector<RelitImage> others = images;
  others[which].active = false;
  const cv::Mat valid = CommonFootprint(others, mask);
  std::vector<cv::Point> pixels;
  cv::findNonZero(valid, pixels);
  std::vector<AngleTrial> trials;
  if (static_cast<int>(pixels.size()) < kMinCommonPixels) return trials;
  SampleMatrix y, one, pred;
  UseMatrix use;
  SampleImpl(images, active, pixels, &y);
  std::vector<Eigen::Vector3d> lights;
  for (size_t i : active) {
    const double angle = o.turntable ? images[i].angle_deg : RotationDeg(images[i].reference_from_image);
    lights.push_back(o.turn_lights ? RotateAboutZ(images[i].light, -angle) : images[i].light);
  }
  PredictOptions po;
  po.basis = o.basis;
  po.outlier_sigmas = o.outlier_sigmas;
  AlignOptions ao;
  ao.rotation = true;
  ao.steps = std::max(5, o.align_steps);
  const cv::Size size = images.front().grey.size();
  for (double angle : angles_deg) {
    std::vector<RelitImage> tried{images[which]};
    tried[0].reference_from_image = TurntableReferenceFromImage(angle, center_px);
    SampleImpl(tried, {0}, pixels, &one);
    y.col(static_cast<long>(column)) = one.col(0);
    lights[column] = o.turn_lights ? RotateAboutZ(images[which].light, -angle) : images[which].light;
    PredictSamples(y, lights, po, &pred, &use);
    cv::Mat prediction(size, CV_32F, cv::Scalar(0)), trust(size, CV_8U, cv::Scalar(0));
    for (size_t q = 0; q < pixels.size(); ++q) {
      prediction.at<float>(pixels[q]) = pred(static_cast<long>(q), static_cast<long>(column));
      trust.at<uint8_t>(pixels[q]) = use(static_cast<long>(q), static_cast<long>(column)) ? 255 : 0;
    }
    cv::erode(trust, trust, cv::Mat());
    const AlignResult a = AlignToPrediction(images[which].grey, prediction, trust,
                                            tried[0].reference_from_image, ao);
    AngleTrial t;
    t.reference_from_image = a.converged ? a.reference_from_image : tried[0].reference_from_image;
    t.angle_deg = RotationDeg(t.reference_from_image);
    t.correlation = LitCorrelation(images[which].grey, t.reference_from_image, prediction, valid);
    trials.push_back(t);
  }
  return trials;
}

}  // namespace ptm::reg
