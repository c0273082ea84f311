// Image metadata built byte by byte from the specifications, for the encoding-tag tests and the
// fuzzer's seeds: ICC profiles (ICC.1:2010) with each kind of tone curve, Exif blocks (Exif
// 2.32's TIFF structure) in either byte order, JPEG segments and PNG chunks (with their CRCs)
// spliced into files our writers made, and small TIFFs written through libtiff. Users link
// zlib and libtiff.
#pragma once

#include <tiffio.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

namespace ptm::test {

using Bytes = std::vector<uint8_t>;

// Appends `v` in `bytes` bytes, big-endian unless `little`.
inline void Put(Bytes* out, uint32_t v, int bytes, bool little = false) {
  for (int i = 0; i < bytes; ++i) {
    const int shift = little ? 8 * i : 8 * (bytes - 1 - i);
    out->push_back(static_cast<uint8_t>(v >> shift));
  }
}
inline void PutText(Bytes* out, const std::string& text) {
  out->insert(out->end(), text.begin(), text.end());
}
inline void PadTo4(Bytes* out) {
  while (out->size() % 4) out->push_back(0);
}

inline Bytes ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}
inline void WriteBytes(const std::filesystem::path& path, const Bytes& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
}

// ---- ICC --------------------------------------------------------------------------------
inline Bytes IccCurv(const std::vector<uint16_t>& entries) {
  Bytes t;
  PutText(&t, "curv");
  Put(&t, 0, 4);
  Put(&t, static_cast<uint32_t>(entries.size()), 4);
  for (uint16_t e : entries) Put(&t, e, 2);
  return t;
}
inline Bytes IccGamma(double gamma) {
  return IccCurv({static_cast<uint16_t>(std::lround(gamma * 256))});
}
// A table of `n` entries of `decode` (code value 0..1 -> linear 0..1).
template <typename F>
Bytes IccTable(int n, F decode) {
  std::vector<uint16_t> entries;
  for (int i = 0; i < n; ++i)
    entries.push_back(static_cast<uint16_t>(std::lround(65535 * decode(i / (n - 1.0)))));
  return IccCurv(entries);
}
inline Bytes IccPara(int type, const std::vector<double>& params) {
  Bytes t;
  PutText(&t, "para");
  Put(&t, 0, 4);
  Put(&t, static_cast<uint32_t>(type), 2);
  Put(&t, 0, 2);
  for (double p : params)
    Put(&t, static_cast<uint32_t>(static_cast<int32_t>(std::lround(p * 65536))), 4);
  return t;
}
// sRGB's curve as ICC type 3 parameters (g, a, b, c, d).
inline std::vector<double> SrgbPara() {
  return {2.4, 1 / 1.055, 0.055 / 1.055, 1 / 12.92, 0.04045};
}
inline double SrgbDecode(double v) {
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

// A v2 textDescriptionType: the ASCII description, then empty Unicode and ScriptCode parts.
inline Bytes IccDesc(const std::string& text) {
  Bytes t;
  PutText(&t, "desc");
  Put(&t, 0, 4);
  Put(&t, static_cast<uint32_t>(text.size() + 1), 4);
  PutText(&t, text);
  t.push_back(0);
  Put(&t, 0, 4), Put(&t, 0, 4), Put(&t, 0, 2), t.push_back(0);
  t.resize(t.size() + 67, 0);
  return t;
}
// A v4 multiLocalizedUnicodeType with one en-US record of `text` (each char one UTF-16 unit).
inline Bytes IccMluc(const std::u16string& text) {
  Bytes t;
  PutText(&t, "mluc");
  Put(&t, 0, 4);
  Put(&t, 1, 4), Put(&t, 12, 4);
  PutText(&t, "enUS");
  Put(&t, static_cast<uint32_t>(2 * text.size()), 4), Put(&t, 28, 4);
  for (char16_t c : text) Put(&t, c, 2);
  return t;
}

// A profile of `space` ("RGB " or "GRAY") holding `tags` (signature, data) in order; tags with
// identical data share one copy, as real profiles share their TRCs.
inline Bytes IccProfile(const std::vector<std::pair<std::string, Bytes>>& tags,
                        const std::string& space = "RGB ") {
  Bytes p(128, 0);
  auto set = [&](size_t at, const std::string& text) {
    std::copy(text.begin(), text.end(), p.begin() + at);
  };
  set(4, "ptmk"), set(12, "mntr"), set(16, space), set(20, "XYZ "), set(36, "acsp");
  p[8] = 2, p[9] = 0x10;  // Version 2.1.
  Put(&p, static_cast<uint32_t>(tags.size()), 4);
  const size_t table = p.size();
  p.resize(table + 12 * tags.size(), 0);
  PadTo4(&p);
  std::vector<std::pair<uint32_t, uint32_t>> placed;  // Offset, size of each tag.
  for (size_t i = 0; i < tags.size(); ++i) {
    size_t same = i;
    for (size_t j = 0; j < i; ++j)
      if (tags[j].second == tags[i].second) same = j;
    if (same < i) {
      placed.push_back(placed[same]);
    } else {
      placed.emplace_back(static_cast<uint32_t>(p.size()),
                          static_cast<uint32_t>(tags[i].second.size()));
      p.insert(p.end(), tags[i].second.begin(), tags[i].second.end());
      PadTo4(&p);
    }
    Bytes entry;
    PutText(&entry, tags[i].first);
    Put(&entry, placed[i].first, 4), Put(&entry, placed[i].second, 4);
    std::copy(entry.begin(), entry.end(), p.begin() + table + 12 * i);
  }
  Bytes size;
  Put(&size, static_cast<uint32_t>(p.size()), 4);
  std::copy(size.begin(), size.end(), p.begin());
  return p;
}
// An RGB profile whose three TRCs are `trc`, described by `desc`.
inline Bytes RgbProfile(const Bytes& trc, const std::string& desc = "test profile") {
  return IccProfile({{"desc", IccDesc(desc)}, {"rTRC", trc}, {"gTRC", trc}, {"bTRC", trc}});
}

// ---- Exif -------------------------------------------------------------------------------
// An Exif block (the TIFF structure after "Exif\0\0"): IFD0 with the Exif IFD pointer, the Exif
// IFD with ColorSpace `space` and, when `interop` is given, an Interoperability IFD with that
// index (3 characters and a NUL, inline).
inline Bytes ExifBlock(bool big_endian, uint16_t space, const std::string& interop = "") {
  const bool le = !big_endian;
  Bytes t;
  PutText(&t, big_endian ? "MM" : "II");
  Put(&t, 42, 2, le), Put(&t, 8, 4, le);
  auto entry = [&](uint16_t tag, uint16_t type, uint32_t count, uint32_t value,
                   bool short_value = false) {
    Put(&t, tag, 2, le), Put(&t, type, 2, le), Put(&t, count, 4, le);
    if (short_value)
      Put(&t, value, 2, le), Put(&t, 0, 2, le);
    else
      Put(&t, value, 4, le);
  };
  const uint32_t exif_at = 8 + 2 + 12 + 4, entries = interop.empty() ? 1 : 2;
  Put(&t, 1, 2, le), entry(0x8769, 4, 1, exif_at), Put(&t, 0, 4, le);
  const uint32_t interop_at = exif_at + 2 + 12 * entries + 4;
  Put(&t, static_cast<uint32_t>(entries), 2, le);
  entry(0xA001, 3, 1, space, true);
  if (!interop.empty()) entry(0xA005, 4, 1, interop_at);
  Put(&t, 0, 4, le);
  if (!interop.empty()) {
    Put(&t, 1, 2, le);
    Put(&t, 0x0001, 2, le), Put(&t, 2, 2, le), Put(&t, 4, 4, le);
    PutText(&t, interop.substr(0, 3)), t.push_back(0);
    Put(&t, 0, 4, le);
  }
  return t;
}

// ---- JPEG and PNG containers -------------------------------------------------------------
inline Bytes JpegSegment(uint8_t marker, const Bytes& payload) {
  Bytes s = {0xFF, marker};
  Put(&s, static_cast<uint32_t>(payload.size() + 2), 2);
  s.insert(s.end(), payload.begin(), payload.end());
  return s;
}
inline Bytes ExifSegment(const Bytes& exif) {
  Bytes payload = {'E', 'x', 'i', 'f', 0, 0};
  payload.insert(payload.end(), exif.begin(), exif.end());
  return JpegSegment(0xE1, payload);
}
// APP2 segments carrying `profile` in `chunks` pieces, in the order `order` (1-based
// sequence numbers; empty: in sequence).
inline std::vector<Bytes> IccSegments(const Bytes& profile, int chunks,
                                      std::vector<int> order = {}) {
  if (order.empty())
    for (int i = 1; i <= chunks; ++i) order.push_back(i);
  const size_t piece = (profile.size() + chunks - 1) / chunks;
  std::vector<Bytes> out;
  for (int seq : order) {
    Bytes payload;
    PutText(&payload, std::string("ICC_PROFILE") + '\0');
    payload.push_back(static_cast<uint8_t>(seq)), payload.push_back(static_cast<uint8_t>(chunks));
    const size_t from = piece * (seq - 1), to = std::min(profile.size(), from + piece);
    payload.insert(payload.end(), profile.begin() + from, profile.begin() + to);
    out.push_back(JpegSegment(0xE2, payload));
  }
  return out;
}
// `jpeg` with `segments` inserted right after its SOI marker.
inline Bytes WithJpegSegments(const Bytes& jpeg, const std::vector<Bytes>& segments) {
  Bytes out(jpeg.begin(), jpeg.begin() + 2);
  for (const Bytes& s : segments) out.insert(out.end(), s.begin(), s.end());
  out.insert(out.end(), jpeg.begin() + 2, jpeg.end());
  return out;
}

inline Bytes PngChunk(const std::string& type, const Bytes& data) {
  Bytes c;
  Put(&c, static_cast<uint32_t>(data.size()), 4);
  PutText(&c, type);
  c.insert(c.end(), data.begin(), data.end());
  uLong crc = crc32(0, reinterpret_cast<const Bytef*>(type.data()), 4);
  crc = crc32(crc, data.data(), static_cast<uInt>(data.size()));
  Put(&c, static_cast<uint32_t>(crc), 4);
  return c;
}
inline Bytes IccpChunkData(const std::string& name, const Bytes& profile) {
  Bytes d;
  PutText(&d, name);
  d.push_back(0), d.push_back(0);
  uLongf size = compressBound(static_cast<uLong>(profile.size()));
  Bytes z(size);
  compress2(z.data(), &size, profile.data(), static_cast<uLong>(profile.size()), 9);
  d.insert(d.end(), z.begin(), z.begin() + static_cast<long>(size));
  return d;
}
inline Bytes GamaChunkData(uint32_t value) {
  Bytes d;
  Put(&d, value, 4);
  return d;
}
// `png` with `chunks` inserted right after its IHDR chunk (signature 8 + IHDR 25 bytes).
inline Bytes WithPngChunks(const Bytes& png, const std::vector<Bytes>& chunks) {
  Bytes out(png.begin(), png.begin() + 33);
  for (const Bytes& c : chunks) out.insert(out.end(), c.begin(), c.end());
  out.insert(out.end(), png.begin() + 33, png.end());
  return out;
}

// A 4x2 RGB TIFF of `bits` per sample (32: float) holding `profile` (none when empty).
inline bool WriteTiff(const std::filesystem::path& path, int bits, const Bytes& profile) {
  TIFF* t = TIFFOpen(path.c_str(), "w");
  if (!t) return false;
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, 4);
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, 2);
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 3);
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, bits);
  TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, bits == 32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT);
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_RGB);
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  if (!profile.empty())
    TIFFSetField(t, TIFFTAG_ICCPROFILE, static_cast<uint32_t>(profile.size()), profile.data());
  std::vector<uint8_t> row(4 * 3 * bits / 8, 0);
  bool ok = true;
  for (uint32_t r = 0; r < 2; ++r) ok = ok && TIFFWriteScanline(t, row.data(), r, 0) == 1;
  TIFFClose(t);
  return ok;
}

}  // namespace ptm::test
