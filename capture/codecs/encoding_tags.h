// What an image file's own metadata says about how its values encode light (docs/formats.md,
// "Encoding tags"): the first stage of `ptm capture`'s choice of a capture's Encoding, before
// the Lambertian test that runs when the files say nothing.
//
//   JPEG  an APP2 ICC profile (its chunks reassembled in sequence order), else APP1 Exif:
//         ColorSpace 1 = sRGB; 0xFFFF (uncalibrated) with the Interoperability index "R03"
//         = Adobe RGB, gamma 563/256. JFIF alone says nothing.
//   PNG   cICP, then iCCP, then sRGB, then gAMA (PNG's own precedence), from the chunks before
//         the first IDAT; gAMA's value v means gamma 100000 / v (100000: linear).
//   TIFF  float samples (SampleFormat 3): linear; else an ICC profile (tag 34675).
//   EXR   linear, always.
// An ICC profile speaks through its tone curves (rTRC, gTRC, bTRC or kTRC; icc_profile.h).
//
// What is an error and what is merely odd:
//   * InputError naming the file: it cannot be read, it is not the format its extension
//     says, or its structure breaks before the image data (a chunk or segment that runs past
//     the end of the file, a file that ends before its image data). The image readers refuse
//     the same files.
//   * "Says nothing" (no encoding, `damaged` set, the evidence saying what was wrong): a tag
//     block that is damaged inside a sound file (a truncated Exif, an ICC tag table pointing
//     outside its profile, an iCCP that does not inflate, a bad CRC on a tag chunk). A damaged
//     block yields to the next one in precedence; a sound one whose curves are neither sRGB,
//     linear nor a gamma does not (that would be a confident guess): it says nothing.
//
// Capture/encoding.h is used for its type and inline constructors only: ptm_codecs does not
// link ptm_capture, which stands above it.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "capture/encoding.h"

namespace ptm {

struct EncodingTag {
  // What the file's tags say, its source "file tags: <evidence>"; empty when they say nothing.
  std::optional<Encoding> encoding;
  // Which tag says so: "PNG sRGB chunk", "EXIF ColorSpace 1 (sRGB)", "ICC profile 'sRGB
  // IEC61966-2.1': parametric TRC = sRGB", "PNG gAMA 1.0 (linear)", "OpenEXR: linear",
  // "float TIFF: linear". Without an encoding: "" when the file has no such tags, else why
  // the tags it has say nothing ("ICC profile 'X': TRC table of 256 entries fits neither sRGB
  // nor a gamma"). Text quoted from the file is escaped (no control or non-ASCII bytes).
  std::string evidence;
  // A tag block was present but damaged and ignored (the evidence says which and where).
  bool damaged = false;
};

// Reads the tags of a JPEG, PNG, TIFF or OpenEXR file (by extension, as OpenRowReader).
// Reads the metadata only (for JPEG and PNG, the bytes before the image data). Throws
// InputError naming the file as above; nothing else.
EncodingTag ReadEncodingTag(const std::filesystem::path& path);

namespace tags {
// `encoding` tagged with its source "file tags: <evidence>".
EncodingTag Tagged(Encoding encoding, std::string evidence);
// Says nothing, for the reason given.
EncodingTag Nothing(std::string evidence, bool damaged = false);
// A gamma read from a file: linear within 0.001 of 1; empty (the caller says why) outside
// (0.2, 5], the range ParseEncoding accepts.
std::optional<Encoding> GammaEncoding(double gamma);
}  // namespace tags

}  // namespace ptm
