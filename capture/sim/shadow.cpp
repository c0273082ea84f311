#include "capture/sim/shadow.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace ptm::sim {
namespace {
// Stands for "no occluder": far below any height yet finite, so interpolation stays finite.
constexpr float kNoOccluder = -1e30f;
// Below this horizontal extent the light counts as overhead: no cast shadows.
constexpr double kOverhead = 1e-9;

// Sweeps whole rows (contiguous memory), the light lying toward rows `step` (+1 or -1) away.
// Each step moves one row and `shift` columns; the ray's height falls by `drop` per step.
void SweepRows(const cv::Mat& height, int step, double shift, double drop, cv::Mat* lit) {
  const int rows = height.rows, cols = height.cols;
  std::vector<float> horizon(cols, kNoOccluder), next(cols);  // max(h, M) of the previous row.
  const double softness = std::max(drop, 1e-4);
  const int first = step > 0 ? rows - 1 : 0;
  for (int i = 0; i < rows; ++i) {
    const int r = first - i * step;
    const float* h = height.ptr<float>(r);
    float* out = lit->ptr<float>(r);
    for (int c = 0; c < cols; ++c) {
      double x = c + shift;  // Where the step toward the light lands in the previous row.
      double m = kNoOccluder;
      if (i > 0 && x >= 0 && x <= cols - 1) {
        int x0 = std::min(static_cast<int>(x), cols - 2 < 0 ? 0 : cols - 2);
        double f = x - x0;
        double a = horizon[x0], b = x0 + 1 < cols ? horizon[x0 + 1] : a;
        m = a + (b - a) * f - drop;
      }
      out[c] = static_cast<float>(std::clamp((h[c] - m) / softness + 0.5, 0.0, 1.0));
      next[c] = static_cast<float>(std::max<double>(h[c], m));
    }
    horizon.swap(next);
  }
}
}  // namespace

void ComputeLitMap(const cv::Mat& height, const cv::Mat& height_t, const Eigen::Vector3d& light,
                   cv::Mat* lit, cv::Mat* scratch) {
  CV_Assert(height.type() == CV_32F && height_t.type() == CV_32F && height_t.rows == height.cols);
  lit->create(height.size(), CV_32F);
  // Toward the light in pixel steps: columns follow x, rows run against y.
  const double d_col = light.x(), d_row = -light.y();
  const double horizontal = std::hypot(d_col, d_row);
  if (horizontal < kOverhead || light.z() <= 0) {
    lit->setTo(1);
    return;
  }
  const double tan_elevation = light.z() / horizontal;
  if (std::abs(d_row) >= std::abs(d_col)) {
    double step_length = horizontal / std::abs(d_row);  // Horizontal distance per row stepped.
    SweepRows(height, d_row > 0 ? 1 : -1, d_col / std::abs(d_row), step_length * tan_elevation,
              lit);
    return;
  }
  // Column-dominant light: sweep the transposed field so memory is still walked along rows.
  scratch->create(height.cols, height.rows, CV_32F);
  double step_length = horizontal / std::abs(d_col);
  SweepRows(height_t, d_col > 0 ? 1 : -1, d_row / std::abs(d_col), step_length * tan_elevation,
            scratch);
  cv::transpose(*scratch, *lit);
}

}  // namespace ptm::sim
