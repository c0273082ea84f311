#include "capture/encoding.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "capture/codecs/srgb.h"

namespace ptm {

std::string Encoding::Name() const {
  switch (transfer) {
    case Transfer::kSrgb: return "srgb";
    case Transfer::kLinear: return "linear";
    case Transfer::kGamma: {
      char text[32];
      std::snprintf(text, sizeof(text), "gamma %.4g", gamma);
      return text;
    }
  }
  return "?";
}

bool Encoding::SameTransfer(const Encoding& other) const {
  if (transfer != other.transfer) return false;
  return transfer != Transfer::kGamma || std::abs(gamma - other.gamma) < 1e-6;
}

float Encoding::ToLinear(float code) const {
  switch (transfer) {
    case Transfer::kLinear: return code;
    case Transfer::kSrgb: return code < 0 ? code / 12.92f : SrgbToLinear(code);
    case Transfer::kGamma: return code < 0 ? -std::pow(-code, static_cast<float>(gamma)) : std::pow(code, static_cast<float>(gamma));
  }
  return code;
}

float Encoding::ToCode(float linear) const {
  switch (transfer) {
    case Transfer::kLinear: return linear;
    case Transfer::kSrgb: return linear < 0 ? 12.92f * linear : LinearToSrgb(linear);
    case Transfer::kGamma: {
      const float e = static_cast<float>(1.0 / gamma);
      return linear < 0 ? -std::pow(-linear, e) : std::pow(linear, e);
    }
  }
  return linear;
}

std::vector<float> Encoding::DecodeTable(int levels) const {
  std::vector<float> table(static_cast<size_t>(levels));
  for (int i = 0; i < levels; ++i) table[static_cast<size_t>(i)] = ToLinear(static_cast<float>(i) / (levels - 1));
  return table;
}

bool ParseEncoding(const std::string& text, Encoding* encoding) {
  if (text == "srgb" || text == "sRGB") return *encoding = Encoding::Srgb("stated"), true;
  if (text == "linear") return *encoding = Encoding::Linear("stated"), true;
  if (text.rfind("gamma", 0) != 0 || text.size() < 7) return false;
  const char sep = text[5];
  if (sep != ' ' && sep != '=' && sep != ':') return false;
  const std::string number = text.substr(6);
  char* end = nullptr;
  const double g = std::strtod(number.c_str(), &end);
  if (end == number.c_str() || *end != '\0' || !std::isfinite(g) || g <= 0.2 || g > 5) return false;
  *encoding = std::abs(g - 1) < 1e-9 ? Encoding::Linear("stated") : Encoding::Gamma(g, "stated");
  return true;
}

}  // namespace ptm
