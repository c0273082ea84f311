#include "fit/row_reader.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <jpeglib.h>
#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include "capture/error.h"
#include "capture/image_io.h"

namespace ptm {
namespace fs = std::filesystem;

void RowReader::CheckRange(int count) const {
  if (count < 0 || next_row_ + count > height_)
    throw InputError(path_.string(), "read past the last row");
}

namespace {

struct FileCloser {
  void operator()(FILE* f) const { if (f) std::fclose(f); }
};
using File = std::unique_ptr<FILE, FileCloser>;

File OpenFile(const fs::path& path) {
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) throw InputError(path.string(), "cannot open image");
  return f;
}

// ---- JPEG -------------------------------------------------------------------------------
// libjpeg reports errors through a callback that must not return; it longjmps back into the
// function that called libjpeg, which turns it into an InputError.
struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void JpegErrorExit(j_common_ptr cinfo) {
  JpegError* err = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}

class JpegRowReader : public RowReader {
 public:
  explicit JpegRowReader(const fs::path& path) : RowReader(path), file_(OpenFile(path)) {
    cinfo_.err = jpeg_std_error(&error_.mgr);
    error_.mgr.error_exit = JpegErrorExit;
    error_.mgr.output_message = [](j_common_ptr) {};  // Warnings stay quiet.
    if (setjmp(error_.jump)) Fail();
    jpeg_create_decompress(&cinfo_);
    created_ = true;
    jpeg_stdio_src(&cinfo_, file_.get());
    jpeg_read_header(&cinfo_, TRUE);
    const bool grey = cinfo_.jpeg_color_space == JCS_GRAYSCALE;
    cinfo_.out_color_space = grey ? JCS_GRAYSCALE : JCS_EXT_BGR;
    cinfo_.dct_method = JDCT_ISLOW;  // What OpenCV uses: identical samples either way.
    jpeg_start_decompress(&cinfo_);
    width_ = static_cast<int>(cinfo_.output_width);
    height_ = static_cast<int>(cinfo_.output_height);
    type_ = grey ? CV_8UC1 : CV_8UC3;
  }
  ~JpegRowReader() override {
    if (created_) jpeg_destroy_decompress(&cinfo_);
  }
  void ReadRows(int count, cv::Mat* band) override {
    CheckRange(count);
    if (setjmp(error_.jump)) Fail();
    for (int r = 0; r < count;) {
      JSAMPROW row = band->ptr<uint8_t>(r);
      r += static_cast<int>(jpeg_read_scanlines(&cinfo_, &row, 1));
    }
    next_row_ += count;
  }

 private:
  [[noreturn]] void Fail() { throw InputError(path_.string(), std::string("corrupt JPEG: ") + error_.message); }
  File file_;
  jpeg_decompress_struct cinfo_{};
  JpegError error_{};
  bool created_ = false;
};

// ---- PNG --------------------------------------------------------------------------------
class PngRowReader : public RowReader {
 public:
  explicit PngRowReader(const fs::path& path) : RowReader(path), file_(OpenFile(path)) {
    png_ = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    info_ = png_ ? png_create_info_struct(png_) : nullptr;
    if (!png_ || !info_) throw InputError(path.string(), "out of memory opening PNG");
    if (setjmp(png_jmpbuf(png_))) throw InputError(path.string(), "corrupt PNG header");
    png_init_io(png_, file_.get());
    png_read_info(png_, info_);
    const int color = png_get_color_type(png_, info_), bits = png_get_bit_depth(png_, info_);
    interlaced_ = png_get_interlace_type(png_, info_) != PNG_INTERLACE_NONE;
    if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png_);
    if (color == PNG_COLOR_TYPE_GRAY && bits < 8) png_set_expand_gray_1_2_4_to_8(png_);
    if (png_get_valid(png_, info_, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png_);
    png_set_strip_alpha(png_);
    if (bits == 16) png_set_swap(png_);  // Host (little-endian) order, as OpenCV gives.
    png_set_bgr(png_);
    png_read_update_info(png_, info_);
    const int channels = png_get_channels(png_, info_);
    width_ = static_cast<int>(png_get_image_width(png_, info_));
    height_ = static_cast<int>(png_get_image_height(png_, info_));
    if (channels != 1 && channels != 3) throw InputError(path.string(), "unsupported PNG channel layout");
    type_ = CV_MAKETYPE(bits == 16 ? CV_16U : CV_8U, channels);
  }
  ~PngRowReader() override { png_destroy_read_struct(&png_, &info_, nullptr); }
  bool interlaced() const { return interlaced_; }
  void ReadRows(int count, cv::Mat* band) override {
    CheckRange(count);
    if (setjmp(png_jmpbuf(png_))) throw InputError(path_.string(), "corrupt or truncated PNG data");
    for (int r = 0; r < count; ++r) png_read_row(png_, band->ptr<png_byte>(r), nullptr);
    next_row_ += count;
  }

 private:
  File file_;
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
  bool interlaced_ = false;
};

// ---- OpenEXR ----------------------------------------------------------------------------
class ExrRowReader : public RowReader {
 public:
  explicit ExrRowReader(const fs::path& path) try : RowReader(path), file_(path.c_str()) {
    const Imf::Header& header = file_.header();
    window_ = header.dataWindow();
    const long w = static_cast<long>(window_.max.x) - window_.min.x + 1;
    const long h = static_cast<long>(window_.max.y) - window_.min.y + 1;
    if (w <= 0 || h <= 0 || w > 65536 || h > 65536) throw InputError(path.string(), "EXR data window out of range");
    const Imf::ChannelList& ch = header.channels();
    rgb_ = ch.findChannel("R") && ch.findChannel("G") && ch.findChannel("B");
    if (!rgb_ && !ch.findChannel("Y")) throw InputError(path.string(), "EXR image has neither R,G,B nor Y channels");
    width_ = static_cast<int>(w);
    height_ = static_cast<int>(h);
    type_ = rgb_ ? CV_32FC3 : CV_32FC1;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path.string(), std::string("cannot read EXR image: ") + e.what());
  }
  void ReadRows(int count, cv::Mat* band) override {
    CheckRange(count);
    try {
      const size_t xs = band->elemSize(), ys = band->step[0];
      const int y0 = window_.min.y + next_row_;
      char* base = band->ptr<char>() - window_.min.x * xs - static_cast<ptrdiff_t>(y0) * ys;
      Imf::FrameBuffer fb;
      const char* names[3] = {"B", "G", "R"};
      for (int c = 0; c < (rgb_ ? 3 : 1); ++c)
        fb.insert(rgb_ ? names[c] : "Y", Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xs, ys));
      file_.setFrameBuffer(fb);
      file_.readPixels(y0, y0 + count - 1);
    } catch (const std::exception& e) {
      throw InputError(path_.string(), std::string("cannot read EXR rows: ") + e.what());
    }
    next_row_ += count;
  }

 private:
  Imf::InputFile file_;
  Imath::Box2i window_;
  bool rgb_ = false;
};

// ---- anything else: decoded whole --------------------------------------------------------
class WholeImageRowReader : public RowReader {
 public:
  explicit WholeImageRowReader(const fs::path& path) : RowReader(path), image_(ReadImage(path)) {
    width_ = image_.cols;
    height_ = image_.rows;
    type_ = image_.type();
  }
  void ReadRows(int count, cv::Mat* band) override {
    CheckRange(count);
    image_.rowRange(next_row_, next_row_ + count).copyTo(band->rowRange(0, count));
    next_row_ += count;
  }

 private:
  cv::Mat image_;
};

}  // namespace

std::unique_ptr<RowReader> OpenRowReader(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path.string(), "image not found");
  const std::string ext = LowerExtension(path);
  if (ext == ".jpg" || ext == ".jpeg") return std::make_unique<JpegRowReader>(path);
  if (ext == ".png") {
    auto png = std::make_unique<PngRowReader>(path);
    if (!png->interlaced()) return png;
  }
  if (ext == ".exr") return std::make_unique<ExrRowReader>(path);
  return std::make_unique<WholeImageRowReader>(path);
}

}  // namespace ptm
