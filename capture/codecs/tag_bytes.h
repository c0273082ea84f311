// Bounds-checked reading of the metadata blocks that the encoding-tag readers parse (ICC
// profiles, Exif's TIFF structure), and escaping of the text they quote. Every read past a
// block's end throws TagDamage, which the readers catch and report as damaged metadata (the
// file "says nothing"): no read is ever out of bounds, whatever the offsets in the file say.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace ptm::tags {

// Metadata that contradicts itself or its bounds; `what` says where (no file name: the caller
// adds the context).
struct TagDamage {
  std::string what;
};

// A view of `size` bytes at `data` (owned elsewhere), read in one byte order.
class ByteView {
 public:
  ByteView() = default;
  ByteView(const uint8_t* data, size_t size, bool big_endian = true)
      : data_(data), size_(size), big_endian_(big_endian) {}

  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }
  bool big_endian() const { return big_endian_; }
  ByteView WithOrder(bool big_endian) const { return ByteView(data_, size_, big_endian); }

  // Whether `count` bytes at `at` lie inside the view (64-bit sums: no wrap-around).
  bool Has(uint64_t at, uint64_t count) const { return at <= size_ && count <= size_ - at; }

  uint8_t U8(uint64_t at) const { return Need(at, 1, "a byte"), data_[at]; }
  uint16_t U16(uint64_t at) const {
    Need(at, 2, "a 16-bit value");
    const uint8_t* p = data_ + at;
    return big_endian_ ? static_cast<uint16_t>(p[0] << 8 | p[1])
                       : static_cast<uint16_t>(p[1] << 8 | p[0]);
  }
  uint32_t U32(uint64_t at) const {
    Need(at, 4, "a 32-bit value");
    const uint8_t* p = data_ + at;
    return big_endian_ ? uint32_t{p[0]} << 24 | uint32_t{p[1]} << 16 | uint32_t{p[2]} << 8 | p[3]
                       : uint32_t{p[3]} << 24 | uint32_t{p[2]} << 16 | uint32_t{p[1]} << 8 | p[0];
  }
  int32_t S32(uint64_t at) const { return static_cast<int32_t>(U32(at)); }

  // `count` bytes at `at`; throws TagDamage naming `what` when they run past the end.
  ByteView Sub(uint64_t at, uint64_t count, const std::string& what) const {
    if (!Has(at, count))
      throw TagDamage{what + " (" + std::to_string(count) + " bytes at offset " +
                      std::to_string(at) + ") runs past the end of its " + std::to_string(size_) +
                      " bytes"};
    return ByteView(data_ + at, static_cast<size_t>(count), big_endian_);
  }
  std::string_view Text(uint64_t at, uint64_t count) const {
    Need(at, count, "text");
    return std::string_view(reinterpret_cast<const char*>(data_ + at), static_cast<size_t>(count));
  }

 private:
  void Need(uint64_t at, uint64_t count, const char* what) const {
    if (!Has(at, count))
      throw TagDamage{std::string(what) + " at offset " + std::to_string(at) +
                      " lies past the end of its " + std::to_string(size_) + " bytes"};
  }
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
  bool big_endian_ = true;
};

// Text quoted from a file, safe for a terminal: printable ASCII as it is (a backslash doubled),
// every other byte as \xNN; longer than `max_chars` is cut with "...". A NUL ends the text.
std::string EscapeBytes(std::string_view bytes, size_t max_chars = 64);

// UTF-16BE text (ICC 'mluc'): printable ASCII as it is, every other code unit as \uNNNN.
std::string EscapeUtf16Be(ByteView text, size_t max_chars = 64);

// A four-character code ("curv", "RGB ") as text, escaped.
std::string FourCc(uint32_t code);

}  // namespace ptm::tags
