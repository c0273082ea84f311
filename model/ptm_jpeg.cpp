// PTM_FORMAT_JPEG_RGB / PTM_FORMAT_JPEG_LRGB (formats.md): the plane table that follows the
// biases, and the planes: greyscale JPEGs coded against a reference plane, optionally inverted,
// with side information that overrides single pixels. Reconstructed exactly as RTIViewer does.
#include "model/ptm_jpeg.h"

#include <algorithm>
#include <limits>
#include <opencv2/core.hpp>

#include "capture/base/error.h"
#include "capture/codecs/row_reader.h"

namespace ptm::internal {
namespace {

// OpenCV's own ceiling on decoded image size (CV_IO_MAX_IMAGE_PIXELS default).
constexpr size_t kMaxJpegPixels = size_t{1} << 30;
constexpr size_t kSideInfoRecord = 5;  // 4-byte big-endian pixel index, 1 value byte.

std::string PlaneName(int p) { return "JPEG plane " + std::to_string(p); }

void CheckPlaneTable(const ByteReader& in, const std::vector<JpegPlaneInfo>& info) {
  const int n = static_cast<int>(info.size());
  std::vector<int> plane_at_step(n, -1);
  for (int p = 0; p < n; ++p) {
    if (info[p].transform == 2)
      in.Fail(PlaneName(p) +
              " uses motion compensation (transform 2), which is not supported "
              "(RTIViewer does not implement it either)");
    if (info[p].transform != 0 && info[p].transform != 1)
      in.Fail(PlaneName(p) + " has unknown transform " + std::to_string(info[p].transform));
    if (plane_at_step[info[p].order] != -1)
      in.Fail("the plane order line is not a permutation of 0.." + std::to_string(n - 1));
    plane_at_step[info[p].order] = p;
  }
  for (int p = 0; p < n; ++p) {
    const int r = info[p].reference;
    if (r == p) in.Fail(PlaneName(p) + " refers to itself");
    if (r >= 0 && info[r].order >= info[p].order)
      in.Fail(PlaneName(p) + " refers to plane " + std::to_string(r) +
              ", which the order line reconstructs after it");
  }
}

void CheckPlaneSizes(const ByteReader& in, const PtmHeader& h,
                     const std::vector<JpegPlaneInfo>& info) {
  if (h.Pixels() > kMaxJpegPixels)
    in.Fail(std::to_string(h.width) + "x" + std::to_string(h.height) +
            " is beyond the largest JPEG plane that can be decoded");
  size_t total = 0;
  for (size_t p = 0; p < info.size(); ++p) {
    if (info[p].side_info_size % kSideInfoRecord != 0)
      in.Fail(PlaneName(static_cast<int>(p)) + ": side information size " +
              std::to_string(info[p].side_info_size) + " is not a multiple of 5");
    if (h.Pixels() / kMaxJpegPixelsPerByte > info[p].compressed_size)  // capture/codecs/row_reader.h
      in.Fail(PlaneName(static_cast<int>(p)) + ": " + std::to_string(info[p].compressed_size) +
              " compressed bytes cannot hold " + std::to_string(h.width) + "x" +
              std::to_string(h.height) + " pixels");
    total += info[p].compressed_size + info[p].side_info_size;
  }
  if (total > in.Remaining())
    in.Fail("truncated: the JPEG planes need " + std::to_string(total) + " bytes, only " +
            std::to_string(in.Remaining()) + " follow the header");
}

// Decodes one plane into file order (row 0 = the image's bottom row, as the JPEG stores it).
std::vector<uint8_t> DecodePlane(const ByteReader& in, const PtmHeader& h, int p,
                                 const std::vector<uint8_t>& jpeg) {
  int w = 0, ht = 0;
  if (jpeg.size() > static_cast<size_t>(std::numeric_limits<int>::max()))
    in.Fail(PlaneName(p) + " is larger than a JPEG decoder takes");
  if (!JpegDimensions(jpeg, &w, &ht)) in.Fail(PlaneName(p) + " is not a JPEG image");
  if (w != h.width || ht != h.height)
    in.Fail(PlaneName(p) + " is " + std::to_string(w) + "x" + std::to_string(ht) +
            ", the header says " + std::to_string(h.width) + "x" + std::to_string(h.height));
  cv::Mat image;
  try {
    std::unique_ptr<RowReader> reader = OpenJpegMemory(jpeg.data(), jpeg.size(), PlaneName(p), true);
    image = ReadAllRows(*reader);
  } catch (const InputError& e) {
    in.Fail(PlaneName(p) + " cannot be decoded: " + e.what());
  }
  if (image.cols != h.width || image.rows != h.height || image.type() != CV_8UC1)
    in.Fail(PlaneName(p) + " decodes to the wrong size");
  std::vector<uint8_t> out(h.Pixels());
  for (int r = 0; r < h.height; ++r)
    std::copy_n(image.ptr<uint8_t>(r), h.width, out.begin() + static_cast<size_t>(r) * h.width);
  return out;
}

// value = ref + decoded - 128 (ref inverted, 255 - ref, for transform 1); RTIViewer adds 256 to
// a negative result, once, and keeps results over 255 as they are.
void Reconstruct(const JpegPlaneInfo& info, const std::vector<uint8_t>& decoded,
                 const std::vector<std::vector<int32_t>>& planes, std::vector<int32_t>* out) {
  out->assign(decoded.begin(), decoded.end());
  if (info.reference < 0) return;  // Transform 1 only inverts a reference.
  const std::vector<int32_t>& ref = planes[info.reference];
  const bool invert = info.transform == 1;
  for (size_t i = 0; i < out->size(); ++i) {
    int32_t v = (invert ? 255 - ref[i] : ref[i]) + decoded[i] - 128;
    if (v < 0) v += 256;
    (*out)[i] = v;
  }
}

// Records count index rows top to bottom, the decoded rows bottom to top: row r is h - 1 - r.
void ApplySideInfo(const ByteReader& in, const PtmHeader& h, int p,
                   const std::vector<uint8_t>& side, std::vector<int32_t>* plane) {
  for (size_t at = 0; at + kSideInfoRecord <= side.size(); at += kSideInfoRecord) {
    const uint32_t index = (uint32_t{side[at]} << 24) | (uint32_t{side[at + 1]} << 16) |
                           (uint32_t{side[at + 2]} << 8) | uint32_t{side[at + 3]};
    if (index >= h.Pixels())
      in.Fail(PlaneName(p) + ": side information names pixel " + std::to_string(index) + " of " +
              std::to_string(h.Pixels()));
    const size_t row = index / h.width, col = index % h.width;
    (*plane)[(h.height - 1 - row) * h.width + col] = side[at + 4];
  }
}

bool IsStartOfFrame(uint8_t marker) {
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

}  // namespace

std::vector<JpegPlaneInfo> ReadJpegHeader(ByteReader& in, const PtmHeader& h) {
  const size_t n = static_cast<size_t>(h.Planes());
  constexpr int64_t kIntMax = std::numeric_limits<int32_t>::max();
  // Each size below 2^40 so their sum cannot overflow; CheckPlaneSizes compares it to the file.
  constexpr int64_t kMaxSize = int64_t{1} << 40;
  ReadIntLine(in, 1, 0, 100, "the JPEG quality line");
  const auto transforms = ReadIntLine(in, n, 0, kIntMax, "the transform line");
  ReadIntLine(in, n, -kIntMax, kIntMax, "the motion-x line");  // Only used by transform 2.
  ReadIntLine(in, n, -kIntMax, kIntMax, "the motion-y line");
  const auto order = ReadIntLine(in, n, 0, static_cast<int64_t>(n) - 1, "the plane order line");
  const auto refs = ReadIntLine(in, n, -1, static_cast<int64_t>(n) - 1, "the reference line");
  const auto sizes = ReadIntLine(in, n, 1, kMaxSize, "the compressed size line");
  const auto sides = ReadIntLine(in, n, 0, kMaxSize, "the side information size line");
  std::vector<JpegPlaneInfo> info(n);
  for (size_t p = 0; p < n; ++p) {
    info[p].transform = static_cast<int>(transforms[p]);
    info[p].order = static_cast<int>(order[p]);
    info[p].reference = static_cast<int>(refs[p]);
    info[p].compressed_size = static_cast<size_t>(sizes[p]);
    info[p].side_info_size = static_cast<size_t>(sides[p]);
  }
  CheckPlaneTable(in, info);
  CheckPlaneSizes(in, h, info);
  return info;
}

std::vector<std::vector<int32_t>> ReadJpegPlanes(ByteReader& in, const PtmHeader& h,
                                                 const std::vector<JpegPlaneInfo>& info) {
  const int n = static_cast<int>(info.size());
  std::vector<std::vector<uint8_t>> decoded(n), side(n);
  for (int p = 0; p < n; ++p) {  // The file holds the planes in index order.
    decoded[p] = DecodePlane(in, h, p, in.Bytes(info[p].compressed_size, PlaneName(p)));
    side[p] = in.Bytes(info[p].side_info_size, PlaneName(p) + "'s side information");
  }
  std::vector<int> plane_at_step(n);
  for (int p = 0; p < n; ++p) plane_at_step[info[p].order] = p;
  std::vector<std::vector<int32_t>> planes(n);
  for (int p : plane_at_step) {
    Reconstruct(info[p], decoded[p], planes, &planes[p]);
    ApplySideInfo(in, h, p, side[p], &planes[p]);
    decoded[p] = {};
  }
  return planes;
}

bool JpegDimensions(const std::vector<uint8_t>& j, int* width, int* height) {
  if (j.size() < 4 || j[0] != 0xFF || j[1] != 0xD8) return false;
  size_t i = 2;
  while (i + 4 <= j.size()) {
    if (j[i] != 0xFF) return false;
    const uint8_t marker = j[i + 1];
    if (marker == 0xFF) {  // Fill byte.
      ++i;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) {  // No length field.
      i += 2;
      continue;
    }
    if (marker == 0xD9 || marker == 0xDA) return false;  // End of image or scan before a frame.
    const size_t length = (size_t{j[i + 2]} << 8) | j[i + 3];
    if (length < 2) return false;
    if (IsStartOfFrame(marker)) {
      if (length < 7 || i + 9 > j.size()) return false;
      *height = (j[i + 5] << 8) | j[i + 6];
      *width = (j[i + 7] << 8) | j[i + 8];
      return true;
    }
    i += 2 + length;
  }
  return false;
}

}  // namespace ptm::internal
