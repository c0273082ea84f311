// How a capture's pixel values encode light: one notion every stage shares.
//
// A photograph's 8- or 16-bit code values are rarely light: cameras write sRGB (or a plain
// gamma), and only EXR, float TIFF and raw-converted linear files hold linear light. Every
// stage that measures light (register's relit model, the spheres' photometry, the fit's lamp
// falloff and flash powers, censoring) decodes code values to linear light first, with the
// capture's Encoding. The manifest states it ("encoding"), with why it was chosen
// ("encoding_source"): what the files' tags say, a person's --encoding, or the Lambertian test
// (capture/encoding_test.h) when the files say nothing.
#pragma once

#include <string>
#include <vector>

namespace ptm {

enum class Transfer { kSrgb, kLinear, kGamma };

struct Encoding {
  Transfer transfer = Transfer::kSrgb;
  double gamma = 2.2;   // kGamma only: code = linear^(1 / gamma), values normalised to 0..1.
  // Why this encoding: "stated", "file tags: ...", "Lambertian test: ...", "assumed: ...".
  std::string source;

  static Encoding Srgb(std::string why = {}) { return {Transfer::kSrgb, 2.2, std::move(why)}; }
  static Encoding Linear(std::string why = {}) { return {Transfer::kLinear, 1.0, std::move(why)}; }
  static Encoding Gamma(double g, std::string why = {}) { return {Transfer::kGamma, g, std::move(why)}; }

  bool IsLinear() const { return transfer == Transfer::kLinear; }
  // "srgb", "linear" or "gamma 2.2": what the manifest and the model files write.
  std::string Name() const;
  // The same transfer (the source aside).
  bool SameTransfer(const Encoding& other) const;
  // Normalised code value (0..1) to linear light (0..1, 1 = full scale) and back. Values
  // outside 0..1 are extended (the sRGB curve's linear toe below 0, the power above 1).
  float ToLinear(float code) const;
  float ToCode(float linear) const;
  // ToLinear of every code value i / (levels - 1), i = 0..levels - 1 (256 or 65536).
  std::vector<float> DecodeTable(int levels) const;
};

// Parses "srgb", "linear", "gamma 2.2", "gamma=2.2" or "gamma:2.2" (gamma in (0.2, 5]);
// false when `text` is none of these. The result's source is "stated".
bool ParseEncoding(const std::string& text, Encoding* encoding);

}  // namespace ptm
