// ReadEncodingTag: the containers. JPEG segments and PNG chunks are walked with our own
// bounded reads (the metadata only, never the image data); TIFF through libtiff; the tag
// blocks themselves in icc_profile.cpp and exif.cpp.
#include "capture/codecs/encoding_tags.h"

#include <tiffio.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "capture/base/error.h"
#include "capture/codecs/exif.h"
#include "capture/codecs/icc_profile.h"
#include "capture/codecs/image_io.h"
#include "capture/codecs/tag_bytes.h"

namespace ptm {
namespace fs = std::filesystem;

namespace tags {
EncodingTag Tagged(Encoding encoding, std::string evidence) {
  encoding.source = "file tags: " + evidence;
  return {std::move(encoding), std::move(evidence), false};
}

EncodingTag Nothing(std::string evidence, bool damaged) {
  return {std::nullopt, std::move(evidence), damaged};
}

std::optional<Encoding> GammaEncoding(double gamma) {
  if (!std::isfinite(gamma) || gamma <= 0.2 || gamma > 5) return std::nullopt;
  if (std::abs(gamma - 1) <= 1e-3) return Encoding::Linear();
  return Encoding::Gamma(gamma);
}
}  // namespace tags

namespace {

bool SameEncoding(const Encoding& a, const Encoding& b) {
  return a.transfer == b.transfer &&
         (a.transfer != Transfer::kGamma || std::abs(a.gamma - b.gamma) <= kGammaAgreement);
}

// The tag blocks a file holds, highest precedence first, judged: the first sound one decides
// (an encoding, or that it says nothing). Damaged ones yield, and the evidence names them;
// sound lower ones that disagree with the decision are named too.
EncodingTag Decide(const std::vector<EncodingTag>& blocks) {
  std::string ignored;
  for (size_t i = 0; i < blocks.size(); ++i) {
    if (blocks[i].damaged) {
      ignored += (ignored.empty() ? "" : "; ") + blocks[i].evidence;
      continue;
    }
    std::string evidence = blocks[i].evidence;
    for (size_t j = i + 1; j < blocks.size(); ++j)
      if (!blocks[j].damaged && blocks[j].encoding &&
          !(blocks[i].encoding && SameEncoding(*blocks[i].encoding, *blocks[j].encoding)))
        evidence += "; not used: " + blocks[j].evidence;
    if (!ignored.empty()) evidence += "; ignored: " + ignored;
    EncodingTag out =
        blocks[i].encoding ? tags::Tagged(*blocks[i].encoding, evidence) : tags::Nothing(evidence);
    out.damaged = !ignored.empty();
    return out;
  }
  return tags::Nothing(ignored.empty() ? "" : "ignored: " + ignored, !ignored.empty());
}

// A file read front to back with every length checked against what is left before anything
// is allocated for it. Failures are InputErrors naming the file.
class TagFile {
 public:
  explicit TagFile(const fs::path& path) : path_(path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw InputError(path.string(), "image not found");
    size_ = static_cast<uint64_t>(fs::file_size(path, ec));
    file_.reset(std::fopen(path.c_str(), "rb"));
    if (ec || !file_) throw InputError(path.string(), "cannot open image");
  }
  uint64_t size() const { return size_; }
  uint64_t position() const { return position_; }
  uint64_t left() const { return size_ - position_; }
  bool AtEnd() const { return position_ >= size_; }
  [[noreturn]] void Fail(const std::string& problem) const {
    throw InputError(path_.string(), problem);
  }

  // `count` bytes, or InputError saying that `what` runs past the end of the file.
  std::vector<uint8_t> Read(uint64_t count, const std::string& what) {
    Check(count, what);
    std::vector<uint8_t> bytes(static_cast<size_t>(count));
    if (count && std::fread(bytes.data(), 1, bytes.size(), file_.get()) != bytes.size())
      Fail("cannot read " + what);
    position_ += count;
    return bytes;
  }
  uint8_t Byte(const char* what) {
    Check(1, what);
    const int c = std::fgetc(file_.get());
    if (c == EOF) Fail(std::string("cannot read ") + what);
    ++position_;
    return static_cast<uint8_t>(c);
  }
  void Skip(uint64_t count, const std::string& what) {
    Check(count, what);
    if (std::fseek(file_.get(), static_cast<long>(count), SEEK_CUR) != 0)
      Fail("cannot read " + what);
    position_ += count;
  }

 private:
  void Check(uint64_t count, const std::string& what) const {
    if (count > left())
      Fail("truncated or corrupt: " + what + " at offset " + std::to_string(position_) +
           " claims " + std::to_string(count) + " bytes, " + std::to_string(left()) +
           " are left in the file's " + std::to_string(size_));
  }
  struct Closer {
    void operator()(FILE* f) const { std::fclose(f); }
  };
  fs::path path_;
  std::unique_ptr<FILE, Closer> file_;
  uint64_t size_ = 0, position_ = 0;
};

uint32_t BigEndian32(const uint8_t* p) {
  return uint32_t{p[0]} << 24 | uint32_t{p[1]} << 16 | uint32_t{p[2]} << 8 | p[3];
}

// ---- JPEG -------------------------------------------------------------------------------
// An APP2 ICC profile's chunks: "ICC_PROFILE\0", sequence number (1..count), count, data.
struct IccChunks {
  std::vector<std::vector<uint8_t>> chunks;  // By sequence number - 1.
  int count = 0;
  std::string problem;
  // The first problem found stays: the profile is damaged either way.
  void Add(const std::vector<uint8_t>& segment) {
    const bool whole = segment.size() > 14;
    const int seq = whole ? segment[12] : 0, n = whole ? segment[13] : 0;
    if (count == 0 && n > 0) count = n, chunks.resize(static_cast<size_t>(n));
    std::string found;
    if (!whole)
      found = "an APP2 ICC chunk without data";
    else if (n != count)
      found = "APP2 ICC chunks disagree on their count";
    else if (seq < 1 || seq > count)
      found = "APP2 ICC chunk " + std::to_string(seq) + " of " + std::to_string(count);
    else if (!chunks[seq - 1].empty())
      found = "APP2 ICC chunk " + std::to_string(seq) + " twice";
    else
      chunks[seq - 1].assign(segment.begin() + 14, segment.end());
    if (problem.empty()) problem = found;
  }
  EncodingTag Judge() const {
    if (problem.empty())
      for (int i = 0; i < count; ++i)
        if (chunks[i].empty())
          return tags::Nothing("ICC profile damaged: APP2 chunk " + std::to_string(i + 1) + " of " +
                                   std::to_string(count) + " missing",
                               true);
    if (!problem.empty() || count == 0)
      return tags::Nothing("ICC profile damaged: " + (problem.empty() ? "no chunks" : problem),
                           true);
    std::vector<uint8_t> profile;
    for (const auto& chunk : chunks) profile.insert(profile.end(), chunk.begin(), chunk.end());
    return EncodingFromIccProfile(profile.data(), profile.size());
  }
};

bool StartsWith(const std::vector<uint8_t>& bytes, const char* prefix, size_t n) {
  return bytes.size() >= n && std::memcmp(bytes.data(), prefix, n) == 0;
}

EncodingTag ReadJpegTags(TagFile& file) {
  const std::vector<uint8_t> soi = file.size() >= 2 ? file.Read(2, "SOI") : std::vector<uint8_t>{};
  if (soi.size() != 2 || soi[0] != 0xFF || soi[1] != 0xD8) file.Fail("not a JPEG (no SOI marker)");
  std::vector<uint8_t> exif;
  bool has_exif = false;
  IccChunks icc;
  for (;;) {
    if (file.AtEnd()) file.Fail("truncated JPEG: it ends before its image data");
    if (file.Byte("a marker") != 0xFF) continue;  // Extraneous bytes, which libjpeg skips too.
    uint8_t marker = 0xFF;
    while (marker == 0xFF && !file.AtEnd()) marker = file.Byte("a marker");  // Fill bytes.
    if (marker == 0xDA) break;  // Start of scan: the image data follow.
    if (marker == 0xD9) file.Fail("JPEG ends (EOI) before its image data");
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8) || marker == 0xFF)
      continue;  // No length.
    const std::vector<uint8_t> length_bytes = file.Read(2, "a segment length");
    const int length = length_bytes[0] << 8 | length_bytes[1];
    char name[16];
    std::snprintf(name, sizeof(name), "segment 0x%02X", marker);
    if (length < 2)
      file.Fail(std::string("corrupt JPEG: ") + name + " of length " + std::to_string(length));
    if (marker != 0xE1 && marker != 0xE2) {
      file.Skip(static_cast<uint64_t>(length) - 2, name);
      continue;
    }
    std::vector<uint8_t> segment = file.Read(static_cast<uint64_t>(length) - 2, name);
    if (marker == 0xE1 && !has_exif && StartsWith(segment, "Exif\0\0", 6)) {
      has_exif = true;
      exif.assign(segment.begin() + 6, segment.end());
    } else if (marker == 0xE2 && StartsWith(segment, "ICC_PROFILE\0", 12)) {
      icc.Add(segment);
    }
  }
  std::vector<EncodingTag> blocks;
  if (icc.count > 0 || !icc.problem.empty()) blocks.push_back(icc.Judge());
  if (has_exif) blocks.push_back(EncodingFromExif(exif.data(), exif.size()));
  return Decide(blocks);
}

// ---- PNG --------------------------------------------------------------------------------
// The profile an iCCP chunk holds: keyword, NUL, compression method 0, a zlib stream.
EncodingTag ReadIccp(const std::vector<uint8_t>& data) {
  const auto nul = std::find(data.begin(), data.end(), uint8_t{0});
  const size_t keyword = static_cast<size_t>(nul - data.begin());
  if (nul == data.end() || keyword == 0 || keyword > 79 || keyword + 2 > data.size())
    return tags::Nothing("PNG iCCP chunk damaged: no profile name", true);
  const std::string name =
      "PNG iCCP '" +
      tags::EscapeBytes(std::string_view(reinterpret_cast<const char*>(data.data()), keyword)) +
      "'";
  if (data[keyword + 1] != 0)
    return tags::Nothing(name + " damaged: compression method " + std::to_string(data[keyword + 1]),
                         true);
  z_stream z{};
  if (inflateInit(&z) != Z_OK) return tags::Nothing(name + ": zlib cannot start", true);
  std::vector<uint8_t> profile;
  z.next_in = const_cast<Bytef*>(data.data() + keyword + 2);
  z.avail_in = static_cast<uInt>(data.size() - keyword - 2);
  int status = Z_OK;
  while (status == Z_OK && profile.size() < kMaxIccProfileBytes) {
    const size_t done = profile.size();
    profile.resize(std::min(kMaxIccProfileBytes + 1, done + (size_t{64} << 10)));
    z.next_out = profile.data() + done;
    z.avail_out = static_cast<uInt>(profile.size() - done);
    status = inflate(&z, Z_NO_FLUSH);
    profile.resize(profile.size() - z.avail_out);
    if (status == Z_BUF_ERROR && z.avail_in == 0) break;  // Input ended mid-stream.
  }
  inflateEnd(&z);
  if (status != Z_STREAM_END)
    return tags::Nothing(
        name + " damaged: " +
            (profile.size() > kMaxIccProfileBytes ? "its profile inflates past 16 MiB"
                                                  : "it does not inflate"),
        true);
  EncodingTag tag = EncodingFromIccProfile(profile.data(), profile.size());
  tag.evidence = name + ": " + tag.evidence;
  if (tag.encoding) tag.encoding->source = "file tags: " + tag.evidence;
  return tag;
}

EncodingTag ReadGama(const std::vector<uint8_t>& data) {
  if (data.size() != 4)
    return tags::Nothing("PNG gAMA chunk damaged: " + std::to_string(data.size()) + " bytes", true);
  const uint32_t value = BigEndian32(data.data());
  if (value == 0) return tags::Nothing("PNG gAMA 0 (no gamma)", true);
  // PNG stores 100000 / gamma rounded: 45455 stands for 2.2. The shortest decimal that rounds
  // back to the value stored is the gamma meant.
  double gamma = 100000.0 / value;
  for (int digits = 0; digits <= 6; ++digits) {
    const double step = std::pow(10.0, digits), candidate = std::round(gamma * step) / step;
    if (candidate > 0 && std::llround(100000.0 / candidate) == value) {
      gamma = candidate;
      break;
    }
  }
  char evidence[64];
  std::snprintf(evidence, sizeof(evidence), "PNG gAMA %u: gamma %.6g", value, gamma);
  const std::optional<Encoding> e = tags::GammaEncoding(gamma);
  if (!e) return tags::Nothing(std::string(evidence) + ", outside (0.2, 5]");
  return tags::Tagged(*e, std::string(evidence) + (e->IsLinear() ? " (linear)" : ""));
}

// PNG's cICP (coding-independent code points, H.273): its transfer characteristic.
EncodingTag ReadCicp(const std::vector<uint8_t>& data) {
  if (data.size() != 4)
    return tags::Nothing("PNG cICP chunk damaged: " + std::to_string(data.size()) + " bytes", true);
  const int transfer = data[1];
  const std::string evidence = "PNG cICP transfer " + std::to_string(transfer);
  switch (transfer) {
    case 13:
      return tags::Tagged(Encoding::Srgb(), evidence + " (sRGB)");
    case 8:
      return tags::Tagged(Encoding::Linear(), evidence + " (linear)");
    case 4:
      return tags::Tagged(Encoding::Gamma(2.2), evidence + " (gamma 2.2)");
    case 5:
      return tags::Tagged(Encoding::Gamma(2.8), evidence + " (gamma 2.8)");
    default:
      return tags::Nothing(evidence + " (neither sRGB, linear nor a pure gamma)");
  }
}

// A tag chunk of `kind` (0 cICP, 1 iCCP, 2 sRGB, 3 gAMA): its data and CRC, judged.
EncodingTag JudgePngChunk(int kind, const std::string& type, std::vector<uint8_t> data) {
  const size_t length = data.size() - 4;
  const uint32_t crc = BigEndian32(data.data() + length);
  data.resize(length);
  const uLong computed = crc32(crc32(0, reinterpret_cast<const Bytef*>(type.data()), 4),
                               data.data(), static_cast<uInt>(length));
  if (computed != crc) return tags::Nothing("PNG " + type + " chunk damaged: bad CRC", true);
  if (kind == 0) return ReadCicp(data);
  if (kind == 1) return ReadIccp(data);
  if (kind == 3) return ReadGama(data);
  if (data.size() == 1 && data[0] < 4) return tags::Tagged(Encoding::Srgb(), "PNG sRGB chunk");
  return tags::Nothing("PNG sRGB chunk damaged", true);
}

EncodingTag ReadPngTags(TagFile& file) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  const std::vector<uint8_t> signature =
      file.size() >= 8 ? file.Read(8, "the signature") : std::vector<uint8_t>{};
  if (signature.size() != 8 || std::memcmp(signature.data(), kSignature, 8) != 0)
    file.Fail("not a PNG (no PNG signature)");
  const char* kinds[4] = {"cICP", "iCCP", "sRGB", "gAMA"};  // Precedence order (PNG 3rd edition).
  std::optional<EncodingTag> found[4];
  for (;;) {
    if (file.AtEnd()) file.Fail("truncated PNG: it ends before its image data");
    const uint64_t at = file.position();
    const std::vector<uint8_t> header = file.Read(8, "a chunk header");
    const uint32_t length = BigEndian32(header.data());
    const std::string type(header.begin() + 4, header.end());
    for (char c : type)
      if (!std::isalpha(static_cast<unsigned char>(c)))
        file.Fail("corrupt PNG: a chunk type that is not letters at offset " + std::to_string(at));
    if (length > 0x7FFFFFFFu)
      file.Fail("corrupt PNG: chunk '" + type + "' claims " + std::to_string(length) +
                " bytes (at most 2^31 - 1)");
    const std::string name = "PNG chunk '" + type + "'";
    if (type == "IDAT") break;
    if (type == "IEND") file.Fail("PNG ends (IEND) before its image data");
    const int kind = static_cast<int>(std::find(kinds, kinds + 4, type) - kinds);
    if (kind == 4 || found[kind]) {  // Not a tag, or a second one (the first counts, as in libpng).
      file.Skip(uint64_t{length} + 4, name);
      continue;
    }
    // Sizes no sound chunk has are not read: a forged length allocates nothing.
    const uint32_t expected[4] = {4, 0, 1, 4};
    if ((expected[kind] && length != expected[kind]) ||
        length > kMaxIccProfileBytes + (size_t{1} << 20)) {
      file.Skip(uint64_t{length} + 4, name);
      found[kind] = tags::Nothing(
          "PNG " + type + " chunk damaged: " + std::to_string(length) + " bytes", true);
      continue;
    }
    found[kind] = JudgePngChunk(kind, type, file.Read(uint64_t{length} + 4, name));
  }
  std::vector<EncodingTag> blocks;
  for (auto& tag : found)
    if (tag) blocks.push_back(*tag);
  return Decide(blocks);
}

// ---- TIFF and OpenEXR ---------------------------------------------------------------------
EncodingTag ReadTiffTags(const fs::path& path) {
  TIFFSetErrorHandler(nullptr);
  TIFFSetWarningHandler(nullptr);
  struct Closer {
    void operator()(TIFF* t) const { TIFFClose(t); }
  };
  std::unique_ptr<TIFF, Closer> tiff(TIFFOpen(path.c_str(), "r"));
  if (!tiff) throw InputError(path.string(), "cannot open TIFF (corrupt or not a TIFF)");
  uint16_t format = SAMPLEFORMAT_UINT;
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_SAMPLEFORMAT, &format);
  uint32_t size = 0;
  void* profile = nullptr;
  const bool has_profile =
      TIFFGetField(tiff.get(), TIFFTAG_ICCPROFILE, &size, &profile) == 1 && profile;
  if (format == SAMPLEFORMAT_IEEEFP)
    return tags::Tagged(
        Encoding::Linear(),
        has_profile
            ? "float TIFF: linear (float samples hold light; the ICC profile's curves are not used)"
            : "float TIFF: linear");
  if (!has_profile) return tags::Nothing("");
  return Decide({EncodingFromIccProfile(static_cast<const uint8_t*>(profile), size)});
}

EncodingTag ReadExrTags(TagFile& file) {
  const std::vector<uint8_t> magic =
      file.size() >= 4 ? file.Read(4, "the magic number") : std::vector<uint8_t>{};
  if (magic.size() != 4 || std::memcmp(magic.data(), "\x76\x2f\x31\x01", 4) != 0)
    file.Fail("not an OpenEXR file (no magic number)");
  return tags::Tagged(Encoding::Linear(), "OpenEXR: linear");
}

}  // namespace

EncodingTag ReadEncodingTag(const fs::path& path) {
  const std::string ext = LowerExtension(path);
  const bool jpeg = ext == ".jpg" || ext == ".jpeg", png = ext == ".png", exr = ext == ".exr";
  const bool tiff = ext == ".tif" || ext == ".tiff";
  if (!jpeg && !png && !exr && !tiff)
    throw InputError(path.string(),
                     "unsupported image format '" + ext + "' (JPEG, PNG, TIFF or OpenEXR)");
  TagFile file(path);
  if (jpeg) return ReadJpegTags(file);
  if (png) return ReadPngTags(file);
  if (exr) return ReadExrTags(file);
  return ReadTiffTags(path);
}

}  // namespace ptm
