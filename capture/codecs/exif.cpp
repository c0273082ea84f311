#include "capture/codecs/exif.h"

#include <cstdio>
#include <vector>

#include "capture/codecs/tag_bytes.h"

namespace ptm {
namespace {
using tags::ByteView;
using tags::TagDamage;

constexpr uint16_t kExifIfdPointer = 0x8769, kInteropIfdPointer = 0xA005;
constexpr uint16_t kColorSpace = 0xA001, kInteropIndex = 0x0001;
enum : uint16_t { kAscii = 2, kShort = 3, kLong = 4, kUndefined = 7, kIfd = 13 };

struct Entry {
  uint16_t tag = 0, type = 0;
  uint32_t count = 0;
  uint64_t value_at = 0;  // Where the 4-byte value (or the offset of a longer one) lies.
};

std::vector<Entry> ReadIfd(const ByteView& tiff, uint32_t offset, const std::string& name) {
  const uint16_t count = tiff.U16(offset);
  tiff.Sub(offset + uint64_t{2}, uint64_t{count} * 12,
           name + " of " + std::to_string(count) + " entries");
  std::vector<Entry> entries(count);
  for (uint16_t i = 0; i < count; ++i) {
    const uint64_t at = offset + uint64_t{2} + 12 * uint64_t{i};
    entries[i] = {tiff.U16(at), tiff.U16(at + 2), tiff.U32(at + 4), at + 8};
  }
  return entries;
}

const Entry* Find(const std::vector<Entry>& entries, uint16_t tag) {
  for (const Entry& e : entries)
    if (e.tag == tag) return &e;
  return nullptr;
}

// A one-value SHORT or LONG (an IFD pointer is a LONG or an IFD).
uint32_t Number(const ByteView& tiff, const Entry& e, const char* name) {
  if (e.count != 1)
    throw TagDamage{std::string(name) + " holds " + std::to_string(e.count) + " values"};
  if (e.type == kShort) return tiff.U16(e.value_at);
  if (e.type == kLong || e.type == kIfd) return tiff.U32(e.value_at);
  throw TagDamage{std::string(name) + " of type " + std::to_string(e.type)};
}

// The Interoperability index ("R98", "R03", "THM"), escaped; "" when absent.
std::string InteropIndex(const ByteView& tiff, const std::vector<Entry>& exif) {
  const Entry* pointer = Find(exif, kInteropIfdPointer);
  if (!pointer) return "";
  const std::vector<Entry> interop = ReadIfd(
      tiff, Number(tiff, *pointer, "the Interoperability IFD pointer"), "the Interoperability IFD");
  const Entry* index = Find(interop, kInteropIndex);
  if (!index || (index->type != kAscii && index->type != kUndefined)) return "";
  const uint64_t at = index->count <= 4 ? index->value_at : tiff.U32(index->value_at);
  return tags::EscapeBytes(
      tiff.Sub(at, index->count, "the Interoperability index").Text(0, index->count), 8);
}

EncodingTag FromColorSpace(const ByteView& tiff, const std::vector<Entry>& exif, uint32_t space) {
  const std::string adobe = ": gamma 563/256";
  if (space == 1) return tags::Tagged(Encoding::Srgb(), "EXIF ColorSpace 1 (sRGB)");
  if (space == 2)
    return tags::Tagged(Encoding::Gamma(kAdobeRgbGamma),
                        "EXIF ColorSpace 2 (Adobe RGB, outside the standard)" + adobe);
  if (space != 0xFFFF) {
    char text[64];
    std::snprintf(text, sizeof(text), "EXIF ColorSpace 0x%04X (neither sRGB nor uncalibrated)",
                  space);
    return tags::Nothing(text);
  }
  const std::string index = InteropIndex(tiff, exif);
  const std::string evidence = "EXIF ColorSpace 0xFFFF (uncalibrated)";
  if (index == "R03")
    return tags::Tagged(Encoding::Gamma(kAdobeRgbGamma),
                        evidence + ", interoperability index 'R03' (Adobe RGB)" + adobe);
  return tags::Nothing(evidence + (index.empty() ? ", no interoperability index"
                                                 : ", interoperability index '" + index + "'"));
}

}  // namespace

EncodingTag EncodingFromExif(const uint8_t* data, size_t size) {
  try {
    const ByteView bytes(data, size);
    const std::string_view order = bytes.Text(0, 2);
    if (order != "II" && order != "MM") throw TagDamage{"no TIFF byte order mark"};
    const ByteView tiff = bytes.WithOrder(order == "MM");
    if (tiff.U16(2) != 42) throw TagDamage{"no TIFF magic number 42"};
    const std::vector<Entry> ifd0 = ReadIfd(tiff, tiff.U32(4), "IFD0");
    const Entry* pointer = Find(ifd0, kExifIfdPointer);
    if (!pointer) return tags::Nothing("EXIF without an Exif IFD (no ColorSpace)");
    const std::vector<Entry> exif =
        ReadIfd(tiff, Number(tiff, *pointer, "the Exif IFD pointer"), "the Exif IFD");
    const Entry* space = Find(exif, kColorSpace);
    if (!space) return tags::Nothing("EXIF without ColorSpace");
    return FromColorSpace(tiff, exif, Number(tiff, *space, "ColorSpace"));
  } catch (const TagDamage& damage) {
    return tags::Nothing("EXIF damaged: " + damage.what, true);
  }
}

}  // namespace ptm
