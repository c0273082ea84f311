#include "publish/tile_codec.h"

#include <jpeglib.h>
#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <cstdio>
#include <cstdlib>

#include "capture/base/error.h"

namespace ptm::publish {
namespace {

struct JpegError {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void OnJpegError(j_common_ptr info) {
  JpegError* error = reinterpret_cast<JpegError*>(info->err);
  info->err->format_message(info, error->message);
  std::longjmp(error->jump, 1);
}

}  // namespace

std::string EncodeJpeg(const cv::Mat& tile, int quality) {
  CV_Assert(tile.depth() == CV_8U && (tile.channels() == 1 || tile.channels() == 3));
  jpeg_compress_struct info;
  JpegError error;
  info.err = jpeg_std_error(&error.manager);
  error.manager.error_exit = OnJpegError;
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  if (setjmp(error.jump)) {
    jpeg_destroy_compress(&info);
    std::free(buffer);
    throw InputError(std::string("JPEG tile encoding failed: ") + error.message);
  }
  jpeg_create_compress(&info);
  jpeg_mem_dest(&info, &buffer, &size);
  info.image_width = tile.cols;
  info.image_height = tile.rows;
  info.input_components = tile.channels();
  info.in_color_space = tile.channels() == 3 ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_set_defaults(&info);
  if (tile.channels() == 3) {
    jpeg_set_colorspace(&info, JCS_RGB);  // No YCbCr: each channel is its own plane.
    for (int c = 0; c < 3; ++c) {
      info.comp_info[c].h_samp_factor = info.comp_info[c].v_samp_factor = 1;
      info.comp_info[c].quant_tbl_no = 0;
    }
  }
  jpeg_set_quality(&info, quality, TRUE);
  info.optimize_coding = FALSE;  // Huffman optimisation: 2-4% smaller, a second pass slower.
  jpeg_start_compress(&info, TRUE);
  while (info.next_scanline < info.image_height) {
    JSAMPROW row =
        const_cast<JSAMPROW>(tile.ptr<unsigned char>(static_cast<int>(info.next_scanline)));
    jpeg_write_scanlines(&info, &row, 1);
  }
  jpeg_finish_compress(&info);
  jpeg_destroy_compress(&info);
  std::string bytes(reinterpret_cast<const char*>(buffer), size);
  std::free(buffer);
  return bytes;
}

cv::Mat DecodeJpeg(const std::string& bytes, int channels) {
  jpeg_decompress_struct info;
  JpegError error;
  info.err = jpeg_std_error(&error.manager);
  error.manager.error_exit = OnJpegError;
  cv::Mat out;
  if (setjmp(error.jump)) {
    jpeg_destroy_decompress(&info);
    throw InputError(std::string("JPEG tile decoding failed: ") + error.message);
  }
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  jpeg_read_header(&info, TRUE);
  info.out_color_space = channels == 3 ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_start_decompress(&info);
  out.create(static_cast<int>(info.output_height), static_cast<int>(info.output_width),
             CV_8UC(channels));
  while (info.output_scanline < info.output_height) {
    JSAMPROW row = out.ptr<unsigned char>(static_cast<int>(info.output_scanline));
    jpeg_read_scanlines(&info, &row, 1);
  }
  jpeg_finish_decompress(&info);
  jpeg_destroy_decompress(&info);
  return out;
}

namespace {
void AppendPng(png_structp png, png_bytep data, png_size_t length) {
  static_cast<std::string*>(png_get_io_ptr(png))
      ->append(reinterpret_cast<const char*>(data), length);
}
}  // namespace

std::string EncodePng(const cv::Mat& tile, int compression_level, bool runs) {
  CV_Assert(tile.depth() == CV_8U && (tile.channels() == 1 || tile.channels() == 3));
  std::string bytes;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw InputError("PNG tile encoding: out of memory");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw InputError("PNG tile encoding failed");
  }
  png_set_write_fn(png, &bytes, AppendPng, nullptr);
  png_set_compression_level(png, compression_level);
  if (runs) png_set_compression_strategy(png, Z_RLE);
  // One filter (Up) instead of libpng's trial of all five on every row: the normal's low
  // bytes are noise that no filter helps, its high bytes and the coverage are smooth.
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
  png_set_IHDR(png, info, tile.cols, tile.rows, 8,
               tile.channels() == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int r = 0; r < tile.rows; ++r)
    png_write_row(png, const_cast<png_bytep>(tile.ptr<unsigned char>(r)));
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return bytes;
}

}  // namespace ptm::publish
