// libFuzzer harness: our photograph decoders (capture/codecs/row_reader.cpp: libjpeg, libpng, libtiff,
// OpenEXR). The format is sniffed from the magic bytes (anything else is tried as PNG), the
// rows are read band by band as the fit reads them, then the whole image through ReadImage as
// `ptm capture` and `ptm lights` read it.
#include <cstring>

#include "capture/codecs/image_io.h"
#include "capture/codecs/row_reader.h"
#include "tests/fuzz/fuzz_support.h"

namespace {
// A band as the fit allocates it (fit/fitter.cpp reads 16 rows at a time); bands larger than
// this are not read, as the harness would only measure the allocator.
constexpr int kBandRows = 16;
constexpr size_t kMaxBandBytes = size_t{64} << 20;

std::string Extension(const uint8_t* data, size_t size) {
  if (size >= 2 && data[0] == 0xFF && data[1] == 0xD8) return ".jpg";
  if (size >= 4 && std::memcmp(data, "\x76\x2f\x31\x01", 4) == 0) return ".exr";
  if (size >= 4 && (std::memcmp(data, "II*", 4) == 0 || std::memcmp(data, "MM\0*", 4) == 0))
    return ".tif";
  return ".png";
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (Extension(data, size) == ".exr" && !ptm::fuzz::ExrAttributesFit(data, size, true)) return 0;
  const std::filesystem::path path = ptm::fuzz::WriteInput(data, size, Extension(data, size));
  ptm::fuzz::Parse(path.string(), [&] {
    std::unique_ptr<ptm::RowReader> reader = ptm::OpenRowReader(path);
    if (reader->width() < 1 || reader->height() < 1)
      ptm::fuzz::Violation("an image without pixels");
    const size_t band_bytes =
        static_cast<size_t>(reader->width()) * kBandRows * CV_ELEM_SIZE(reader->type());
    if (band_bytes > kMaxBandBytes) return;
    cv::Mat band(kBandRows, reader->width(), reader->type());
    for (int row = 0; row < reader->height(); row += kBandRows)
      reader->ReadRows(std::min(kBandRows, reader->height() - row), &band);
  });
  ptm::fuzz::Parse(path.string(), [&] {
    const cv::Mat image = ptm::ReadImage(path);
    if (image.empty()) ptm::fuzz::Violation("an empty image");
  });
  return 0;
}
