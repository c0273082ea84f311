// The fit's inner loops (fit/accumulate.h): the 8-bit path that converts samples chunk by
// chunk inside the products must give exactly what converting whole rows first gives, the
// censoring included, since the two serve the same fits (8-bit photographs take the first,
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

TEST(AccumulateRowU8, EqualsConvertingTheRowsFirstCensoringIncluded) {
  // 1300 x 3 values per row: two whole 512-value chunks and a tail; 23 images: groups of four
  // and a remainder of three.
  const int width = 1300, cn = 3, terms = 6, n = 23;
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
  const SampleDecoder decoder(CV_8U, false);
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
  SampleRows float_rows;
  float_rows.floats = &row_ptrs;
  CensorClippedRow(float_rows, brightest_rows.data(), design.data(), pinv.data(), 1.0f, 3, 0, true, &by_rows);

  Accumulators by_chunks = fresh();
  std::vector<const uint8_t*> byte_ptrs(n);
  for (int i = 0; i < n; ++i) byte_ptrs[i] = images[i].ptr<uint8_t>(0);
  std::vector<float> brightest_chunks(width * cn, 0.0f);
  AccumulateRowU8(byte_ptrs, pinv.data(), 0, brightest_chunks.data(), &by_chunks);
  SampleRows byte_rows;
  byte_rows.bytes = &byte_ptrs;
  CensorClippedRow(byte_rows, brightest_chunks.data(), design.data(), pinv.data(), 1.0f, 3, 0, true, &by_chunks);

  EXPECT_EQ(brightest_chunks, brightest_rows);
  ASSERT_EQ(by_chunks.rgb.size(), by_rows.rgb.size());
  int differ = 0;
  for (size_t j = 0; j < by_rows.rgb.size(); ++j) differ += by_chunks.rgb[j] != by_rows.rgb[j];
  EXPECT_EQ(differ, 0) << "of " << by_rows.rgb.size() << " accumulators";
  // The censoring did something: some pixel's accumulators differ from the uncensored ones.
  Accumulators uncensored = fresh();
  AccumulateRow(spec, row_ptrs, pinv.data(), 0, 0, &uncensored);
  EXPECT_NE(uncensored.rgb, by_rows.rgb);
}

}  // namespace
}  // namespace ptm
