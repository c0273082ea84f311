#include "capture/codecs/icc_profile.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "capture/codecs/srgb.h"
#include "capture/codecs/tag_bytes.h"

namespace ptm {
namespace {
using tags::ByteView;
using tags::TagDamage;

constexpr uint32_t Sig(const char (&s)[5]) {
  return uint32_t{static_cast<uint8_t>(s[0])} << 24 | uint32_t{static_cast<uint8_t>(s[1])} << 16 |
         uint32_t{static_cast<uint8_t>(s[2])} << 8 | static_cast<uint8_t>(s[3]);
}

constexpr uint64_t kHeaderBytes = 128;
constexpr size_t kParaSamples = 1024;  // A parametric curve is judged as a table of this size.
constexpr size_t kFitSamples = 4096;   // The gamma fit uses at most this many table entries.
// Longer tables are not judged: 16-bit code values need no more entries, real profiles hold at
// most 4096, and judging 8 million entries (a 16 MiB profile) would take 2 s.
constexpr uint32_t kMaxTableEntries = 65536;

std::string Format(const char* format, double value) {
  char text[48];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}
std::string Percent(double fraction) { return Format("%.2f%%", 100 * fraction); }

// A tone curve as read: the identity, an exact gamma, or samples (code value x -> linear y,
// both 0..1), each y known within +-resolution.
struct Curve {
  std::string kind;  // "table of 1024 entries", "parametric (type 3)", ...
  bool identity = false;
  std::optional<double> gamma;
  std::vector<double> x, y;
  double resolution = 0;   // Half a step of a table's 16-bit entries; 0 for computed samples.
  std::string not_judged;  // Why the curve is not judged at all (a table too long), if it is not.
};

// The shortest decimal that a fixed-point number stored as `raw` / `scale` stands for (2.2
// for s15Fixed16 144179): the digits below the format's resolution are not the author's.
double ShortestDecimal(int64_t raw, double scale) {
  const double exact = static_cast<double>(raw) / scale;
  for (int digits = 0; digits <= 6; ++digits) {
    const double step = std::pow(10.0, digits);
    const double candidate = std::round(exact * step) / step;
    if (std::llround(candidate * scale) == raw) return candidate;
  }
  return exact;
}

// Largest distance, in code values, between the curve's samples and `encode` (linear -> code,
// increasing), allowing each sample its resolution: near black a 16-bit table cannot resolve a
// steep encoding (a gamma 2.4 table's first 40 of 4096 entries are 0, up to 0.7% of full scale
// in code values), which is the table's rounding, not its curve.
double MaxCodeDeviation(const Curve& c, const std::function<double(double)>& encode) {
  double worst = 0;
  for (size_t i = 0; i < c.x.size(); ++i) {
    const double lo = encode(std::max(0.0, c.y[i] - c.resolution)),
                 hi = encode(std::min(1.0, c.y[i] + c.resolution));
    worst = std::max({worst, lo - c.x[i], c.x[i] - hi});
  }
  return worst;
}

// The gamma whose encoding y^(1/g) best matches x in least squares, over (0.2, 5]: a coarse
// scan in log gamma, then golden-section refinement around its best.
double FitGamma(const Curve& c) {
  const size_t stride = std::max<size_t>(1, c.x.size() / kFitSamples);
  auto cost = [&](double log_gamma) {
    const double inverse = std::exp(-log_gamma);
    double sum = 0;
    for (size_t i = 0; i < c.x.size(); i += stride)
      sum += std::pow(std::pow(c.y[i], inverse) - c.x[i], 2);
    return sum;
  };
  const double lo = std::log(0.2), hi = std::log(5.0);
  constexpr int kScan = 64;
  int best = 0;
  double best_cost = cost(lo);
  for (int k = 1; k <= kScan; ++k)
    if (const double v = cost(lo + (hi - lo) * k / kScan); v < best_cost) best = k, best_cost = v;
  double a = lo + (hi - lo) * std::max(0, best - 1) / kScan,
         b = lo + (hi - lo) * std::min(kScan, best + 1) / kScan;
  const double ratio = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 60; ++it) {
    const double m1 = b - ratio * (b - a), m2 = a + ratio * (b - a);
    if (cost(m1) < cost(m2))
      b = m2;
    else
      a = m1;
  }
  return std::exp((a + b) / 2);
}

// What a curve is as an encoding, or why it is none; `what` completes "<kind> ...".
struct CurveReading {
  std::optional<Encoding> encoding;
  std::string what;
};

CurveReading Classify(const Curve& c) {
  if (!c.not_judged.empty()) return {std::nullopt, c.not_judged};
  if (c.identity) return {Encoding::Linear(), "= linear"};
  if (c.gamma) {
    std::optional<Encoding> e = tags::GammaEncoding(*c.gamma);
    return {e, e ? (e->IsLinear() ? "= linear" : "") : Format("outside (0.2, 5]: %.4g", *c.gamma)};
  }
  for (double y : c.y)
    if (!std::isfinite(y)) return {std::nullopt, "is not finite"};
  const double to_linear = MaxCodeDeviation(c, [](double y) { return y; });
  if (to_linear <= kCurveTolerance)
    return {Encoding::Linear(), "= linear (max deviation " + Percent(to_linear) + ")"};
  const double to_srgb =
      MaxCodeDeviation(c, [](double y) { return LinearToSrgb(static_cast<float>(y)); });
  if (to_srgb <= kCurveTolerance)
    return {Encoding::Srgb(), "= sRGB (max deviation " + Percent(to_srgb) + ")"};
  const double gamma = std::round(FitGamma(c) * 1000) / 1000;
  const double to_gamma = MaxCodeDeviation(c, [gamma](double y) { return std::pow(y, 1 / gamma); });
  const std::optional<Encoding> e = tags::GammaEncoding(gamma);
  if (e && to_gamma <= kCurveTolerance)
    return {e, Format("~ gamma %.4g", gamma) + " (max deviation " + Percent(to_gamma) + ")"};
  return {std::nullopt, "fits neither sRGB (max deviation " + Percent(to_srgb) +
                            ") nor a gamma (best " + Format("%.4g", gamma) + ", max deviation " +
                            Percent(to_gamma) + ")"};
}

// ICC's parametric curves (ICC.1:2010 10.18), clipped to 0..1 as the standard says.
double EvaluatePara(int type, const double* p, double x) {
  const double g = p[0];
  if (type == 0) return std::pow(x, g);
  const double a = p[1], b = p[2];
  const double base = a * x + b;
  switch (type) {
    case 1:
      return base >= 0 ? std::pow(base, g) : 0;
    case 2:
      return base >= 0 ? std::pow(base, g) + p[3] : p[3];
    case 3:
      return x >= p[4] && base >= 0 ? std::pow(base, g) : p[3] * x;
    default:
      return x >= p[4] && base >= 0 ? std::pow(base, g) + p[5] : p[3] * x + p[6];
  }
}

Curve ReadCurve(const ByteView& tag) {
  Curve c;
  const uint32_t type = tag.U32(0);
  if (type == Sig("curv")) {
    const uint32_t n = tag.U32(8);
    if (!tag.Has(12, uint64_t{n} * 2))
      throw TagDamage{"curv of " + std::to_string(n) + " entries runs past its tag"};
    if (n == 0) {
      c.kind = "curv of no entries";
      c.identity = true;
    } else if (n == 1) {
      c.gamma = tag.U16(12) / 256.0;  // u8Fixed8, exact: Adobe RGB's 563/256 is its standard.
      c.kind = "gamma " + Format("%.4g", *c.gamma) + " (curv)";
    }
    if (n <= 1) return c;
    c.kind = "table of " + std::to_string(n) + " entries";
    if (n > kMaxTableEntries) {
      c.not_judged = "is not judged (more than " + std::to_string(kMaxTableEntries) + " entries)";
      return c;
    }
    c.resolution = 0.5 / 65535;
    c.x.resize(n), c.y.resize(n);
    for (uint32_t i = 0; i < n; ++i)
      c.x[i] = static_cast<double>(i) / (n - 1), c.y[i] = tag.U16(12 + 2 * uint64_t{i}) / 65535.0;
    return c;
  }
  if (type != Sig("para"))
    throw TagDamage{"TRC of type '" + tags::FourCc(type) + "' (neither curv nor para)"};
  const int function = tag.U16(8);
  constexpr int kParams[] = {1, 3, 4, 5, 7};
  if (function > 4)
    throw TagDamage{"parametric curve of unknown function type " + std::to_string(function)};
  double p[7] = {};
  for (int i = 0; i < kParams[function]; ++i) p[i] = tag.S32(12 + 4 * i) / 65536.0;
  if (function == 0) {
    c.gamma = ShortestDecimal(tag.S32(12), 65536);
    c.kind = "parametric gamma " + Format("%.4g", *c.gamma) + " (type 0)";
    return c;
  }
  c.kind = "parametric (type " + std::to_string(function) + ")";
  for (size_t i = 0; i < kParaSamples; ++i) {
    const double x = static_cast<double>(i) / (kParaSamples - 1), y = EvaluatePara(function, p, x);
    c.x.push_back(x), c.y.push_back(std::isfinite(y) ? std::clamp(y, 0.0, 1.0) : y);
  }
  return c;
}

// The profile's tag table: each tag's bytes, checked to lie inside the profile.
struct TagTable {
  ByteView profile;
  std::vector<std::pair<uint32_t, ByteView>> tags;
  std::vector<uint32_t> offsets;
  // The tag's bytes (null when absent) and where they start in the profile.
  const ByteView* Find(uint32_t sig, uint32_t* offset = nullptr) const {
    for (size_t i = 0; i < tags.size(); ++i) {
      if (tags[i].first != sig) continue;
      if (offset) *offset = offsets[i];
      return &tags[i].second;
    }
    return nullptr;
  }
};

TagTable ReadTagTable(const ByteView& profile) {
  TagTable table{profile, {}, {}};
  const uint32_t count = profile.U32(kHeaderBytes);
  if (!profile.Has(kHeaderBytes + 4, uint64_t{count} * 12))
    throw TagDamage{"tag table of " + std::to_string(count) + " entries runs past the profile's " +
                    std::to_string(profile.size()) + " bytes"};
  for (uint32_t i = 0; i < count; ++i) {
    const uint64_t entry = kHeaderBytes + 4 + 12 * uint64_t{i};
    const uint32_t sig = profile.U32(entry), offset = profile.U32(entry + 4),
                   size = profile.U32(entry + 8);
    table.tags.emplace_back(sig, profile.Sub(offset, size, "tag '" + tags::FourCc(sig) + "'"));
    table.offsets.push_back(offset);
  }
  return table;
}

// 'text' in quotes (not by operator+: GCC 12's -Wrestrict misfires on "'" + ... + "'").
std::string Quoted(std::string text) {
  text.insert(text.begin(), '\'');
  text.push_back('\'');
  return text;
}

// The profile's description ('desc' of type desc, mluc or text), escaped.
std::string Description(const TagTable& table) {
  const ByteView* tag = table.Find(Sig("desc"));
  if (!tag) return "(no description)";
  const uint32_t type = tag->U32(0);
  if (type == Sig("desc")) {
    const uint32_t count = tag->U32(8);
    return Quoted(tags::EscapeBytes(tag->Sub(12, count, "description").Text(0, count)));
  }
  if (type == Sig("text"))
    return Quoted(tags::EscapeBytes(tag->Text(8, tag->size() - std::min<size_t>(8, tag->size()))));
  if (type != Sig("mluc")) return "(description of type '" + tags::FourCc(type) + "')";
  const uint32_t records = tag->U32(8), record_size = tag->U32(12);
  if (records == 0) return "(empty description)";
  if (record_size < 12)
    throw TagDamage{"description records of " + std::to_string(record_size) + " bytes"};
  uint64_t chosen = 16;  // The first record, unless an English one follows.
  for (uint64_t i = 0; i < records && i < 1024; ++i)
    if (const uint64_t at = 16 + i * record_size; tag->Text(at, 2) == "en") {
      chosen = at;
      break;
    }
  const uint32_t length = tag->U32(chosen + 4), offset = tag->U32(chosen + 8);
  return Quoted(tags::EscapeUtf16Be(tag->Sub(offset, length, "description text")));
}

bool SameEncoding(const std::optional<Encoding>& a, const std::optional<Encoding>& b) {
  return a && b && a->transfer == b->transfer &&
         (a->transfer != Transfer::kGamma || std::abs(a->gamma - b->gamma) <= kGammaAgreement);
}

// "table of 1024 entries = sRGB (max deviation 0.01%)": what a curve is and what it says.
std::string Describe(const Curve& c, const CurveReading& reading) {
  return c.kind + (reading.what.empty() ? "" : " " + reading.what);
}

// The profile's curves read and judged; `name` begins the evidence.
EncodingTag ReadCurves(const TagTable& table, bool grey, const std::string& name) {
  const char* names[3] = {"rTRC", "gTRC", "bTRC"};
  const uint32_t sigs[3] = {Sig("rTRC"), Sig("gTRC"), Sig("bTRC")};
  uint32_t red_offset = 0;
  const ByteView* red = table.Find(grey ? Sig("kTRC") : sigs[0], &red_offset);
  if (!red)
    return tags::Nothing(name + ": no " + (grey ? "kTRC" : "rTRC") + " (a LUT-based profile?)");
  const Curve curve = ReadCurve(*red);
  const CurveReading reading = Classify(curve);
  for (int c = 1; c < 3 && !grey; ++c) {
    uint32_t offset = 0;
    const ByteView* tag = table.Find(sigs[c], &offset);
    if (!tag) return tags::Nothing(name + ": no " + names[c]);
    if (offset == red_offset) continue;  // The same curve, shared (as most profiles do).
    const Curve other = ReadCurve(*tag);
    const CurveReading other_reading = Classify(other);
    if (!SameEncoding(reading.encoding, other_reading.encoding))
      return tags::Nothing(name + ": rTRC " + Describe(curve, reading) + ", but " + names[c] + " " +
                           Describe(other, other_reading));
  }
  const std::string evidence =
      name + ": " + (grey ? "" : "r, g, b ") + "TRC " + Describe(curve, reading);
  if (!reading.encoding) return tags::Nothing(evidence);
  return tags::Tagged(*reading.encoding, evidence);
}

}  // namespace

EncodingTag EncodingFromIccProfile(const uint8_t* data, size_t size) {
  try {
    const ByteView given(data, size);
    if (size < kHeaderBytes + 4)
      throw TagDamage{"only " + std::to_string(size) + " bytes (a header needs 132)"};
    if (given.U32(36) != Sig("acsp")) throw TagDamage{"no 'acsp' signature"};
    const uint32_t declared = given.U32(0);
    if (declared > size)
      throw TagDamage{"declares " + std::to_string(declared) + " bytes, " + std::to_string(size) +
                      " given"};
    if (declared < kHeaderBytes + 4)
      throw TagDamage{"declares " + std::to_string(declared) + " bytes"};
    const ByteView profile(data, declared);
    const TagTable table = ReadTagTable(profile);
    const std::string name = "ICC profile " + Description(table);
    const uint32_t space = profile.U32(16);
    if (space != Sig("RGB ") && space != Sig("GRAY"))
      return tags::Nothing(name + ": colour space '" + tags::FourCc(space) + "', not RGB or grey");
    return ReadCurves(table, space == Sig("GRAY"), name);
  } catch (const TagDamage& damage) {
    return tags::Nothing("ICC profile damaged: " + damage.what, true);
  }
}

}  // namespace ptm
