#include "capture/image_io.h"

#include <ImfArray.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>

#include <atomic>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "capture/atomic_file.h"
#include "capture/error.h"
#include "capture/progress.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {
bool IsExr(const fs::path& path) { return LowerExtension(path) == ".exr"; }
}  // namespace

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

cv::Mat ReadExrImage(const fs::path& path) {
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    Imath::Box2i dw = header.dataWindow();
    long width = static_cast<long>(dw.max.x) - dw.min.x + 1;
    long height = static_cast<long>(dw.max.y) - dw.min.y + 1;
    if (width <= 0 || height <= 0 || width > 65536 || height > 65536)
      throw InputError(path.string(), "EXR data window " + std::to_string(width) + "x" +
                                          std::to_string(height) + " is out of range");
    const Imf::ChannelList& channels = header.channels();
    bool rgb = channels.findChannel("R") && channels.findChannel("G") && channels.findChannel("B");
    bool grey = channels.findChannel("Y") != nullptr;
    if (!rgb && !grey) throw InputError(path.string(), "EXR image has neither R,G,B nor Y channels");
    cv::Mat image(static_cast<int>(height), static_cast<int>(width), rgb ? CV_32FC3 : CV_32FC1);
    Imf::FrameBuffer fb;
    const size_t xs = image.elemSize(), ys = image.step[0];
    char* base = reinterpret_cast<char*>(image.ptr<float>()) - dw.min.x * xs - dw.min.y * ys;
    if (rgb) {
      // OpenCV order is BGR.
      fb.insert("B", Imf::Slice(Imf::FLOAT, base + 0 * sizeof(float), xs, ys));
      fb.insert("G", Imf::Slice(Imf::FLOAT, base + 1 * sizeof(float), xs, ys));
      fb.insert("R", Imf::Slice(Imf::FLOAT, base + 2 * sizeof(float), xs, ys));
    } else {
      fb.insert("Y", Imf::Slice(Imf::FLOAT, base, xs, ys));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return image;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path.string(), std::string("cannot read EXR image: ") + e.what());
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
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path.string(), "image not found");
  if (IsExr(path)) return ReadExrImage(path);
  cv::Mat image;
  try {
    image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(path.string(), std::string("cannot decode image: ") + e.what());
  }
  if (image.empty()) throw InputError(path.string(), "cannot decode image (corrupt or unsupported)");
  if (image.depth() != CV_8U && image.depth() != CV_16U && image.depth() != CV_32F)
    throw InputError(path.string(), "unsupported pixel depth (8-bit, 16-bit or float expected)");
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  if (image.channels() == 2) throw InputError(path.string(), "two-channel images are not supported");
  return image;
}

ImageSetInfo CheckImageSet(const std::vector<fs::path>& paths, bool quiet) {
  if (paths.empty()) throw InputError("no images given");
  ImageSetInfo first;
  cv::Mat m0 = ReadImage(paths[0]);
  first.size = m0.size();
  first.type = m0.type();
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
