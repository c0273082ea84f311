// What an ICC profile says about how an image's values encode light: its tone reproduction
// curves (device value to linear PCS value), read from the bytes of the profile alone.
//
// Checked: the header (at least 132 bytes, the 'acsp' signature, a declared size no larger
// than the bytes given), the colour space (RGB or grey), the tag table and every tag it points
// to lying inside the declared size. Curves:
//   'curv' 0 entries: linear; 1 entry: the u8Fixed8 gamma; n entries (at most 65536): a
//          table, sRGB when it lies within kCurveTolerance of the sRGB curve, else the
//          least-squares gamma when that lies within kCurveTolerance, else unknown.
//   'para' type 0: its gamma; types 1..4: sRGB, or the closest gamma, as a table.
// An RGB profile's green and blue curves must agree with its red one (the same encoding,
// gammas within kGammaAgreement); a grey profile has 'kTRC'.
#pragma once

#include <cstddef>
#include <cstdint>

#include "capture/codecs/encoding_tags.h"

namespace ptm {

// Largest deviation (in code values, of full scale, beyond a table's own 16-bit rounding) of
// a tabulated or parametric curve from sRGB or a gamma for it to count as that curve: 0.5%,
// 1.3 levels of 8 bits. Code values, not linear light: the sRGB curve and a pure gamma 2.2
// differ by under 0.4% of full scale in linear light but by 3% in code values near black,
// which is where they matter. A 1024-entry table of the sRGB curve measures 0.01%.
inline constexpr double kCurveTolerance = 0.005;
// Gammas of two channels this close are one encoding.
inline constexpr double kGammaAgreement = 0.01;
// Largest profile read from a file (iCCP inflated, JPEG chunks reassembled): real ones are
// under 1 MiB; JPEG's 255 chunks of 64 KiB cannot exceed 16 MiB.
inline constexpr size_t kMaxIccProfileBytes = size_t{16} << 20;

// The encoding `size` bytes of ICC profile state. Evidence begins "ICC profile '<its
// description>'"; a damaged profile says nothing with `damaged` set. Never throws.
EncodingTag EncodingFromIccProfile(const uint8_t* data, size_t size);

}  // namespace ptm
