#include "capture/sim/flare.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace ptm::sim {
namespace {

// A pixel that will clip and what it has above the threshold, per channel.
struct Source {
  int row, col;
  cv::Vec3f excess;
};

// The sources' bounding box, inclusive.
struct Box {
  int r0, r1, c0, c1;
};

// A normalised Gaussian of standard deviation `sigma`, cut off at 3 sigma: taps -k..k.
std::vector<float> GaussianTaps(double sigma) {
  const int k = std::max(1, static_cast<int>(std::ceil(3 * sigma)));
  std::vector<float> taps(2 * k + 1);
  double sum = 0;
  for (int t = -k; t <= k; ++t) sum += std::exp(-0.5 * t * t / (sigma * sigma));
  for (int t = -k; t <= k; ++t)
    taps[t + k] = static_cast<float>(std::exp(-0.5 * t * t / (sigma * sigma)) / sum);
  return taps;
}

// The halo: bloom_strength x the excess blurred by a Gaussian of sigma bloom_radius_px, done
// separably over the sources' bounding box only (widened by the kernel), so a few saturated
// pixels cost a few small passes.
void AddBloom(const FlareSpec& f, const std::vector<Source>& sources, const Box& box,
              cv::Mat* image) {
  const std::vector<float> taps = GaussianTaps(f.bloom_radius_px);
  const int k = static_cast<int>(taps.size() / 2);
  const int rows = box.r1 - box.r0 + 1;
  const int c0 = std::max(0, box.c0 - k), c1 = std::min(image->cols - 1, box.c1 + k);
  cv::Mat excess(rows, box.c1 - box.c0 + 1, CV_32FC3, cv::Scalar::all(0));
  for (const Source& s : sources) excess.at<cv::Vec3f>(s.row - box.r0, s.col - box.c0) = s.excess;
  // Along the rows: across(r, C) = sum_t taps(t) excess(r, C - t), C an image column.
  cv::Mat across(rows, c1 - c0 + 1, CV_32FC3, cv::Scalar::all(0));
  for (int r = 0; r < rows; ++r) {
    const cv::Vec3f* in = excess.ptr<cv::Vec3f>(r);
    cv::Vec3f* out = across.ptr<cv::Vec3f>(r);
    for (int c = c0; c <= c1; ++c) {
      cv::Vec3f sum(0, 0, 0);
      for (int t = std::max(-k, c - box.c1); t <= std::min(k, c - box.c0); ++t)
        sum += in[c - t - box.c0] * taps[t + k];
      out[c - c0] = sum;
    }
  }
  // Down the columns, into the image: rows R whose kernel reaches the box.
  const float strength = static_cast<float>(f.bloom_strength);
  const int r0 = std::max(0, box.r0 - k), r1 = std::min(image->rows - 1, box.r1 + k);
  for (int r = r0; r <= r1; ++r) {
    cv::Vec3f* out = image->ptr<cv::Vec3f>(r);
    const int t0 = std::max(-k, r - box.r1), t1 = std::min(k, r - box.r0);
    for (int c = c0; c <= c1; ++c) {
      cv::Vec3f sum(0, 0, 0);
      for (int t = t0; t <= t1; ++t)
        sum += across.at<cv::Vec3f>(r - t - box.r0, c - c0) * taps[t + k];
      out[c] += sum * strength;
    }
  }
}

// One step along a streak: where it lands relative to the source and its share of the excess.
struct StreakStep {
  double dx, dy;
  float weight;
};

// The streaks: star_points thin rays from each source, star_angle_deg the first (CCW from +x,
// y up), the others evenly around. Along a ray of L steps of one pixel the weight falls as
// (1 - t / (L + 1))^2, scaled so all the rays together carry star_strength x the excess. Each
// step is splatted bilinearly, so a ray at any angle stays one to two pixels wide.
void AddStar(const FlareSpec& f, const std::vector<Source>& sources, cv::Mat* image) {
  const int steps = std::max(1, static_cast<int>(std::lround(f.star_length_px)));
  double profile = 0;
  for (int t = 1; t <= steps; ++t) profile += std::pow(1 - t / (steps + 1.0), 2);
  std::vector<StreakStep> streak;
  for (int p = 0; p < f.star_points; ++p) {
    const double a = (f.star_angle_deg + 360.0 * p / f.star_points) * std::numbers::pi / 180;
    for (int t = 1; t <= steps; ++t) {
      const double w =
          std::pow(1 - t / (steps + 1.0), 2) * f.star_strength / (profile * f.star_points);
      streak.push_back({t * std::cos(a), -t * std::sin(a), static_cast<float>(w)});  // Rows down.
    }
  }
  const int cols = image->cols, rows = image->rows;
  for (const Source& s : sources) {
    for (const StreakStep& step : streak) {
      const double x = s.col + step.dx, y = s.row + step.dy;
      const double fx0 = std::floor(x), fy0 = std::floor(y);
      const int x0 = static_cast<int>(fx0), y0 = static_cast<int>(fy0);
      const float fx = static_cast<float>(x - fx0), fy = static_cast<float>(y - fy0);
      const cv::Vec3f e = s.excess * step.weight;
      const float share[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
      for (int q = 0; q < 4; ++q) {
        const int c = x0 + (q & 1), r = y0 + (q >> 1);
        if (c >= 0 && c < cols && r >= 0 && r < rows) image->at<cv::Vec3f>(r, c) += e * share[q];
      }
    }
  }
}
}  // namespace

void ApplyFlare(const FlareSpec& flare, cv::Mat* image) {
  std::vector<Source> sources;
  Box box{image->rows, -1, image->cols, -1};
  const float threshold = static_cast<float>(flare.threshold);
  for (int r = 0; r < image->rows; ++r) {
    const cv::Vec3f* in = image->ptr<cv::Vec3f>(r);
    for (int c = 0; c < image->cols; ++c) {
      const cv::Vec3f& v = in[c];
      if (v[0] <= threshold && v[1] <= threshold && v[2] <= threshold) continue;
      sources.push_back(
          {r, c,
           cv::Vec3f(std::max(0.0f, v[0] - threshold), std::max(0.0f, v[1] - threshold),
                     std::max(0.0f, v[2] - threshold))});
      box = {std::min(box.r0, r), std::max(box.r1, r), std::min(box.c0, c), std::max(box.c1, c)};
    }
  }
  if (sources.empty()) return;
  // Both spread the excess found above, not each other's additions.
  if (flare.bloom_strength > 0) AddBloom(flare, sources, box, image);
  if (flare.star_strength > 0 && flare.star_points > 0) AddStar(flare, sources, image);
}

}  // namespace ptm::sim
