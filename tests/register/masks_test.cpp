// Validity masks of registered images (register/valid_masks.h) on known transforms: the
// interpolation's support at the frame's edge (a pixel just inside and just outside), checked
// against what cv::warpAffine actually does; an image's own mask resampled with it; the turning
// disc; and the decoding of a stated gamma (register/prepare.h).
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "capture/encoding.h"
#include "register/prepare.h"
#include "register/transform.h"
#include "register/valid_masks.h"

namespace ptm::reg {
namespace {

const cv::Size kSize(160, 120);

// reference_from_image of a turn by `deg` with the translation chosen so that the reference
// pixel `q` comes from the source position `p` (image_from_reference(q) = p).
cv::Matx33d TurnTaking(double deg, const cv::Point2d& q, const cv::Point2d& p) {
  const double a = deg * M_PI / 180, c = std::cos(a), s = std::sin(a);
  // reference = R image + t: t = q - R p.
  return {c, -s, q.x - (c * p.x - s * p.y), s, c, q.y - (s * p.x + c * p.y), 0, 0, 1};
}

cv::Point2d Source(const cv::Matx33d& reference_from_image, const cv::Point& q) {
  return Apply(reference_from_image.inv(), cv::Point2d(q.x, q.y));
}

// The tap ranges of each kernel at the left edge: cubic weighs floor(x) - 1 .. floor(x) + 2,
// linear floor(x) .. floor(x) + 1, lanczos floor(x) - 3 .. floor(x) + 4. A source x of
// first + 0.05 keeps every tap inside (valid); first - 0.05 puts one outside (invalid). 0.05 px
// is well beyond OpenCV's 1/32-pixel grid and the 1e-9 of the transform's inverse.
TEST(ValidMasks, TheKernelsSupportAtTheFramesEdgeOnAKnownTurn) {
  const cv::Point q(60, 50);
  for (const auto& [name, first] :
       {std::pair<std::string, double>{"cubic", 1}, {"linear", 0}, {"lanczos", 3}}) {
    const KernelSupport support = SupportOf(name);
    for (const double dx : {0.05, -0.05}) {
      const cv::Matx33d t = TurnTaking(17, q, cv::Point2d(first + dx, 40.3));
      ASSERT_NEAR(Source(t, q).x, first + dx, 1e-9);
      const cv::Mat valid = ValidInReference(cv::Mat(), kSize, kSize, t, support);
      EXPECT_EQ(valid.at<uint8_t>(q) != 0, dx > 0) << name << " at source x " << first + dx;
    }
    // The right edge: the last tap floor(x) + after must be inside, x < w - 1 - after + 1.
    const double last = kSize.width - 1 - support.after;  // floor(x) may be at most this.
    for (const double dx : {0.95, 1.05}) {
      const cv::Matx33d t = TurnTaking(-9, q, cv::Point2d(last + dx, 70.6));
      const cv::Mat valid = ValidInReference(cv::Mat(), kSize, kSize, t, support);
      EXPECT_EQ(valid.at<uint8_t>(q) != 0, dx < 1) << name << " at source x " << last + dx;
    }
  }
}

// What the resampling does: a constant image turned with each kernel and zero beyond the frame.
// Every valid pixel must hold exactly the constant (nothing from beyond the frame weighed in),
// and every pixel that does not must be invalid. The mask may be stricter than the warp only
// where a tap outside weighs next to nothing (the 1/32-pixel grid): measured 1 of 706 edge
// pixels (cubic), 0 of 235 (linear), 12 of 1640 (lanczos); at most 2% allowed.
TEST(ValidMasks, AgreeWithWhatTheWarpTakesFromBeyondTheFrame) {
  const cv::Mat constant(kSize, CV_32F, cv::Scalar(1));
  const cv::Matx33d t = TurntableReferenceFromImage(23.5, Eigen::Vector2d(81.3, 58.7));
  for (const auto& [name, flag] : {std::pair<std::string, int>{"cubic", cv::INTER_CUBIC},
                                   {"linear", cv::INTER_LINEAR},
                                   {"lanczos", cv::INTER_LANCZOS4}}) {
    cv::Mat warped;
    cv::warpAffine(constant, warped, ToMat(t, 2), kSize, flag, cv::BORDER_CONSTANT, 0);
    const cv::Mat valid = ValidInReference(cv::Mat(), kSize, kSize, t, SupportOf(name));
    int stricter = 0, edge = 0;
    for (int y = 0; y < kSize.height; ++y)
      for (int x = 0; x < kSize.width; ++x) {
        const bool whole = std::abs(warped.at<float>(y, x) - 1) < 1e-4;
        if (valid.at<uint8_t>(y, x)) {
          EXPECT_TRUE(whole) << name << " (" << x << ", " << y << ")";
        }
        if (!valid.at<uint8_t>(y, x) && warped.at<float>(y, x) != 0) ++edge, stricter += whole;
      }
    EXPECT_GT(edge, 100) << name;  // The test looks at an edge at all.
    EXPECT_LT(stricter, 0.02 * edge) << name;
  }
}

// The image's own mask travels with it: a hole of source columns 70..89 (rows 50..69) is
// invalid wherever a cubic tap (floor(x) - 1 .. floor(x) + 2) falls in it, and no further.
TEST(ValidMasks, AnImagesOwnMaskIsResampledWithIt) {
  cv::Mat own(kSize, CV_8U, cv::Scalar(255));
  own(cv::Rect(70, 50, 20, 20)).setTo(0);
  const cv::Point q(40, 90);
  for (const auto& [x, expected] : {std::pair<double, bool>{67.5, true},
                                    {68.5, false},
                                    {80.2, false},
                                    {90.5, false},
                                    {91.5, true}}) {
    const cv::Matx33d t = TurnTaking(12, q, cv::Point2d(x, 60.2));
    const cv::Mat valid = ValidInReference(own, kSize, kSize, t, SupportOf("cubic"));
    EXPECT_EQ(valid.at<uint8_t>(q) != 0, expected) << "source x " << x;
    // Above the hole (taps in rows 39..42): valid whatever the column.
    EXPECT_TRUE(ValidInReference(own, kSize, kSize, TurnTaking(12, q, cv::Point2d(x, 40.5)),
                                 SupportOf("cubic"))
                    .at<uint8_t>(q))
        << "source x " << x << " above the hole";
  }
}

// The turning disc, in reference pixels: a source pixel is the object when it falls inside it
// once turned; with the kernel, a reference pixel 0.6 px inside the rim is invalid (its taps
// reach 2 px out), 3 px inside valid, 0.5 px outside invalid.
TEST(ValidMasks, OutsideTheTurningDiscNothingIsTheObject) {
  const Disc disc{{79.5, 59.5}, 50};
  const cv::Matx33d t = TurntableReferenceFromImage(20, disc.center_px);
  const cv::Mat source = SourceValidity(cv::Mat(), cv::Mat(), disc, t, kSize);
  const cv::Mat valid = ValidInReference(source, kSize, kSize, t, SupportOf("cubic"));
  const auto at_radius = [&](double r, double deg) {
    const double a = deg * M_PI / 180;
    return cv::Point(static_cast<int>(std::lround(disc.center_px.x() + r * std::cos(a))),
                     static_cast<int>(std::lround(disc.center_px.y() + r * std::sin(a))));
  };
  for (double deg = 0; deg < 360; deg += 15) {
    const cv::Point inside = at_radius(46, deg), near_rim = at_radius(49.4, deg),
                    outside = at_radius(50.8, deg);
    EXPECT_TRUE(valid.at<uint8_t>(inside)) << deg;
    EXPECT_FALSE(valid.at<uint8_t>(outside)) << deg;
    const double r = std::hypot(near_rim.x - disc.center_px.x(), near_rim.y - disc.center_px.y());
    if (r > 48.6) {
      EXPECT_FALSE(valid.at<uint8_t>(near_rim)) << deg << " at radius " << r;
    }
  }
  // The disc as a mask, and the whole frame untouched by an identity transform.
  EXPECT_EQ(cv::countNonZero(DiscMask(disc, kSize) != (SourceValidity(cv::Mat(), cv::Mat(), disc,
                                                                      cv::Matx33d::eye(), kSize))),
            0);
  const cv::Mat identity =
      ValidInReference(cv::Mat(), kSize, kSize, cv::Matx33d::eye(), SupportOf("lanczos"));
  EXPECT_EQ(cv::countNonZero(identity), kSize.area())
      << "a pixel taken whole is valid up to the frame's edge";
}

// A stated gamma decodes with that gamma, not with sRGB (which differ by a tenth near black).
TEST(ValidMasks, AStatedGammaDecodesWithThatGamma) {
  cv::Mat image(4, 4, CV_8UC3, cv::Scalar::all(50));
  const cv::Mat gamma = ToWorkingGrey(image, 1, Encoding::Gamma(2.0));
  const cv::Mat srgb = ToWorkingGrey(image, 1, Encoding::Srgb());
  const cv::Mat linear = ToWorkingGrey(image, 1, Encoding::Linear());
  const double code = 50 / 255.0;
  EXPECT_NEAR(gamma.at<float>(1, 1), code * code, 1e-6);
  EXPECT_NEAR(srgb.at<float>(1, 1), std::pow((code + 0.055) / 1.055, 2.4), 1e-6);
  EXPECT_NEAR(linear.at<float>(1, 1), code, 1e-6);
  cv::Mat sixteen(4, 4, CV_16UC1, cv::Scalar::all(30000));
  EXPECT_NEAR(ToWorkingGrey(sixteen, 1, Encoding::Gamma(2.4)).at<float>(2, 2),
              std::pow(30000 / 65535.0, 2.4), 1e-6);
  EXPECT_NEAR(DecodeGrey(linear, Encoding::Gamma(2.0)).at<float>(0, 0), code * code, 1e-6);
}

}  // namespace
}  // namespace ptm::reg
