#include "model/ptm_quantise.h"

#include <algorithm>
#include <charconv>

#include "capture/base/error.h"
#include "model/ptm_jpeg.h"

namespace ptm::internal {
namespace {

// A written scale has 6 significant digits: float coefficients read back from a file carry a
// relative error up to 2^-24 (6e-8), 0.06 of a sixth digit, which the tolerances below absorb so
// the choice of scale is the same for a model read back from our own file.
constexpr int kScaleDigits = 6;
constexpr double kDigitTolerance = 0.25;  // Of a last digit: above float noise, below a digit.
constexpr double kCoverSlack = 5e-6;      // Relative: what kDigitTolerance can take off a scale.
int Decimals(double x) {
  const int magnitude = static_cast<int>(std::floor(std::log10(x) + 1e-6));
  return std::clamp(kScaleDigits - 1 - magnitude, 0, 20);
}

// x rounded up to `decimals` places, up to kDigitTolerance: a scale read back from a file,
// already on the grid but for float noise, stays where it is.
double CeilAt(double x, int decimals) {
  const double p = std::pow(10.0, decimals);
  return std::ceil(x * p - kDigitTolerance) / p;
}

std::string FixedText(double x, int decimals) {
  char buffer[64];
  auto [end, ec] =
      std::to_chars(buffer, buffer + sizeof buffer, x, std::chars_format::fixed, decimals);
  return ec == std::errc() ? std::string(buffer, end) : std::string("1.00000");
}

}  // namespace

// Widening the plane's range to include zero keeps the bias a byte, as in tablet1.ptm and the
// spec's example header.
//
// Chosen this way the map is a fixed point: once the extreme values take the end bytes
// (WritePtmTo), a model read back from the file spans exactly bytes 0 (or the bias) to 255 (or
// the bias) of the same quantiser, so writing it again gives the same file.
Quantiser ChooseQuantiser(double lo, double hi) {
  Quantiser q;
  if (lo == 0 && hi == 0) {
    q.scale_text = "1.00000";
    return q;
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double best = kInf;
  for (int b = 0; b <= 255; ++b) {
    const double below = b == 0 ? (lo < 0 ? kInf : 0.0) : -lo / b;
    const double above = b == 255 ? (hi > 0 ? kInf : 0.0) : hi / (255 - b);
    best = std::min(best, std::max(below, above));
  }
  int decimals = Decimals(best);
  double scale = CeilAt(best, decimals);
  if (Decimals(scale) != decimals) {  // Rounded up to a power of ten: one digit fewer.
    decimals = Decimals(scale);
    scale = CeilAt(best, decimals);
  }
  q.scale_text = FixedText(scale, decimals);
  internal::ParseDouble(q.scale_text, &q.scale);
  for (int b = 0; b <= 255; ++b) {
    if (b * q.scale >= -lo * (1 - kCoverSlack) && (255 - b) * q.scale >= hi * (1 - kCoverSlack)) {
      q.bias = b;
      break;
    }
  }
  return q;
}

std::array<Quantiser, 6> ChooseQuantisers(const std::array<Range, 6>& range, const std::string& target) {
  std::array<Quantiser, 6> q;
  for (int k = 0; k < 6; ++k) {
    q[k] = ChooseQuantiser(range[k].lo, range[k].hi);
    if (!(q[k].scale <= kMaxPtmScale))
      throw InputError(target, "coefficient " + std::to_string(k) + " spans more than a PTM holds");
  }
  return q;
}

void CheckPtmShape(const Model& m, PtmFormat format, const std::string& target) {
  if (m.basis != Basis::kPtm)
    throw InputError(target, "a .ptm holds the PTM basis only, this model uses " + BasisName(m.basis) +
                                 " (write it as .rti or .exr instead)");
  if (format == PtmFormat::kLrgb && m.factoring != Factoring::kMalzbender && m.factoring != Factoring::kLength)
    throw InputError(target,
                     "PTM_FORMAT_LRGB needs the malzbender or length factoring (colour = chroma * L), this model uses " +
                         FactoringName(m.factoring) + (m.channels == 1 ? " (grey)" : ""));
  if (format == PtmFormat::kRgb && (m.factoring != Factoring::kRgb || m.channels != 3))
    throw InputError(target, "PTM_FORMAT_RGB needs the rgb factoring with 3 channels, this model uses " +
                                 FactoringName(m.factoring) + " with " + std::to_string(m.channels) + " channel(s)");
  if (m.linear_light)
    throw InputError(target,
                     "PTM viewers show coefficients as display (sRGB) values, this model is in linear light "
                     "(fit it without linear light for a .ptm)");
}

std::string PtmHeaderText(int width, int height, PtmFormat format, const std::array<Quantiser, 6>& q) {
  std::string h = "PTM_1.2\n";
  h += format == PtmFormat::kLrgb ? "PTM_FORMAT_LRGB\n" : "PTM_FORMAT_RGB\n";
  h += std::to_string(width) + "\n" + std::to_string(height) + "\n";
  for (int k = 0; k < 6; ++k) h += q[k].scale_text + (k < 5 ? " " : "\n");
  for (int k = 0; k < 6; ++k) h += std::to_string(q[k].bias) + (k < 5 ? " " : "\n");
  return h;
}

}  // namespace ptm::internal
