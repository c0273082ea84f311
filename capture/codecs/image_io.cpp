#include "capture/codecs/image_io.h"

#include <ImfArray.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "capture/codecs/row_reader.h"

namespace ptm {
namespace fs = std::filesystem;

std::string LowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

double FullScale(int depth) {
  switch (depth) {
    case CV_8U: return 255.0;
    case CV_16U: return 65535.0;
    default: return 1.0;
  }
}

void WriteExrImage(const fs::path& path, const cv::Mat& image, bool half) {
  CV_Assert(image.depth() == CV_32F && (image.channels() == 1 || image.channels() == 3));
  AtomicFile file(path);
  try {
    const int n = image.channels();
    const char* names3[] = {"B", "G", "R"};
    Imf::Header header(image.cols, image.rows);
    for (int c = 0; c < n; ++c)
      header.channels().insert(n == 3 ? names3[c] : "Y", Imf::Channel(half ? Imf::HALF : Imf::FLOAT));
    cv::Mat contiguous = image.isContinuous() ? image : image.clone();
    std::vector<Imath::half> halves;
    Imf::FrameBuffer fb;
    if (half) {
      halves.resize(contiguous.total() * n);
      const float* src = contiguous.ptr<float>();
      for (size_t i = 0; i < halves.size(); ++i) halves[i] = Imath::half(src[i]);
    }
    for (int c = 0; c < n; ++c) {
      const char* name = n == 3 ? names3[c] : "Y";
      if (half)
        fb.insert(name, Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.data() + c),
                                   n * sizeof(Imath::half), n * sizeof(Imath::half) * image.cols));
      else
        fb.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(contiguous.ptr<float>()) + c * sizeof(float),
                                   contiguous.elemSize(), contiguous.step[0]));
    }
    Imf::OutputFile out(file.temp_path().c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(image.rows);
  } catch (const std::exception& e) {
    throw InputError(path.string(), std::string("cannot write EXR image: ") + e.what());
  }
  file.Commit();
}

cv::Mat ReadImage(const fs::path& path) {
  std::unique_ptr<RowReader> reader = OpenRowReader(path);
  return ReadAllRows(*reader);
}

cv::Mat CoarseGrey(const cv::Mat& image, int coarse_px) {
  cv::Mat grey, f, small;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else grey = image;
  grey.convertTo(f, CV_32F, 1.0 / FullScale(image.depth()));
  const double scale = std::min(1.0, static_cast<double>(coarse_px) / std::max(image.cols, image.rows));
  if (scale >= 1) return f;
  const cv::Size size(std::max(1, static_cast<int>(std::lround(image.cols * scale))),
                      std::max(1, static_cast<int>(std::lround(image.rows * scale))));
  cv::resize(f, small, size, 0, 0, cv::INTER_AREA);
  return small;
}

ImageSetInfo CheckImageSet(const std::vector<fs::path>& paths, bool quiet, std::vector<cv::Mat>* coarse,
                           int coarse_px) {
  if (paths.empty()) throw InputError("no images given");
  ImageSetInfo first;
  cv::Mat m0 = ReadImage(paths[0]);
  first.size = m0.size();
  first.type = m0.type();
  if (coarse) {
    coarse->assign(paths.size(), cv::Mat());
    (*coarse)[0] = CoarseGrey(m0, coarse_px);
  }
  std::atomic<size_t> next{1};
  std::mutex error_mutex;
  std::string error;
  size_t error_index = paths.size();
  Progress progress("check images", static_cast<long>(paths.size()), quiet);
  progress.Advance();
  auto worker = [&] {
    for (size_t i = next++; i < paths.size(); i = next++) {
      std::string problem;
      try {
        cv::Mat m = ReadImage(paths[i]);
        if (m.size() != first.size)
          problem = paths[i].string() + ": size " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                    " differs from " + paths[0].filename().string() + " (" +
                    std::to_string(first.size.width) + "x" + std::to_string(first.size.height) + ")";
        else if (m.type() != first.type)
          problem = paths[i].string() + ": depth or channel count differs from " +
                    paths[0].filename().string();
        else if (coarse)
          (*coarse)[i] = CoarseGrey(m, coarse_px);
      } catch (const InputError& e) {
        problem = e.what();
      }
      if (!problem.empty()) {
        std::lock_guard lock(error_mutex);
        if (i < error_index) error_index = i, error = problem;
      }
      progress.Advance();
    }
  };
  std::thread helper(worker);
  worker();
  helper.join();
  if (!error.empty()) throw InputError(error);
  return first;
}

}  // namespace ptm
