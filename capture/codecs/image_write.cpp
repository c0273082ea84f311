// Writing images without OpenCV's imgcodecs (see capture/codecs/row_reader.h for why): PNG through
// libpng (8 or 16 bits; grey, BGR or BGRA), JPEG through libjpeg (8 bits; grey or BGR), float
// OpenEXR through WriteExrImage. The format follows the extension; every file is written to a
// temporary name and renamed. On request (ImageWriteOptions::encoding_tag) PNGs carry an sRGB
// or gAMA chunk and JPEGs an Exif ColorSpace, which ReadEncodingTag (encoding_tags.h) reads.
#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstddef>
#include <cstdio>
#include <memory>
#include <vector>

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

// PNG's gAMA value for an encoding: 100000 / gamma, rounded (linear: 100000).
png_fixed_point GamaValue(const Encoding& e) {
  return static_cast<png_fixed_point>(std::lround(100000.0 / (e.IsLinear() ? 1.0 : e.gamma)));
}

// Returns false when libpng fails (it longjmps here; nothing with a destructor is live across
// the setjmp). `tag`: an sRGB chunk for srgb, else a gAMA chunk.
bool EncodePng(FILE* out, const cv::Mat& image, const std::optional<Encoding>& tag) {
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
  if (tag && tag->transfer == Transfer::kSrgb) png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  if (tag && tag->transfer != Transfer::kSrgb) png_set_gAMA_fixed(png, info, GamaValue(*tag));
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

void Put16(std::vector<uint8_t>* out, uint32_t v) { out->insert(out->end(), {uint8_t(v >> 8), uint8_t(v)}); }
void Put32(std::vector<uint8_t>* out, uint32_t v) {
  Put16(out, v >> 16);
  Put16(out, v & 0xFFFF);
}
void PutEntry(std::vector<uint8_t>* out, uint16_t tag, uint16_t type, uint32_t count, uint32_t value) {
  Put16(out, tag);
  Put16(out, type);
  Put32(out, count);
  Put32(out, value);
}

// The smallest Exif APP1 payload that states sRGB: "Exif\0\0", a big-endian TIFF header, IFD0
// holding only the Exif IFD pointer, and the Exif IFD with what Exif 2.32 requires of it:
// ExifVersion, ColorSpace (1, sRGB) and the pixel dimensions.
std::vector<uint8_t> SrgbExif(const cv::Mat& image) {
  std::vector<uint8_t> out = {'E', 'x', 'i', 'f', 0, 0, 'M', 'M', 0, 42};
  Put32(&out, 8);                             // IFD0 follows the 8-byte header.
  Put16(&out, 1);
  PutEntry(&out, 0x8769, 4, 1, 8 + 2 + 12 + 4);  // Exif IFD pointer: right after IFD0.
  Put32(&out, 0);                                 // No next IFD.
  Put16(&out, 4);
  PutEntry(&out, 0x9000, 7, 4, uint32_t{'0'} << 24 | uint32_t{'2'} << 16 | uint32_t{'3'} << 8 | '2');
  PutEntry(&out, 0xA001, 3, 1, uint32_t{1} << 16);  // SHORT 1, left-justified in its field.
  PutEntry(&out, 0xA002, 4, 1, static_cast<uint32_t>(image.cols));
  PutEntry(&out, 0xA003, 4, 1, static_cast<uint32_t>(image.rows));
  Put32(&out, 0);
  return out;
}

// `exif`: an APP1 payload written instead of the JFIF header (empty: the JFIF header).
bool EncodeJpeg(FILE* out, const cv::Mat& image, int quality, const std::vector<uint8_t>& exif) {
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
  if (!exif.empty()) cinfo.write_JFIF_header = FALSE;  // Exif's APP1 comes first, in its place.
  jpeg_start_compress(&cinfo, TRUE);
  if (!exif.empty()) jpeg_write_marker(&cinfo, JPEG_APP0 + 1, exif.data(), static_cast<unsigned>(exif.size()));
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
  ImageWriteOptions options;
  options.jpeg_quality = jpeg_quality;
  WriteImageAtomic(target, image, options);
}

void WriteImageAtomic(const fs::path& target, const cv::Mat& image, const ImageWriteOptions& options) {
  const std::string ext = LowerExtension(target);
  const std::optional<Encoding>& tag = options.encoding_tag;
  const int cn = image.channels(), depth = image.depth();
  if (image.empty()) throw InputError(target.string(), "cannot write an empty image");
  if (ext == ".exr") {
    if (depth != CV_32F || (cn != 1 && cn != 3)) throw InputError(target.string(), "EXR output needs a float grey or BGR image");
    if (tag && !tag->IsLinear()) throw InputError(target.string(), "an EXR image holds linear light: it cannot be tagged otherwise");
    WriteExrImage(target, image);
    return;
  }
  const bool png = ext == ".png", jpeg = ext == ".jpg" || ext == ".jpeg";
  if (!png && !jpeg) throw InputError(target.string(), "cannot write '" + ext + "' images (PNG, JPEG or EXR)");
  if (png && ((depth != CV_8U && depth != CV_16U) || (cn != 1 && cn != 3 && cn != 4)))
    throw InputError(target.string(), "PNG output needs an 8- or 16-bit grey, BGR or BGRA image");
  if (jpeg && (depth != CV_8U || (cn != 1 && cn != 3)))
    throw InputError(target.string(), "JPEG output needs an 8-bit grey or BGR image");
  if (jpeg && tag && tag->transfer != Transfer::kSrgb)
    throw InputError(target.string(), "a JPEG can be tagged sRGB only (Exif's ColorSpace states no other encoding)");
  if (png && tag && tag->transfer == Transfer::kGamma && !(tag->gamma > 0.2 && tag->gamma <= 5))
    throw InputError(target.string(), "a PNG gAMA chunk needs a gamma in (0.2, 5]");
  AtomicFile file(target);
  {
    File out = OpenForWriting(file.temp_path(), target);
    const bool ok = png ? EncodePng(out.get(), image, tag)
                        : EncodeJpeg(out.get(), image, std::clamp(options.jpeg_quality, 1, 100),
                                     tag ? SrgbExif(image) : std::vector<uint8_t>{});
    if (!ok || std::ferror(out.get())) throw InputError(target.string(), "cannot write image (disk full?)");
    if (std::fclose(out.release()) != 0) throw InputError(target.string(), "cannot write image (disk full?)");
  }
  file.Commit();
}

}  // namespace ptm
