#include "capture/codecs/row_reader.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <jpeglib.h>
#include <jerror.h>
#include <png.h>
#include <tiffio.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"

namespace ptm {
namespace fs = std::filesystem;

void RowReader::CheckRange(int count) const {
  if (count < 0 || next_row_ + count > height_)
    throw InputError(path_.string(), "read past the last row");
}

namespace {

constexpr size_t kFileBuffer = size_t{64} << 10;  // Per open image: 45 reads for a 3 MB JPEG.

struct FileCloser {
  void operator()(FILE* f) const { if (f) std::fclose(f); }
};
using File = std::unique_ptr<FILE, FileCloser>;

// A stdio file with a buffer of its own: libjpeg and libpng read 4 KiB at a time, and glibc's
// setvbuf ignores the size it is given when it allocates the buffer itself, which leaves one
// read system call per 4 KiB (21,000 for 30 photographs; system calls are dear on the
// sandboxed machines). The buffer is declared first so that it outlives the FILE.
struct BufferedFile {
  std::unique_ptr<char[]> buffer;
  File file;
  FILE* get() const { return file.get(); }
};

// `buffered`: with that buffer; without, unbuffered, for a reader that reads large blocks
// into a buffer of its own (the JPEG source below), which stdio would only copy through.
BufferedFile OpenFile(const fs::path& path, bool buffered = true) {
  BufferedFile f;
  f.file.reset(std::fopen(path.c_str(), "rb"));
  if (!f.file) throw InputError(path.string(), "cannot open image");
  if (buffered) {
    f.buffer.reset(new char[kFileBuffer]);
    std::setvbuf(f.file.get(), f.buffer.get(), _IOFBF, kFileBuffer);
  } else {
    std::setvbuf(f.file.get(), nullptr, _IONBF, 0);
  }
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

// Warnings stay quiet, except a premature end of the data: libjpeg would go on with grey rows,
// which a fit would take for measurements.
void JpegEmitMessage(j_common_ptr cinfo, int level) {
  if (level < 0 && cinfo->err->msg_code == JWRN_JPEG_EOF) JpegErrorExit(cinfo);
}

// libjpeg's source from a file through a 64 KiB buffer of ours. libjpeg-turbo's Huffman
// decoder takes its fast path only with 512 bytes or more ahead in the buffer, so with the
// library's own stdio source (4 KiB at a time) an eighth of every photograph went down the
// slow path. At the end of the file the source says so (JWRN_JPEG_EOF, an error here) and
// ends the data with an EOI marker, as the library's own does.
struct JpegFileSource {
  jpeg_source_mgr mgr{};  // First: libjpeg holds a pointer to it as cinfo->src.
  FILE* file = nullptr;
  std::unique_ptr<JOCTET[]> buffer;
  bool started = false;  // Some data was read: an empty file is an error of its own.
};

constexpr size_t kJpegSourceBuffer = size_t{64} << 10;

boolean FillJpegSource(j_decompress_ptr cinfo) {
  auto* src = reinterpret_cast<JpegFileSource*>(cinfo->src);
  size_t n = std::fread(src->buffer.get(), 1, kJpegSourceBuffer, src->file);
  if (n == 0) {
    if (!src->started) ERREXIT(cinfo, JERR_INPUT_EMPTY);
    WARNMS(cinfo, JWRN_JPEG_EOF);
    src->buffer[0] = 0xFF, src->buffer[1] = JPEG_EOI, n = 2;
  }
  src->started = true;
  src->mgr.next_input_byte = src->buffer.get();
  src->mgr.bytes_in_buffer = n;
  return TRUE;
}

void SkipJpegSource(j_decompress_ptr cinfo, long count) {
  jpeg_source_mgr* src = cinfo->src;
  if (count <= 0) return;
  while (static_cast<size_t>(count) > src->bytes_in_buffer) {
    count -= static_cast<long>(src->bytes_in_buffer);
    FillJpegSource(cinfo);
  }
  src->next_input_byte += count;
  src->bytes_in_buffer -= static_cast<size_t>(count);
}

void UseJpegFileSource(j_decompress_ptr cinfo, JpegFileSource* source, FILE* file) {
  source->file = file;
  source->buffer.reset(new JOCTET[kJpegSourceBuffer]);
  source->started = false;
  source->mgr.init_source = [](j_decompress_ptr) {};
  source->mgr.fill_input_buffer = FillJpegSource;
  source->mgr.skip_input_data = SkipJpegSource;
  source->mgr.resync_to_restart = jpeg_resync_to_restart;
  source->mgr.term_source = [](j_decompress_ptr) {};
  source->mgr.bytes_in_buffer = 0;
  source->mgr.next_input_byte = nullptr;
  cinfo->src = &source->mgr;
}

// The libjpeg decompressor, destroyed with its reader even when the reader's constructor
// throws (a member is destroyed then, the reader's destructor does not run).
struct JpegDecompressor {
  jpeg_decompress_struct cinfo{};
  bool created = false;
  ~JpegDecompressor() {
    if (created) jpeg_destroy_decompress(&cinfo);
  }
};

class JpegRowReader : public RowReader {
 public:
  // From a file, or (with `data`) from `size` bytes in memory that outlive the reader, named
  // `path` in messages; `force_grey` decodes a colour JPEG to its luma.
  explicit JpegRowReader(const fs::path& path, const uint8_t* data = nullptr, size_t size = 0,
                         bool force_grey = false)
      : RowReader(path), file_(data ? BufferedFile{} : OpenFile(path, /*buffered=*/false)) {
    cinfo_.err = jpeg_std_error(&error_.mgr);
    error_.mgr.error_exit = JpegErrorExit;
    error_.mgr.emit_message = JpegEmitMessage;
    if (setjmp(error_.jump)) Fail();
    jpeg_create_decompress(&cinfo_);
    jpeg_.created = true;
    if (data) {
      jpeg_mem_src(&cinfo_, data, static_cast<unsigned long>(size));
    } else {
      UseJpegFileSource(&cinfo_, &source_, file_.get());
    }
    jpeg_read_header(&cinfo_, TRUE);
    CheckClaimedSize(data ? size : FileSize(path));
    const bool grey = force_grey || cinfo_.jpeg_color_space == JCS_GRAYSCALE;
    cinfo_.out_color_space = grey ? JCS_GRAYSCALE : JCS_EXT_BGR;
    cinfo_.dct_method = JDCT_ISLOW;  // What OpenCV uses: identical samples either way.
    jpeg_start_decompress(&cinfo_);
    width_ = static_cast<int>(cinfo_.output_width);
    height_ = static_cast<int>(cinfo_.output_height);
    type_ = grey ? CV_8UC1 : CV_8UC3;
  }
  void ReadRows(int count, cv::Mat* band) override {
    CheckRange(count);
    if (setjmp(error_.jump)) Fail();
    // All the band's rows per call: libjpeg then upsamples into them directly, not through a
    // spare row it copies from.
    rows_.resize(static_cast<size_t>(count));
    for (int r = 0; r < count; ++r) rows_[r] = band->ptr<uint8_t>(r);
    for (int r = 0; r < count;)
      r += static_cast<int>(jpeg_read_scanlines(&cinfo_, rows_.data() + r, static_cast<JDIMENSION>(count - r)));
    next_row_ += count;
  }

 private:
  [[noreturn]] void Fail() { throw InputError(path_.string(), std::string("corrupt JPEG: ") + error_.message); }
  // kMaxJpegPixelsPerByte (row_reader.h).
  void CheckClaimedSize(size_t bytes) const {
    const double pixels = static_cast<double>(cinfo_.image_width) * cinfo_.image_height;
    if (pixels > kMaxJpegPixelsPerByte * static_cast<double>(bytes))
      throw InputError(path_.string(), "JPEG of " + std::to_string(cinfo_.image_width) + "x" +
                                           std::to_string(cinfo_.image_height) +
                                           " pixels cannot be held in " + std::to_string(bytes) +
                                           " bytes (forged header or truncated file)");
  }
  static size_t FileSize(const fs::path& path) {
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    return ec ? 0 : static_cast<size_t>(size);
  }
  BufferedFile file_;
  JpegFileSource source_;
  JpegError error_{};
  JpegDecompressor jpeg_;
  jpeg_decompress_struct& cinfo_ = jpeg_.cinfo;
  std::vector<JSAMPROW> rows_;
};

// ---- PNG --------------------------------------------------------------------------------
// libpng's structures, destroyed with the reader even when its constructor throws.
struct PngStructs {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngStructs() {
    if (png) png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
  }
};

// libpng's messages go into the exception, not to stderr: an error is kept and jumps back to
// the reader's setjmp; warnings stay quiet.
void PngError(png_structp png, png_const_charp message) {
  *static_cast<std::string*>(png_get_error_ptr(png)) = message;
  png_longjmp(png, 1);
}
void PngWarning(png_structp, png_const_charp) {}

class PngRowReader : public RowReader {
 public:
  explicit PngRowReader(const fs::path& path) : RowReader(path), file_(OpenFile(path)) {
    png_ = png_create_read_struct(PNG_LIBPNG_VER_STRING, &message_, PngError, PngWarning);
    info_ = png_ ? png_create_info_struct(png_) : nullptr;
    if (!png_ || !info_) throw InputError(path.string(), "out of memory opening PNG");
    if (setjmp(png_jmpbuf(png_))) throw InputError(path.string(), "corrupt PNG header: " + message_);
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
    if (interlaced_) png_set_interlace_handling(png_);
    png_read_update_info(png_, info_);
    const int channels = png_get_channels(png_, info_);
    width_ = static_cast<int>(png_get_image_width(png_, info_));
    height_ = static_cast<int>(png_get_image_height(png_, info_));
    if (channels != 1 && channels != 3) throw InputError(path.string(), "unsupported PNG channel layout");
    type_ = CV_MAKETYPE(bits == 16 ? CV_16U : CV_8U, channels);
  }
  void ReadRows(int count, cv::Mat* band) override {
    CheckRange(count);
    if (setjmp(png_jmpbuf(png_))) throw InputError(path_.string(), "corrupt or truncated PNG data: " + message_);
    if (!interlaced_) {
      for (int r = 0; r < count; ++r) png_read_row(png_, band->ptr<png_byte>(r), nullptr);
    } else {
      // Interlaced (Adam7) rows are complete only after the last pass: decoded whole, once.
      if (whole_.empty()) {
        // Members, not locals: libpng longjmps back to the setjmp above on an error, past any
        // local's destructor.
        whole_.create(height_, width_, type_);
        row_pointers_.resize(static_cast<size_t>(height_));
        for (int r = 0; r < height_; ++r) row_pointers_[r] = whole_.ptr<png_byte>(r);
        png_read_image(png_, row_pointers_.data());
      }
      whole_.rowRange(next_row_, next_row_ + count).copyTo(band->rowRange(0, count));
    }
    next_row_ += count;
  }

 private:
  BufferedFile file_;
  std::string message_;  // libpng's last error.
  PngStructs structs_;
  png_structp& png_ = structs_.png;
  png_infop& info_ = structs_.info;
  bool interlaced_ = false;
  cv::Mat whole_;  // Interlaced images only.
  std::vector<png_bytep> row_pointers_;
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
      // Slice::Make offsets by the data window itself, so no out-of-range pointer is formed
      // for windows that do not start at (0, 0).
      Imath::Box2i window = window_;
      window.min.y = y0;
      Imf::FrameBuffer fb;
      const char* names[3] = {"B", "G", "R"};
      for (int c = 0; c < (rgb_ ? 3 : 1); ++c)
        fb.insert(rgb_ ? names[c] : "Y",
                  Imf::Slice::Make(Imf::FLOAT, band->ptr<char>() + c * sizeof(float), window, xs, ys));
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

// ---- TIFF -------------------------------------------------------------------------------
// Strip-organised, interleaved ("contiguous") TIFF, the layout cameras and raw converters
// write: 8- or 16-bit unsigned or 32-bit float samples, grey or RGB (alpha dropped). libtiff
// reports errors through handlers, silenced here: a failed call returns -1 and names the file.
class TiffRowReader : public RowReader {
 public:
  explicit TiffRowReader(const fs::path& path) : RowReader(path) {
    TIFFSetErrorHandler(nullptr);
    TIFFSetWarningHandler(nullptr);
    tiff_.reset(TIFFOpen(path.c_str(), "r"));
    if (!tiff_) throw InputError(path.string(), "cannot open TIFF (corrupt or not a TIFF)");
    uint32_t w = 0, h = 0;
    uint16_t bits = 0, spp = 1, format = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG, photometric = 0;
    TIFFGetField(tiff_.get(), TIFFTAG_IMAGEWIDTH, &w);
    TIFFGetField(tiff_.get(), TIFFTAG_IMAGELENGTH, &h);
    TIFFGetFieldDefaulted(tiff_.get(), TIFFTAG_BITSPERSAMPLE, &bits);
    TIFFGetFieldDefaulted(tiff_.get(), TIFFTAG_SAMPLESPERPIXEL, &spp);
    TIFFGetFieldDefaulted(tiff_.get(), TIFFTAG_SAMPLEFORMAT, &format);
    TIFFGetFieldDefaulted(tiff_.get(), TIFFTAG_PLANARCONFIG, &planar);
    TIFFGetFieldDefaulted(tiff_.get(), TIFFTAG_PHOTOMETRIC, &photometric);
    if (w == 0 || h == 0 || w > 65536 || h > 65536) Unsupported("size " + std::to_string(w) + "x" + std::to_string(h));
    uint16_t compression = COMPRESSION_NONE;
    TIFFGetFieldDefaulted(tiff_.get(), TIFFTAG_COMPRESSION, &compression);
    if (compression == COMPRESSION_SGILOG || compression == COMPRESSION_SGILOG24)
      Unsupported("LogLuv (SGILOG) high dynamic range coding");
    if (TIFFIsTiled(tiff_.get())) Unsupported("tiled layout");
    if (planar != PLANARCONFIG_CONTIG) Unsupported("separate colour planes");
    if (photometric == PHOTOMETRIC_PALETTE || photometric == PHOTOMETRIC_YCBCR) Unsupported("palette or YCbCr colour");
    int depth = -1;
    if (format == SAMPLEFORMAT_UINT && bits == 8) depth = CV_8U;
    if (format == SAMPLEFORMAT_UINT && bits == 16) depth = CV_16U;
    if (format == SAMPLEFORMAT_IEEEFP && bits == 32) depth = CV_32F;
    if (depth < 0) Unsupported(std::to_string(bits) + "-bit samples of format " + std::to_string(format));
    if (spp != 1 && spp != 3 && spp != 4) Unsupported(std::to_string(spp) + " samples per pixel");
    samples_ = spp;
    width_ = static_cast<int>(w);
    height_ = static_cast<int>(h);
    type_ = CV_MAKETYPE(depth, spp == 1 ? 1 : 3);
    const size_t line = static_cast<size_t>(TIFFScanlineSize(tiff_.get()));
    if (line != static_cast<size_t>(w) * spp * (bits / 8)) Unsupported("scanline size");
    line_.resize(line);
  }
  void ReadRows(int count, cv::Mat* band) override {
    CheckRange(count);
    const size_t sample = CV_ELEM_SIZE1(type_);
    for (int r = 0; r < count; ++r) {
      if (TIFFReadScanline(tiff_.get(), line_.data(), static_cast<uint32_t>(next_row_ + r), 0) < 0)
        throw InputError(path_.string(), "corrupt or truncated TIFF data at row " + std::to_string(next_row_ + r));
      uint8_t* dst = band->ptr<uint8_t>(r);
      if (samples_ == 1) {
        std::memcpy(dst, line_.data(), static_cast<size_t>(width_) * sample);
        continue;
      }
      for (int x = 0; x < width_; ++x)  // RGB(A) to BGR, as OpenCV gives.
        for (int c = 0; c < 3; ++c)
          std::memcpy(dst + (static_cast<size_t>(x) * 3 + c) * sample,
                      line_.data() + (static_cast<size_t>(x) * samples_ + 2 - c) * sample, sample);
    }
    next_row_ += count;
  }

 private:
  [[noreturn]] void Unsupported(const std::string& what) {
    throw InputError(path_.string(), "unsupported TIFF variant: " + what +
                                         " (8/16-bit or float, grey or RGB, strips, interleaved)");
  }
  struct TiffCloser {
    void operator()(TIFF* t) const { TIFFClose(t); }
  };
  std::unique_ptr<TIFF, TiffCloser> tiff_;  // Closed even when the constructor throws.
  int samples_ = 1;
  std::vector<uint8_t> line_;
};

}  // namespace

std::unique_ptr<RowReader> OpenRowReader(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path.string(), "image not found");
  const std::string ext = LowerExtension(path);
  if (ext == ".jpg" || ext == ".jpeg") return std::make_unique<JpegRowReader>(path);
  if (ext == ".png") return std::make_unique<PngRowReader>(path);
  if (ext == ".exr") return std::make_unique<ExrRowReader>(path);
  if (ext == ".tif" || ext == ".tiff") return std::make_unique<TiffRowReader>(path);
  throw InputError(path.string(), "unsupported image format '" + ext + "' (JPEG, PNG, TIFF or OpenEXR)");
}

std::unique_ptr<RowReader> OpenJpegMemory(const uint8_t* data, size_t size, const std::string& name,
                                          bool force_grey) {
  return std::make_unique<JpegRowReader>(fs::path(name), data, size, force_grey);
}

cv::Mat ReadAllRows(RowReader& reader) {
  cv::Mat image(reader.height(), reader.width(), reader.type());
  reader.ReadRows(reader.height(), &image);
  return image;
}

}  // namespace ptm
