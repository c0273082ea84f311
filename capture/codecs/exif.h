// What an Exif block says about how a JPEG's values encode light: the TIFF structure after
// APP1's "Exif\0\0" (either byte order), IFD0 -> the Exif IFD (pointer 0x8769) -> ColorSpace
// (0xA001):
//   1       sRGB;
//   2       Adobe RGB (outside the standard, which some cameras write): gamma 563/256;
//   0xFFFF  uncalibrated: then the Interoperability IFD's (0xA005) index (0x0001) decides:
//           "R03" (DCF's Adobe RGB option) means gamma 563/256; anything else says nothing.
// Only these three IFDs are visited, each once: a loop of IFD pointers cannot recur.
#pragma once

#include <cstddef>
#include <cstdint>

#include "capture/codecs/encoding_tags.h"

namespace ptm {

// Adobe RGB (1998)'s gamma, 2 + 51/256, as its specification defines it.
inline constexpr double kAdobeRgbGamma = 563.0 / 256.0;

// The encoding `size` bytes of Exif (starting at the TIFF header, after "Exif\0\0") state;
// evidence begins "EXIF". A damaged block says nothing with `damaged` set. Never throws.
EncodingTag EncodingFromExif(const uint8_t* data, size_t size);

}  // namespace ptm
