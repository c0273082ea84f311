// The fit's inner loops (fit/accumulate.h): the 8-bit path that converts samples inside the
// products must give what converting whole rows first gives, to float summation order, and
// censor alike, since the two serve the same fits (8-bit photographs take the first,
// everything else the second).
#include "fit/accumulate.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "fit/samples.h"

namespace ptm {
namespace {

void ExpectU8PathMatchesFloatPath(int terms) {
  // 1301 x 3 values per row: whole 16-value blocks and 512-value chunks and tails of both;
  // 23 images: groups of four and a remainder of three.
  const int width = 1301, cn = 3, n = 23;
  std::mt19937 rng(5);
  // Samples from a linear model per value, clipped at 255 where it exceeds full scale, and the
  // light matrix's pseudo-inverse, as a fit has them.
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::MatrixXd light_matrix(n, terms);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < terms; ++k) light_matrix(i, k) = unit(rng);
  const Eigen::MatrixXd inverse = light_matrix.completeOrthogonalDecomposition().pseudoInverse();
  std::vector<float> pinv(n * terms), design(n * terms);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < terms; ++k) pinv[i * terms + k] = static_cast<float>(inverse(k, i)),
                                    design[i * terms + k] = static_cast<float>(light_matrix(i, k));
  std::vector<cv::Mat> images(n);
  for (cv::Mat& image : images) image.create(1, width, CV_8UC3);
  int clipped = 0;
  for (int j = 0; j < width * cn; ++j) {
    Eigen::VectorXd a(terms);
    for (int k = 0; k < terms; ++k) a(k) = 0.45 * unit(rng);
    const Eigen::VectorXd v = light_matrix * a;
    for (int i = 0; i < n; ++i) {
      images[i].ptr<uint8_t>(0)[j] = static_cast<uint8_t>(std::clamp(std::lround(255 * v(i)), 0L, 255L));
      clipped += v(i) >= 1.0;
    }
  }
  ASSERT_GT(clipped, 1000);

  auto fresh = [&] {
    Accumulators acc;
    acc.terms = terms, acc.channels = cn, acc.width = width;
    acc.use_rgb = true, acc.zero_rgb = false;
    acc.Zero(1);
    for (float& a : acc.rgb) a = 1e30f;  // Old contents that both paths must ignore.
    return acc;
  };
  PassSpec spec;
  spec.rgb = true, spec.interleaved = true;
  const SampleDecoder decoder(CV_8U);
  ASSERT_TRUE(decoder.IsPlain8Bit());

  Accumulators by_rows = fresh();
  std::vector<std::vector<float>> floats(n, std::vector<float>(width * cn));
  std::vector<const float*> row_ptrs(n);
  std::vector<float> brightest_rows(width * cn, 0.0f);
  for (int i = 0; i < n; ++i) {
    decoder.RowInterleaved(images[i], 0, floats[i].data());
    BrightestOf(floats[i].data(), floats[i].size(), brightest_rows.data());
    row_ptrs[i] = floats[i].data();
  }
  AccumulateRow(spec, row_ptrs, pinv.data(), 0, 0, &by_rows);

  Accumulators by_bytes = fresh();
  std::vector<const uint8_t*> byte_ptrs(n);
  for (int i = 0; i < n; ++i) byte_ptrs[i] = images[i].ptr<uint8_t>(0);
  std::vector<float> brightest_bytes(width * cn, 0.0f);
  AccumulateRowU8(byte_ptrs, pinv.data(), 0, brightest_bytes.data(), &by_bytes);

  // The same samples: the same brightest values.
  EXPECT_EQ(brightest_bytes, brightest_rows);
  // The same products summed in another order (the 8-bit path keeps 16 positions' sums in
  // registers over all images; the float path adds four images at a time): each sum of n
  // products is within gamma_2n * sum |p_i v_i| of the exact one (Higham's bound for float
  // summation with u = 2^-24, 2n rounding steps at most), so the two within twice that.
  const double u = std::ldexp(1.0, -24), gamma = 2 * n * u / (1 - 2 * n * u);
  const int count = width * cn;
  int outside = 0, differ = 0;
  for (int k = 0; k < terms; ++k)
    for (int j = 0; j < count; ++j) {
      double magnitude = 0;
      for (int i = 0; i < n; ++i) magnitude += std::abs(pinv[i * terms + k] * floats[i][j]);
      const size_t at = static_cast<size_t>(k) * count + j;
      const double diff = std::abs(static_cast<double>(by_bytes.rgb[at]) - by_rows.rgb[at]);
      outside += diff > 2 * gamma * magnitude;
      differ += diff > 0;
    }
  EXPECT_EQ(outside, 0) << "of " << terms * count << " sums (" << differ << " differ at all)";

  // Censoring reads the bytes as the floats: from the same accumulators, the same result.
  Accumulators censored_bytes = by_rows, censored_floats = by_rows;
  SampleRows float_rows, byte_rows;
  float_rows.floats = &row_ptrs;
  byte_rows.bytes = &byte_ptrs;
  CensorClippedRow(float_rows, brightest_rows.data(), design.data(), pinv.data(), 1.0f, 3, 0, true, &censored_floats);
  CensorClippedRow(byte_rows, brightest_bytes.data(), design.data(), pinv.data(), 1.0f, 3, 0, true, &censored_bytes);
  EXPECT_EQ(censored_bytes.rgb, censored_floats.rgb);
  // And it did something: some accumulators moved.
  EXPECT_NE(censored_floats.rgb, by_rows.rgb);
}

// PTM (6 terms) and HSH-4 take the register-blocked loop, HSH-9 the chunked one.
TEST(AccumulateRowU8, PtmMatchesConvertingTheRowsFirst) { ExpectU8PathMatchesFloatPath(6); }
TEST(AccumulateRowU8, Hsh4MatchesConvertingTheRowsFirst) { ExpectU8PathMatchesFloatPath(4); }
TEST(AccumulateRowU8, Hsh9MatchesConvertingTheRowsFirst) { ExpectU8PathMatchesFloatPath(9); }

}  // namespace
}  // namespace ptm
