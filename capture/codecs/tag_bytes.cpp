#include "capture/codecs/tag_bytes.h"

#include <cstdio>

namespace ptm::tags {
namespace {
bool Printable(unsigned c) { return c >= 0x20 && c < 0x7F; }

void AppendEscaped(unsigned code, bool wide, std::string* out) {
  char buffer[8];
  if (code == '\\') {
    *out += "\\\\";
  } else if (Printable(code)) {
    *out += static_cast<char>(code);
  } else {
    std::snprintf(buffer, sizeof(buffer), wide ? "\\u%04X" : "\\x%02X", code);
    *out += buffer;
  }
}
}  // namespace

std::string EscapeBytes(std::string_view bytes, size_t max_chars) {
  std::string out;
  size_t n = 0;
  for (; n < bytes.size() && bytes[n] != '\0' && n < max_chars; ++n)
    AppendEscaped(static_cast<unsigned char>(bytes[n]), false, &out);
  if (n < bytes.size() && bytes[n] != '\0') out += "...";
  return out;
}

std::string EscapeUtf16Be(ByteView text, size_t max_chars) {
  std::string out;
  size_t n = 0;
  const ByteView big = text.WithOrder(true);
  for (; 2 * n + 1 < big.size() && n < max_chars; ++n) {
    const unsigned unit = big.U16(2 * n);
    if (unit == 0) return out;
    AppendEscaped(unit, true, &out);
  }
  if (2 * n + 1 < big.size() && big.U16(2 * n) != 0) out += "...";
  return out;
}

std::string FourCc(uint32_t code) {
  const char text[4] = {static_cast<char>(code >> 24), static_cast<char>(code >> 16),
                        static_cast<char>(code >> 8), static_cast<char>(code)};
  std::string out;
  for (char c : text) AppendEscaped(static_cast<unsigned char>(c), false, &out);
  return out;
}

}  // namespace ptm::tags
