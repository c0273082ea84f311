// libFuzzer harness: ReadEncodingTag (capture/codecs/encoding_tags.cpp: JPEG segments, PNG
// chunks and iCCP inflation, TIFF through libtiff, the EXR magic) on the input as a file, the
// format sniffed from its magic bytes (anything else is tried as PNG), then the tag-block
// parsers it calls, EncodingFromIccProfile (icc_profile.cpp) and EncodingFromExif (exif.cpp),
// on the raw bytes. ReadEncodingTag returns or throws InputError naming the file; the block
// parsers never throw. What they return keeps the header's promises: evidence of printable
// ASCII only (bytes quoted from the file escaped), an encoding's source "file tags: " and its
// evidence, a gamma in (0.2, 5], a damaged block saying why.
#include <cstring>

#include "capture/codecs/encoding_tags.h"
#include "capture/codecs/exif.h"
#include "capture/codecs/icc_profile.h"
#include "tests/fuzz/fuzz_support.h"

namespace {
std::string Extension(const uint8_t* data, size_t size) {
  if (size >= 2 && data[0] == 0xFF && data[1] == 0xD8) return ".jpg";
  if (size >= 4 && std::memcmp(data, "\x76\x2f\x31\x01", 4) == 0) return ".exr";
  if (size >= 4 && (std::memcmp(data, "II*", 4) == 0 || std::memcmp(data, "MM\0*", 4) == 0))
    return ".tif";
  return ".png";
}

void CheckTag(const ptm::EncodingTag& tag) {
  for (char c : tag.evidence)
    if (c < 0x20 || c > 0x7E) ptm::fuzz::Violation("a raw control or non-ASCII byte in the evidence");
  if (tag.evidence.size() > 4096) ptm::fuzz::Violation("unbounded evidence");
  if (tag.damaged && tag.evidence.empty()) ptm::fuzz::Violation("damaged without saying why");
  if (!tag.encoding) return;
  if (tag.encoding->source != "file tags: " + tag.evidence) ptm::fuzz::Violation("a source that is not the evidence");
  if (tag.encoding->transfer == ptm::Transfer::kGamma && !(tag.encoding->gamma > 0.2 && tag.encoding->gamma <= 5))
    ptm::fuzz::Violation("a gamma outside (0.2, 5]");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = ptm::fuzz::WriteInput(data, size, Extension(data, size));
  ptm::fuzz::Parse(path.string(), [&] { CheckTag(ptm::ReadEncodingTag(path)); });
  CheckTag(ptm::EncodingFromIccProfile(data, size));
  CheckTag(ptm::EncodingFromExif(data, size));
  return 0;
}
