#include "register/angle_search.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "register/prepare.h"

namespace ptm::reg {
namespace {
constexpr double kMinOverlap = 0.5;     // Shifts where less of the smaller image overlaps: no score.
constexpr float kLogFloor = 0.01f;      // Keeps log() finite in black pixels.
constexpr int kMaskErodePx = 2;         // Gradients next to masked pixels see their edge.
constexpr double kMinVariance = 1e-12;  // Below: a flat channel at this shift, no score.

// One image on polar coordinates: rows are radii (1 coarse pixel apart), columns angles (CCW,
// y up, from +x). Per channel the DFT along each row of A * M and A^2 * M, and of the weights M
// (the mask times the square root of the radius, so in a pair every ring counts by its length).
struct Polar {
  cv::Mat weight_spectrum;
  double total_weight = 0;  // Sum of the squared weights.
  std::vector<cv::Mat> value_spectrum, square_spectrum;
};

cv::Mat RowDft(const cv::Mat& m) {
  cv::Mat out;
  cv::dft(m, out, cv::DFT_ROWS | cv::DFT_COMPLEX_OUTPUT);
  return out;
}

// Circular cross-correlation along the angle summed over radii: c(s) = sum A(r, a + s) B(r, a),
// from their row spectra.
std::vector<double> Correlate(const cv::Mat& fa, const cv::Mat& fb) {
  cv::Mat product, sum, back;
  cv::mulSpectrums(fa, fb, product, cv::DFT_ROWS, true);
  cv::reduce(product, sum, 0, cv::REDUCE_SUM, CV_64F);
  cv::idft(sum, back, cv::DFT_SCALE | cv::DFT_COMPLEX_OUTPUT);
  std::vector<double> c(static_cast<size_t>(back.cols));
  for (int k = 0; k < back.cols; ++k) c[static_cast<size_t>(k)] = back.at<cv::Vec2d>(0, k)[0];
  return c;
}

// The channels searched on, at the coarse size, and where they may be trusted (CV_8U).
void Channels(const cv::Mat& grey, const std::vector<cv::Mat>& chroma, double scale,
              double dark_fraction, std::vector<cv::Mat>* channels, cv::Mat* valid) {
  cv::Mat small;
  cv::resize(grey, small, cv::Size(), scale, scale, cv::INTER_AREA);
  // Shadowed: below a share of the median of what is lit at all (black frame corners excluded).
  std::vector<float> lit;
  for (int r = 0; r < small.rows; ++r)
    for (int c = 0; c < small.cols; ++c)
      if (small.at<float>(r, c) > kLogFloor) lit.push_back(small.at<float>(r, c));
  float median = kLogFloor;
  if (!lit.empty()) {
    std::nth_element(lit.begin(), lit.begin() + static_cast<long>(lit.size() / 2), lit.end());
    median = lit[lit.size() / 2];
  }
  *valid = small > std::max(kLogFloor, static_cast<float>(dark_fraction) * median);
  cv::erode(*valid, *valid, cv::Mat(), cv::Point(-1, -1), kMaskErodePx);
  channels->assign(1, LogGradientMagnitude(small, 3, 0.7));
  for (const cv::Mat& c : chroma) {
    cv::Mat f, s;
    c.convertTo(f, CV_32F);
    cv::resize(f, s, small.size(), 0, 0, cv::INTER_AREA);
    channels->push_back(s);
  }
}

Polar ToPolar(const std::vector<cv::Mat>& channels, const cv::Mat& valid, const cv::Mat& map_x,
              const cv::Mat& map_y, const cv::Mat& ring_weight) {
  Polar p;
  cv::Mat v, weight;
  cv::remap(valid, v, map_x, map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  v.convertTo(weight, CV_64F, 1.0 / 255);
  weight = weight.mul(ring_weight);
  p.total_weight = weight.dot(weight);  // Its overlap with itself.
  p.weight_spectrum = RowDft(weight);
  for (const cv::Mat& c : channels) {
    cv::Mat polar, value;
    cv::remap(c, polar, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    polar.convertTo(value, CV_64F);
    const cv::Mat weighted = value.mul(weight);
    p.value_spectrum.push_back(RowDft(weighted));
    p.square_spectrum.push_back(RowDft(weighted.mul(value)));
  }
  return p;
}

// Masked NCC of image a turned by each shift onto image b, averaged over the channels; -1 where
// they overlap too little. Index s: a turned by s bins matches b (a's angle minus b's).
std::vector<double> PairScore(const Polar& a, const Polar& b) {
  const double full_weight = std::min(a.total_weight, b.total_weight);
  const std::vector<double> n = Correlate(a.weight_spectrum, b.weight_spectrum);
  const size_t bins = n.size();
  std::vector<double> score(bins, 0);
  const size_t channels = a.value_spectrum.size();
  for (size_t c = 0; c < channels; ++c) {
    const std::vector<double> sa = Correlate(a.value_spectrum[c], b.weight_spectrum),
                              sb = Correlate(a.weight_spectrum, b.value_spectrum[c]),
                              saa = Correlate(a.square_spectrum[c], b.weight_spectrum),
                              sbb = Correlate(a.weight_spectrum, b.square_spectrum[c]),
                              sab = Correlate(a.value_spectrum[c], b.value_spectrum[c]);
    for (size_t s = 0; s < bins; ++s) {
      if (n[s] < kMinOverlap * full_weight) continue;
      const double va = saa[s] - sa[s] * sa[s] / n[s], vb = sbb[s] - sb[s] * sb[s] / n[s];
      if (va <= kMinVariance * n[s] || vb <= kMinVariance * n[s]) continue;
      score[s] += (sab[s] - sa[s] * sb[s] / n[s]) / std::sqrt(va * vb) / static_cast<double>(channels);
    }
  }
  for (size_t s = 0; s < bins; ++s)
    if (n[s] < kMinOverlap * full_weight) score[s] = -1;
  return score;
}

double BinDeg(int bins) { return 360.0 / bins; }

// Local maxima of a circular score, best first, at least `separation` bins apart, with a
// parabolic sub-bin position. Only bins `allowed` says (empty: all).
std::vector<AngleCandidate> Peaks(const std::vector<double>& score, int separation, size_t most,
                                  const std::vector<bool>& allowed) {
  const int bins = static_cast<int>(score.size());
  std::vector<int> order;
  for (int s = 0; s < bins; ++s) {
    if (!allowed.empty() && !allowed[static_cast<size_t>(s)]) continue;
    const double l = score[static_cast<size_t>((s + bins - 1) % bins)],
                 r = score[static_cast<size_t>((s + 1) % bins)], v = score[static_cast<size_t>(s)];
    if (v > -1 && v >= l && v >= r) order.push_back(s);
  }
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return score[static_cast<size_t>(a)] > score[static_cast<size_t>(b)]; });
  std::vector<AngleCandidate> peaks;
  std::vector<int> taken;
  for (int s : order) {
    bool near = false;
    for (int t : taken) {
      const int d = std::abs(s - t);
      near |= std::min(d, bins - d) < separation;
    }
    if (near) continue;
    taken.push_back(s);
    const double l = score[static_cast<size_t>((s + bins - 1) % bins)],
                 r = score[static_cast<size_t>((s + 1) % bins)], v = score[static_cast<size_t>(s)];
    const double curvature = l - 2 * v + r;
    const double offset = curvature < 0 ? std::clamp(0.5 * (l - r) / curvature, -0.5, 0.5) : 0;
    double angle = (s + offset) * BinDeg(bins);
    if (angle > 180) angle -= 360;
    peaks.push_back({angle, v});
    if (peaks.size() == most) break;
  }
  return peaks;
}

int ToBin(double angle_deg, int bins) {
  const long b = std::lround(angle_deg / BinDeg(bins));
  return static_cast<int>(((b % bins) + bins) % bins);
}
}  // namespace

AngleSearchResult SearchAngles(const std::vector<cv::Mat>& grey,
                               const std::vector<std::vector<cv::Mat>>& chroma,
                               const std::vector<Eigen::Vector3d>& lights,
                               const std::vector<bool>& active, int reference,
                               const Eigen::Vector2d& center_px, const AngleSearchOptions& o) {
  const size_t n = grey.size(), ref = static_cast<size_t>(reference);
  const int bins = o.angle_bins;
  AngleSearchResult result;
  result.candidates.resize(n);
  result.margin.assign(n, 0);
  const cv::Size work = grey[ref].size();
  const double scale = std::min(1.0, o.coarse_size / static_cast<double>(std::max(work.width, work.height)));
  const cv::Size coarse(std::max(1, static_cast<int>(std::lround(work.width * scale))),
                        std::max(1, static_cast<int>(std::lround(work.height * scale))));
  const double cx = scale * (center_px.x() + 0.5) - 0.5, cy = scale * (center_px.y() + 0.5) - 0.5;
  // Radii out to the farthest corner: the masks say which parts of each ring are in the frame.
  const double reach = std::max({std::hypot(cx, cy), std::hypot(coarse.width - cx, cy),
                                 std::hypot(cx, coarse.height - cy),
                                 std::hypot(coarse.width - cx, coarse.height - cy)});
  const int radii = std::max(2, static_cast<int>(reach));
  cv::Mat map_x(radii, bins, CV_32F), map_y(radii, bins, CV_32F), ring(radii, bins, CV_64F);
  for (int r = 0; r < radii; ++r)
    for (int a = 0; a < bins; ++a) {
      const double phi = 2 * std::numbers::pi * a / bins, radius = r + 1;
      map_x.at<float>(r, a) = static_cast<float>(cx + radius * std::cos(phi));
      map_y.at<float>(r, a) = static_cast<float>(cy - radius * std::sin(phi));
      // Square root: a pair's weight is the product of its two weights, the ring's length.
      ring.at<double>(r, a) = std::sqrt(radius / radii);
    }
  std::vector<Polar> polar(n);
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k) {
      const size_t i = static_cast<size_t>(k);
      if (!active[i]) continue;
      std::vector<cv::Mat> channels;
      cv::Mat valid;
      Channels(grey[i], i < chroma.size() ? chroma[i] : std::vector<cv::Mat>{}, scale,
               o.dark_fraction, &channels, &valid);
      polar[i] = ToPolar(channels, valid, map_x, map_y, ring);
    }
  });
  // The pairs: every image with the reference and with its nearest neighbours in light.
  std::vector<std::vector<size_t>> neighbours(n);
  for (size_t i = 0; i < n; ++i) {
    if (!active[i] || i == ref) continue;
    std::vector<std::pair<double, size_t>> by_light;
    for (size_t j = 0; j < n; ++j)
      if (j != i && j != ref && active[j])
        by_light.emplace_back(-lights[i].normalized().dot(lights[j].normalized()), j);
    std::sort(by_light.begin(), by_light.end());
    for (size_t k = 0; k < by_light.size() && k < static_cast<size_t>(o.neighbours); ++k)
      neighbours[i].push_back(by_light[k].second);
  }
  // Symmetric: j vouches for i when either chose the other.
  for (size_t i = 0; i < n; ++i)
    for (size_t j : std::vector<size_t>(neighbours[i]))
      if (std::find(neighbours[j].begin(), neighbours[j].end(), i) == neighbours[j].end())
        neighbours[j].push_back(i);
  struct Pair {
    size_t i, j;
  };
  std::vector<Pair> pairs;
  for (size_t i = 0; i < n; ++i) {
    if (!active[i] || i == ref) continue;
    pairs.push_back({i, ref});
    for (size_t j : neighbours[i])
      if (j > i) pairs.push_back({i, j});
  }
  std::vector<std::vector<double>> pair_score(pairs.size());
  cv::parallel_for_(cv::Range(0, static_cast<int>(pairs.size())), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k) {
      const Pair& p = pairs[static_cast<size_t>(k)];
      pair_score[static_cast<size_t>(k)] = PairScore(polar[p.i], polar[p.j]);
    }
  });
  // Score of i turned by s onto j, for either order of the pair.
  std::vector<std::vector<int>> pair_index(n, std::vector<int>(n, -1));
  for (size_t k = 0; k < pairs.size(); ++k) pair_index[pairs[k].i][pairs[k].j] = static_cast<int>(k);
  const auto relative = [&](size_t i, size_t j, int s) {
    if (const int k = pair_index[i][j]; k >= 0) return pair_score[static_cast<size_t>(k)][static_cast<size_t>(s)];
    const int k = pair_index[j][i];
    return pair_score[static_cast<size_t>(k)][static_cast<size_t>((bins - s) % bins)];
  };
  // Nominal windows.
  std::vector<std::vector<bool>> allowed(n);
  for (size_t i = 0; i < n && i < o.nominal_deg.size(); ++i) {
    if (!o.nominal_deg[i]) continue;
    allowed[i].assign(static_cast<size_t>(bins), false);
    const int half = static_cast<int>(std::ceil(o.nominal_tolerance_deg / BinDeg(bins)));
    const int centre = ToBin(*o.nominal_deg[i], bins);
    for (int d = -half; d <= half; ++d) allowed[i][static_cast<size_t>(((centre + d) % bins + bins) % bins)] = true;
  }
  // Greedy: place the most certain image, then score the others with it as a witness.
  std::vector<bool> placed(n, false);
  std::vector<double> angle(n, 0);
  placed[ref] = true;
  const int separation = std::max(1, static_cast<int>(std::lround(o.peak_separation_deg / BinDeg(bins))));
  const auto combined = [&](size_t i) {
    std::vector<double> c(static_cast<size_t>(bins));
    for (int s = 0; s < bins; ++s) c[static_cast<size_t>(s)] = relative(i, ref, s);
    double witnesses = 1;
    for (size_t j : neighbours[i]) {
      if (!placed[j]) continue;
      const int shift = ToBin(angle[j], bins);
      for (int s = 0; s < bins; ++s) {
        const double v = relative(i, j, ((s - shift) % bins + bins) % bins);
        double& t = c[static_cast<size_t>(s)];
        t = (t <= -1 || v <= -1) ? -1 : t + v;
      }
      ++witnesses;
    }
    for (double& v : c)
      if (v > -1) v /= witnesses;
    return c;
  };
  const auto margin_of = [](const std::vector<AngleCandidate>& p) {
    return p.empty() ? -1.0 : p.size() == 1 ? p[0].score + 1 : p[0].score - p[1].score;
  };
  for (;;) {
    size_t best = n;
    double best_margin = -2;
    std::vector<AngleCandidate> best_peaks;
    for (size_t i = 0; i < n; ++i) {
      if (!active[i] || placed[i]) continue;
      std::vector<AngleCandidate> peaks = Peaks(combined(i), separation, 2, allowed[i]);
      const double m = margin_of(peaks);
      if (!peaks.empty() && m > best_margin) best = i, best_margin = m, best_peaks = peaks;
    }
    if (best == n) break;
    placed[best] = true;
    angle[best] = best_peaks.front().angle_deg;
  }
  // Final candidates with every placed witness.
  int certain = 0;
  std::vector<double> scores;
  for (size_t i = 0; i < n; ++i) {
    if (!active[i]) continue;
    if (i == ref) {
      result.candidates[i] = {{0, 1}};
      continue;
    }
    result.candidates[i] = Peaks(combined(i), separation, static_cast<size_t>(o.candidates), allowed[i]);
    result.margin[i] = margin_of(result.candidates[i]);
    if (!result.candidates[i].empty()) scores.push_back(result.candidates[i].front().score);
    certain += result.margin[i] > 0.1;
  }
  std::sort(scores.begin(), scores.end());
  char text[200];
  std::snprintf(text, sizeof(text),
                "angle search: %zu images, %d with a clear best angle (margin > 0.1), median score %.3f",
                scores.size(), certain, scores.empty() ? 0.0 : scores[scores.size() / 2]);
  result.report = text;
  return result;
}

}  // namespace ptm::reg
