#include "lights/highlight.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "lights/outline.h"

namespace ptm::lights {
namespace {

struct Component {
  double peak = -HUGE_VAL, energy = 0;
  Eigen::Vector2i peak_px{0, 0};
  int pixels = 0, saturated = 0;
  bool on_edge = false;  // Some pixel lies on an edge of the crop that cuts the disc.
  bool hidden = false;   // Some pixel touches one where the median itself is saturated.
};

// The crop's edges beyond which the disc goes on: where the crop was clipped to the image.
struct CutEdges {
  bool left = false, right = false, top = false, bottom = false;
};

CutEdges EdgesThatCut(cv::Size crop, cv::Point offset, const Eigen::Vector3d& geom) {
  return {geom.x() - geom.z() < offset.x - 0.5, geom.x() + geom.z() > offset.x + crop.width - 0.5,
          geom.y() - geom.z() < offset.y - 0.5, geom.y() + geom.z() > offset.y + crop.height - 0.5};
}

// Per-component sums over the labelled pixels.
std::vector<Component> Summarise(const cv::Mat& diff, const cv::Mat& grey, const cv::Mat& labels,
                                 int count, double saturation, const CutEdges& cut,
                                 const cv::Mat& near_saturated) {
  std::vector<Component> comps(static_cast<size_t>(count));
  for (int r = 0; r < labels.rows; ++r) {
    const int* lab = labels.ptr<int>(r);
    const float* d = diff.ptr<float>(r);
    const float* g = grey.ptr<float>(r);
    const bool row_cut = (cut.top && r == 0) || (cut.bottom && r == labels.rows - 1);
    for (int c = 0; c < labels.cols; ++c) {
      if (lab[c] <= 0) continue;
      Component& k = comps[static_cast<size_t>(lab[c])];
      k.on_edge |= row_cut || (cut.left && c == 0) || (cut.right && c == labels.cols - 1);
      k.hidden |= near_saturated.at<uint8_t>(r, c) != 0;
      k.energy += d[c];
      ++k.pixels;
      if (g[c] >= saturation) ++k.saturated;
      if (d[c] > k.peak) k.peak = d[c], k.peak_px = {c, r};
    }
  }
  return comps;
}

// Half-peak area, quarter-peak area and the centroid weighted by (d - peak/4).
Blob Describe(const Component& k, int label, const cv::Mat& diff, const cv::Mat& labels,
              cv::Point offset) {
  Blob b;
  b.peak = k.peak;
  b.energy = k.energy;
  b.saturated = k.saturated;
  b.cut = k.on_edge;
  b.hidden = k.hidden;
  b.peak_px = {k.peak_px.x() + offset.x, k.peak_px.y() + offset.y};
  double sw = 0, sx = 0, sy = 0;
  int quarter = 0;
  for (int r = 0; r < labels.rows; ++r) {
    const int* lab = labels.ptr<int>(r);
    const float* d = diff.ptr<float>(r);
    for (int c = 0; c < labels.cols; ++c) {
      if (lab[c] != label) continue;
      if (d[c] >= k.peak / 2) ++b.area_half;
      const double w = d[c] - k.peak / 4;
      if (w <= 0) continue;
      ++quarter;
      sw += w, sx += w * c, sy += w * r;
    }
  }
  b.centroid_px = Eigen::Vector2d(sx / sw + offset.x, sy / sw + offset.y);
  b.radius_px = std::sqrt(quarter / std::numbers::pi);
  return b;
}

}  // namespace

cv::Mat DiscMask(cv::Size crop, cv::Point offset, const Eigen::Vector3d& geom, double margin_px) {
  cv::Mat mask(crop, CV_8U, cv::Scalar(0));
  const double r2 = std::pow(std::max(0.0, geom.z() - margin_px), 2);
  for (int r = 0; r < crop.height; ++r) {
    uint8_t* m = mask.ptr<uint8_t>(r);
    const double dy = r + offset.y - geom.y();
    for (int c = 0; c < crop.width; ++c) {
      const double dx = c + offset.x - geom.x();
      if (dx * dx + dy * dy < r2) m[c] = 255;
    }
  }
  return mask;
}

namespace {

// The blobs of `diff` inside `disc` (CV_8U), as FindHighlight describes them.
HighlightObservation BlobsIn(const cv::Mat& diff, const cv::Mat& grey, const cv::Mat& median,
                             const cv::Mat& disc, cv::Point offset, const Eigen::Vector3d& geom,
                             const HighlightOptions& options) {
  HighlightObservation obs;
  const int disc_area = cv::countNonZero(disc);
  std::vector<double> values, levels;
  values.reserve(static_cast<size_t>(disc_area));
  for (int r = 0; r < diff.rows; ++r)
    for (int c = 0; c < diff.cols; ++c)
      if (disc.at<uint8_t>(r, c) && std::isfinite(diff.at<float>(r, c)))
        values.push_back(diff.at<float>(r, c)), levels.push_back(median.at<float>(r, c));
  if (values.empty()) return obs;
  obs.noise = RobustSigma(values);
  std::nth_element(levels.begin(), levels.begin() + static_cast<long>(levels.size() / 2),
                   levels.end());
  obs.background = levels[levels.size() / 2];
  const double threshold = std::max(options.min_contrast, options.noise_factor * obs.noise);
  cv::Mat above = (diff >= threshold) & disc;
  cv::Mat labels;
  const int count = cv::connectedComponents(above, labels, 8, CV_32S);
  // Where the median itself is saturated (a window's reflection) a highlight cannot show.
  cv::Mat near_saturated = median >= options.saturation;
  cv::dilate(near_saturated, near_saturated, cv::Mat());
  const std::vector<Component> comps =
      Summarise(diff, grey, labels, count, options.saturation,
                EdgesThatCut(grey.size(), offset, geom), near_saturated);
  std::vector<Blob> blobs;
  double total_energy = 0;
  for (int label = 1; label < count; ++label) {
    const Blob b = Describe(comps[static_cast<size_t>(label)], label, diff, labels, offset);
    total_energy += b.energy;
    if (b.area_half > options.max_area * disc_area) {
      ++obs.plateaus;
      continue;
    }
    blobs.push_back(b);
  }
  obs.blobs = static_cast<int>(blobs.size());
  if (blobs.empty()) return obs;
  std::sort(blobs.begin(), blobs.end(),
            [](const Blob& a, const Blob& b) { return a.energy > b.energy; });
  obs.found = true;
  obs.best = blobs[0];
  obs.concentration = blobs[0].energy / total_energy;
  if (blobs.size() > 1) {
    obs.second_ratio = blobs[1].energy / blobs[0].energy;
    obs.ambiguous = obs.second_ratio >= options.ambiguous_ratio;
  }
  return obs;
}

// A white ball's diffuse shading in `grey` over `disc`: ambient + max(0, n . d) (d the light
// times the albedo, n the orthographic normal), fitted by iteratively reweighted least squares
// (Tukey weights at 4.685 robust deviations, so the highlight carries none). Returns the
// residual grey - shading; `ambient` and `diffuse` get the fit.
cv::Mat WithoutShading(const cv::Mat& grey, const cv::Mat& disc, cv::Point offset,
                       const Eigen::Vector3d& geom, double* ambient, Eigen::Vector3d* diffuse) {
  struct Sample {
    int r, c;
    Eigen::Vector3d n;
    double value;
  };
  std::vector<Sample> samples;
  for (int r = 0; r < grey.rows; ++r)
    for (int c = 0; c < grey.cols; ++c) {
      const float v = grey.at<float>(r, c);
      if (!disc.at<uint8_t>(r, c) || !std::isfinite(v)) continue;
      const double x = (c + offset.x - geom.x()) / geom.z(),
                   y = -(r + offset.y - geom.y()) / geom.z();
      samples.push_back({r, c, {x, y, std::sqrt(std::max(0.0, 1 - x * x - y * y))}, v});
    }
  Eigen::Vector4d x(0, 0, 0, 1);  // {ambient, d}: the first solve lights every pixel.
  std::vector<double> w(samples.size(), 1.0), residual(samples.size());
  for (int iteration = 0; iteration < 8 && samples.size() >= 8; ++iteration) {
    Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
    Eigen::Vector4d aty = Eigen::Vector4d::Zero();
    for (size_t i = 0; i < samples.size(); ++i) {
      const bool lit = iteration == 0 || samples[i].n.dot(x.tail<3>()) > 0;
      const Eigen::Vector4d a(1, lit * samples[i].n.x(), lit * samples[i].n.y(),
                              lit * samples[i].n.z());
      ata += w[i] * a * a.transpose(), aty += w[i] * samples[i].value * a;
    }
    x = (ata + 1e-12 * Eigen::Matrix4d::Identity()).ldlt().solve(aty);
    for (size_t i = 0; i < samples.size(); ++i)
      residual[i] = samples[i].value - x[0] - std::max(0.0, samples[i].n.dot(x.tail<3>()));
    const double scale = 4.685 * std::max(1e-6, RobustSigma(residual));
    for (size_t i = 0; i < samples.size(); ++i) {
      const double u = residual[i] / scale;
      w[i] = std::abs(u) < 1 ? (1 - u * u) * (1 - u * u) : 0;
    }
  }
  cv::Mat out(grey.size(), CV_32F, cv::Scalar(0));
  for (size_t i = 0; i < samples.size(); ++i)
    out.at<float>(samples[i].r, samples[i].c) = static_cast<float>(residual[i]);
  *ambient = x[0];
  *diffuse = x.tail<3>();
  return out;
}

}  // namespace

HighlightObservation FindHighlight(const cv::Mat& grey, const cv::Mat& median, cv::Point offset,
                                   const Eigen::Vector3d& geom, const HighlightOptions& options) {
  const cv::Mat disc = DiscMask(grey.size(), offset, geom, options.rim_margin_px);
  if (cv::countNonZero(disc) == 0) return {};
  const cv::Mat diff = grey - median;
  const HighlightObservation obs = BlobsIn(diff, grey, median, disc, offset, geom, options);
  if (obs.found) return obs;
  // Nothing compact stands out of the change from the median: on a white ball the diffuse
  // shading changes with the light over the whole disc and hides the highlight (it fills the
  // noise estimate, and joins the highlight in one plateau). Without the shading, in linear
  // light, the highlight stands out.
  double ambient = 0;
  Eigen::Vector3d diffuse;
  const cv::Mat rest = WithoutShading(grey, disc, offset, geom, &ambient, &diffuse);
  HighlightObservation lit = BlobsIn(rest, grey, median, disc, offset, geom, options);
  if (!lit.found) return obs;
  lit.shading_removed = true;
  lit.ambient = ambient;
  lit.diffuse = diffuse;
  return lit;
}

}  // namespace ptm::lights
