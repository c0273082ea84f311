// What the compact form's writer and reader share (model/compact_model.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace ptm::internal {

inline constexpr const char* kCompactFormat = "ptmkit-compact";
inline constexpr int kCompactFormatVersion = 1;
inline constexpr const char* kCompactWeights = "learned";  // reconstruction.linear.weights.function

// FNV-1a, 64 bits, of a file's bytes: the JSON's record of each image it names.
inline uint64_t Fnv1a64(const unsigned char* data, size_t n) {
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < n; ++i) h = (h ^ data[i]) * 1099511628211ull;
  return h;
}
inline std::string Hex64(uint64_t v) {
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(v));
  return text;
}

// An image's name is a file name in the JSON's folder: not empty, no separator, no leading
// dot (so neither "." nor ".." nor a hidden file), no control character.
inline bool ValidImageName(const std::string& name) {
  if (name.empty() || name.size() > 255 || name[0] == '.') return false;
  for (unsigned char c : name)
    if (c < 0x20 || c == 0x7f || c == '/' || c == '\\') return false;
  return true;
}

inline std::string PlaneName(int k) {
  char name[32];
  std::snprintf(name, sizeof(name), "coeff.%02d", k);
  return name;
}

}  // namespace ptm::internal
