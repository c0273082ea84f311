#include "register/static_surround.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "register/transform.h"

namespace ptm::reg {
namespace {
constexpr double kStaticRatio = 0.5;   // Unturned residual below this share of the turned: static.
constexpr double kMinSeenShare = 0.2;  // A pixel is judged when this share of the images see it,
constexpr int kMinSeen = 8;            // ... and at least this many.
constexpr int kMinPixels = 100;        // Fewer judged pixels: nothing found static.
constexpr size_t kChunk = 1 << 16;     // Pixels sampled at a time (bounded memory).

// Where each active image's cubic samples are whole (as the estimation's common footprint: two
// pixels in from its frame), and how many images see each pixel (CV_16U).
std::vector<cv::Mat> SeenBy(const std::vector<RelitImage>& images,
                            const std::vector<size_t>& active, cv::Size size, cv::Mat* count) {
  std::vector<cv::Mat> seen(active.size());
  *count = cv::Mat(size, CV_16U, cv::Scalar(0));
  const cv::Mat ones(images.front().grey.size(), CV_8U, cv::Scalar(1));
  for (size_t k = 0; k < active.size(); ++k) {
    cv::warpAffine(ones, seen[k], ToMat(images[active[k]].reference_from_image, 2), size,
                   cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
    cv::erode(seen[k], seen[k], cv::Mat(), cv::Point(-1, -1), 2);
    cv::add(*count, seen[k], *count, cv::noArray(), CV_16U);
  }
  return seen;
}

float Median(std::vector<float>& v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// What the model needs, turned (lights in the object frame) and unturned (camera frame).
struct Judge {
  const std::vector<RelitImage>* images;
  std::vector<RelitImage> unturned;
  std::vector<size_t> active;
  std::vector<cv::Mat> seen;
  std::vector<Eigen::Vector3d> turned_lights, camera_lights;
  PredictOptions predict;
};

// Marks the static pixels of `chunk` in `region`. A surround that does not turn is lit in the
// images that see it: one explained well only because few of its unturned samples are lit (the
// black beyond a turned frame) is not static.
void JudgeChunk(const Judge& j, const std::vector<cv::Point>& chunk, cv::Mat* region) {
  SampleMatrix yt, yu, pt, pu;
  UseMatrix ut, uu;
  SamplePixels(*j.images, j.active, chunk, &yt);
  SamplePixels(j.unturned, j.active, chunk, &yu);
  const long m = static_cast<long>(j.active.size());
  for (long q = 0; q < static_cast<long>(chunk.size()); ++q)
    for (long k = 0; k < m; ++k)
      if (!j.seen[static_cast<size_t>(k)].at<uint8_t>(chunk[static_cast<size_t>(q)]))
        yt(q, k) = 0, yu(q, k) = 0;  // The robust model drops dark samples: left out.
  PredictSamples(yt, j.turned_lights, j.predict, &pt, &ut);
  PredictSamples(yu, j.camera_lights, j.predict, &pu, &uu);
  std::vector<float> rt, ru;
  for (long q = 0; q < static_cast<long>(chunk.size()); ++q) {
    const cv::Point p = chunk[static_cast<size_t>(q)];
    rt.clear(), ru.clear();
    long used_t = 0, used_u = 0;
    for (long k = 0; k < m; ++k) {
      if (!j.seen[static_cast<size_t>(k)].at<uint8_t>(p)) continue;
      rt.push_back(std::abs(yt(q, k) - pt(q, k))), ru.push_back(std::abs(yu(q, k) - pu(q, k)));
      used_t += ut(q, k), used_u += uu(q, k);
    }
    if (Median(ru) < kStaticRatio * Median(rt) && 2 * used_u >= used_t)
      region->at<uint8_t>(p) = 255;
  }
}

// Pixels too few images see to judge take the verdict of most of their judged neighbours, each
// connected part of them as one: static when it borders mostly static pixels.
void FillUnjudged(const cv::Mat& judged, const cv::Mat& unjudged, cv::Mat* region) {
  cv::Mat labels;
  const int parts = cv::connectedComponents(unjudged, labels, 8, CV_32S);
  if (parts < 2) return;
  std::vector<long> still(static_cast<size_t>(parts), 0), moving(still);
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x) {
      if (!judged.at<uint8_t>(y, x)) continue;
      for (const cv::Point d :
           {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
        const cv::Point q(x + d.x, y + d.y);
        if (q.x < 0 || q.y < 0 || q.x >= labels.cols || q.y >= labels.rows) continue;
        const int part = labels.at<int>(q);
        if (part > 0) ++(region->at<uint8_t>(y, x) ? still : moving)[static_cast<size_t>(part)];
      }
    }
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x) {
      const size_t part = static_cast<size_t>(labels.at<int>(y, x));
      if (part > 0 && still[part] > moving[part]) region->at<uint8_t>(y, x) = 255;
    }
}
}  // namespace

cv::Mat StaticRegionSeen(const std::vector<RelitImage>& images, const cv::Mat& mask,
                         const RelitOptions& o) {
  Judge j;
  j.images = &images;
  for (size_t i = 0; i < images.size(); ++i)
    if (images[i].active) j.active.push_back(i);
  cv::Mat count, region(mask.size(), CV_8U, cv::Scalar(0));
  j.seen = SeenBy(images, j.active, mask.size(), &count);
  const double enough =
      std::max<double>(kMinSeen, kMinSeenShare * static_cast<double>(j.active.size()));
  const cv::Mat judged = mask & (count >= enough);
  std::vector<cv::Point> pixels;
  cv::findNonZero(judged, pixels);
  if (static_cast<int>(pixels.size()) < kMinPixels) return region;
  j.unturned = images;
  for (RelitImage& im : j.unturned) im.reference_from_image = cv::Matx33d::eye();
  for (size_t i : j.active) {
    const double angle = RotationDeg(images[i].reference_from_image);
    j.turned_lights.push_back(o.turn_lights ? RotateAboutZ(images[i].light, -angle)
                                            : images[i].light);
    j.camera_lights.push_back(images[i].light);
  }
  j.predict.outlier_sigmas = o.outlier_sigmas;  // Robust: dark samples dropped.
  for (size_t first = 0; first < pixels.size(); first += kChunk) {
    const auto end = pixels.begin() + static_cast<long>(std::min(pixels.size(), first + kChunk));
    JudgeChunk(j, std::vector<cv::Point>(pixels.begin() + static_cast<long>(first), end), &region);
  }
  FillUnjudged(judged, mask & ~judged, &region);
  // Specks are noise; a static region is large. Open, then one pixel over its edge.
  cv::morphologyEx(region, region, cv::MORPH_OPEN,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
  cv::dilate(region, region, cv::Mat());
  return region;
}

}  // namespace ptm::reg
