// Writing images without OpenCV's imgcodecs (see capture/codecs/row_reader.h for why): PNG through
// libpng (8 or 16 bits; grey, BGR or BGRA), JPEG through libjpeg (8 bits; grey or BGR), float
// OpenEXR through WriteExrImage. The format follows the extension; every file is written to a
// temporary name and renamed.
#include <algorithm>
#include <csetjmp>
#include <cstddef>
#include <cstdio>
#include <memory>

#include <jpeglib.h>  // After <cstdio>: it needs size_t and FILE.
#include <png.h>
#include <zlib.h>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/codecs/image_io.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {

struct FileCloser {
  void operator()(FILE* f) const { if (f) std::fclose(f); }
};
using File = std::unique_ptr<FILE, FileCloser>;

File OpenForWriting(const fs::path& temp, const fs::path& target) {
  File f(std::fopen(temp.c_str(), "wb"));
  if (!f) throw InputError(target.string(), "cannot open for writing");
  return f;
}

// Renders, simulated captures and registered photographs are written often and read once, so
// speed matters more than the last few percent of size. Measured on 2048x2048 8-bit photographs
// (noisy: LZ77 finds few matches) and normal maps: run-length deflate on the SUB filter writes
// 2-2.5x faster than zlib level 1 with libpng's adaptive filters, and the files are smaller
// (photographs 6.1 MB instead of 6.8 MB); decoding is as fast or faster.
constexpr int kPngCompression = 1;
constexpr int kPngStrategy = Z_RLE;
constexpr int kPngFilters = PNG_FILTER_SUB;

// Returns false when libpng fails (it longjmps here; nothing with a destructor is live across
// the setjmp).
bool EncodePng(FILE* out, const cv::Mat& image) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, out);
  const int cn = image.channels();
  const int color = cn == 1 ? PNG_COLOR_TYPE_GRAY : cn == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGB_ALPHA;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols), static_cast<png_uint_32>(image.rows),
               image.depth() == CV_16U ? 16 : 8, color, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, kPngCompression);
  png_set_compression_strategy(png, kPngStrategy);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, kPngFilters);
  png_write_info(png, info);
  if (cn >= 3) png_set_bgr(png);
  if (image.depth() == CV_16U) png_set_swap(png);  // Host order (little-endian) in memory.
  for (int r = 0; r < image.rows; ++r) png_write_row(png, image.ptr<png_byte>(r));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
};

bool EncodeJpeg(FILE* out, const cv::Mat& image, int quality) {
  jpeg_compress_struct cinfo{};
  JpegError error{};
  cinfo.err = jpeg_std_error(&error.mgr);
  error.mgr.error_exit = [](j_common_ptr c) { std::longjmp(reinterpret_cast<JpegError*>(c->err)->jump, 1); };
  if (setjmp(error.jump)) {
    jpeg_destroy_compress(&cinfo);
    return false;
  }
  jpeg_create_compress(&cinfo);
  jpeg_stdio_dest(&cinfo, out);
  cinfo.image_width = static_cast<JDIMENSION>(image.cols);
  cinfo.image_height = static_cast<JDIMENSION>(image.rows);
  cinfo.input_components = image.channels();
  cinfo.in_color_space = image.channels() == 1 ? JCS_GRAYSCALE : JCS_EXT_BGR;
  jpeg_set_defaults(&cinfo);  // 4:2:0 chroma, as OpenCV writes.
  jpeg_set_quality(&cinfo, quality, TRUE);
  jpeg_start_compress(&cinfo, TRUE);
  for (int r = 0; r < image.rows; ++r) {
    JSAMPROW row = const_cast<JSAMPROW>(image.ptr<JSAMPLE>(r));
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  return true;
}

}  // namespace

void WriteImageAtomic(const fs::path& target, const cv::Mat& image, int jpeg_quality) {
  const std::string ext = LowerExtension(target);
  const int cn = image.channels(), depth = image.depth();
  if (image.empty()) throw InputError(target.string(), "cannot write an empty image");
  if (ext == ".exr") {
    if (depth != CV_32F || (cn != 1 && cn != 3)) throw InputError(target.string(), "EXR output needs a float grey or BGR image");
    WriteExrImage(target, image);
    return;
  }
  const bool png = ext == ".png", jpeg = ext == ".jpg" || ext == ".jpeg";
  if (!png && !jpeg) throw InputError(target.string(), "cannot write '" + ext + "' images (PNG, JPEG or EXR)");
  if (png && ((depth != CV_8U && depth != CV_16U) || (cn != 1 && cn != 3 && cn != 4)))
    throw InputError(target.string(), "PNG output needs an 8- or 16-bit grey, BGR or BGRA image");
  if (jpeg && (depth != CV_8U || (cn != 1 && cn != 3)))
    throw InputError(target.string(), "JPEG output needs an 8-bit grey or BGR image");
  AtomicFile file(target);
  {
    File out = OpenForWriting(file.temp_path(), target);
    const bool ok = png ? EncodePng(out.get(), image) : EncodeJpeg(out.get(), image, std::clamp(jpeg_quality, 1, 100));
    if (!ok || std::ferror(out.get())) throw InputError(target.string(), "cannot write image (disk full?)");
    if (std::fclose(out.release()) != 0) throw InputError(target.string(), "cannot write image (disk full?)");
  }
  file.Commit();
}

}  // namespace ptm
