// Writes the fuzzers' seed corpora (tests/fuzz/seeds/<parser>/) with our own writers, plus a
// few variants our writers do not produce (PTM_1.1, LUM and JPEG-PTMs, CRLF .lp files), built
// byte by byte as formats.md describes them. Usage: fuzz_make_seeds OUT_DIR (README.md).
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "capture/codecs/image_io.h"
#include "capture/lp.h"
#include "capture/manifest.h"
#include "model/model_io.h"
#include "model/ptm_format.h"
#include "model/rti_format.h"
#include "tests/capture/codecs/tag_builders.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

void Put(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

Model Tiny(int w, int h, Basis basis, Factoring factoring, int channels = 3) {
  Model m;
  m.width = w, m.height = h, m.basis = basis, m.factoring = factoring, m.channels = channels;
  m.Allocate();
  for (size_t i = 0; i < m.coeffs.size(); ++i)
    m.coeffs[i] = 0.05f * static_cast<float>(i % 13) - 0.2f;
  for (size_t i = 0; i < m.chroma.size(); ++i)
    m.chroma[i] = 0.3f + 0.05f * static_cast<float>(i % 7);
  return m;
}

std::string PtmHeader(const std::string& version, const std::string& format, int w, int h) {
  return version + "\n" + format + "\n" + std::to_string(w) + "\n" + std::to_string(h) +
         "\n2 2 2 2 2 2\n128 128 128 0 0 0\n";
}

std::string Bytes(size_t n, int seed) {
  std::string s(n, '\0');
  for (size_t i = 0; i < n; ++i) s[i] = static_cast<char>((i * 37 + seed) & 0xFF);
  return s;
}

// A JPEG-PTM: every plane a w x h greyscale JPEG; plane 1 coded against plane 0 (inverted),
// plane 2 against plane 1, plus one side-information record on plane 0.
std::string JpegPtm(const std::string& format, int planes, int w, int h) {
  std::string f = PtmHeader("PTM_1.2", format, w, h) + "90\n";
  std::vector<std::vector<uint8_t>> jpegs;
  for (int p = 0; p < planes; ++p) {
    cv::Mat image(h, w, CV_8U);
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c)
        image.at<uint8_t>(r, c) = static_cast<uint8_t>(40 + 10 * p + 3 * r + c);
    std::vector<uint8_t> jpeg;
    cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 90});
    jpegs.push_back(jpeg);
  }
  const auto line = [&](auto field) {
    for (int p = 0; p < planes; ++p) f += std::to_string(field(p)) + (p + 1 < planes ? " " : "\n");
  };
  line([](int p) { return p == 1 ? 1 : 0; });
  line([](int) { return 0; });
  line([](int) { return 0; });
  line([](int p) { return p; });
  line([](int p) { return p == 1 || p == 2 ? p - 1 : -1; });
  line([&](int p) { return jpegs[p].size(); });
  line([](int p) { return p == 0 ? 5 : 0; });
  for (int p = 0; p < planes; ++p) {
    f += std::string(jpegs[p].begin(), jpegs[p].end());
    if (p == 0) f += std::string("\0\0\0\x03\xC8", 5);
  }
  return f;
}

std::string ReadBack(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void PtmSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  WritePtm(dir / "lrgb.ptm", Tiny(4, 3, Basis::kPtm, Factoring::kMalzbender), PtmFormat::kLrgb);
  WritePtm(dir / "rgb.ptm", Tiny(4, 2, Basis::kPtm, Factoring::kRgb), PtmFormat::kRgb);
  Put(dir / "lum.ptm", PtmHeader("PTM_1.2", "PTM_FORMAT_LUM", 3, 2) + Bytes(3 * 2 * 6, 1));
  Put(dir / "lrgb11.ptm", PtmHeader("PTM_1.1", "PTM_FORMAT_LRGB", 2, 2) + Bytes(2 * 2 * 9, 2));
  Put(dir / "size_one_line.ptm",
      "PTM_1.2\r\nPTM_FORMAT_RGB\r\n1 1\r\n1 1 1 1 1 1\r\n0 0 0 0 0 0\r\n" + Bytes(18, 3));
  Put(dir / "jpeg_lrgb.ptm", JpegPtm("PTM_FORMAT_JPEG_LRGB", 9, 8, 8));
  Put(dir / "jpeg_rgb.ptm", JpegPtm("PTM_FORMAT_JPEG_RGB", 18, 8, 8));
}

void RtiSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  WriteRti(dir / "hsh4.rti", Tiny(3, 2, Basis::kHsh4, Factoring::kRgb));
  WriteRti(dir / "hsh9.rti", Tiny(2, 2, Basis::kHsh9, Factoring::kRgb));
  WriteRti(dir / "hsh16.rti", Tiny(1, 2, Basis::kHsh16, Factoring::kRgb));
  // A comment line and LF endings, as hand-made files have them.
  const std::string rti = ReadBack(dir / "hsh4.rti");
  Put(dir / "comments.rti",
      "#HSH1.2\n# made by hand\n3\n3 2 3\n4 2 1\n" + rti.substr(rti.find("1\r\n", 20) + 3));
}

void NativeModelSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  WriteNativeModel(dir / "ptm_rgb.exr", Tiny(2, 2, Basis::kPtm, Factoring::kRgb));
  WriteNativeModel(dir / "hsh4_plane.exr", Tiny(2, 1, Basis::kHsh4, Factoring::kPlane));
  WriteNativeModel(dir / "hsh9_grey.exr", Tiny(1, 2, Basis::kHsh9, Factoring::kRgb, 1));
}

void LpSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  WriteLp(dir / "three.lp", {{"img_000.png", {0, 0, 1}},
                             {"img 001.png", {0.6, 0, 0.8}},
                             {"sub/img_002.jpg", {-0.3, 0.4, 0.866}}});
  Put(dir / "windows.lp",
      "2\r\nH:\\RTI\\jpeg exports\\IMG_0498.jpg 0.5 0.5 0.7071\r\nH:\\RTI\\IMG_0499.jpg -1e-1 2E-1 "
      "9.7e-1\r\n");
}

// One manifest image (CaptureImage has grown fields since these seeds were written).
CaptureImage Image(const fs::path& path, std::optional<Eigen::Vector3d> light_in_camera,
                   std::optional<Eigen::Vector3d> light_in_object, std::optional<double> turntable_deg,
                   std::optional<double> arc_elevation_deg) {
  CaptureImage image;
  image.path = path;
  image.light_in_camera = light_in_camera;
  image.light_in_object = light_in_object;
  image.turntable_deg = turntable_deg;
  image.arc_elevation_deg = arc_elevation_deg;
  return image;
}

void ManifestSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  Capture manual;
  manual.images.push_back(Image(dir / "images/a.png", Eigen::Vector3d(0, 0, 1), {}, {}, {}));
  manual.images.push_back(Image(dir / "images/b.png", Eigen::Vector3d(0.6, 0, 0.8), {}, {}, 30.0));
  manual.spheres.push_back({{10, 12}, 5});
  manual.focal_length_px = 4000;
  manual.notes = "seed";
  WriteCapture(dir / "manual.json", manual);
  Capture turntable;
  turntable.kind = CaptureKind::kTurntable;
  turntable.images.push_back(
      Image("/data/x.jpg", Eigen::Vector3d(0, 0.6, 0.8), Eigen::Vector3d(0.6, 0, 0.8), 90.0, {}));
  WriteCapture(dir / "turntable.json", turntable);
}

void LightsJsonSeeds(const fs::path& dir) {
  Put(dir / "lights.json", R"({"format": "ptmkit-lights", "format_version": 1, "spheres": [{}],
  "images": [{"path": "images/a.png", "status": "ok", "light_in_camera": [0, 0, 1],
              "uncertainty_deg": 0.1, "position": [1, 2, 3]},
             {"path": "images/b.png", "status": "shadowed", "uncertainty_deg": null},
             {"path": "images/c.png", "status": "no-highlight"},
             {"path": "images/d.png", "status": "ambiguous", "light_in_camera": [0.6, 0, 0.8]}]}
)");
}

void ImageSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  cv::Mat colour(5, 6, CV_8UC3), grey16(4, 3, CV_16UC1);
  cv::randu(colour, 0, 255);
  cv::randu(grey16, 0, 65535);
  cv::imwrite((dir / "rgb8.png").string(), colour);
  cv::imwrite((dir / "grey16.png").string(), grey16);
  cv::Mat rgba(3, 3, CV_8UC4, cv::Scalar(1, 2, 3, 4));
  cv::imwrite((dir / "rgba.png").string(), rgba);
  cv::imwrite((dir / "rgb.jpg").string(), colour, {cv::IMWRITE_JPEG_QUALITY, 80});
  cv::imwrite((dir / "rgb8.tif").string(), colour);
  cv::imwrite((dir / "grey.jpg").string(), grey16 / 256, {cv::IMWRITE_JPEG_QUALITY, 80});
  cv::Mat f3(3, 4, CV_32FC3, cv::Scalar(0.25, 2.0, -1.0)), f1(2, 2, CV_32FC1, cv::Scalar(1e30));
  WriteExrImage(dir / "float_rgb.exr", f3);
  WriteExrImage(dir / "half_grey.exr", f1, true);
}

// Files whose tags say each thing ReadEncodingTag reads, small (8x8 pixels), plus raw ICC
// profiles and an Exif block for the block parsers (tag_builders.h).
void EncodingTagSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  cv::Mat colour(8, 8, CV_8UC3), grey16(8, 8, CV_16UC1);
  cv::randu(colour, 0, 255);
  cv::randu(grey16, 0, 65535);
  ImageWriteOptions srgb;
  srgb.encoding_tag = Encoding::Srgb();
  ImageWriteOptions linear;
  linear.encoding_tag = Encoding::Linear();
  WriteImageAtomic(dir / "srgb.png", colour, srgb);
  WriteImageAtomic(dir / "gama_linear.png", grey16, linear);
  WriteImageAtomic(dir / "exif_srgb.jpg", colour, srgb);
  WriteImageAtomic(dir / "plain.jpg", colour, ImageWriteOptions{});
  WriteImageAtomic(dir / "plain.png", colour, ImageWriteOptions{});
  const test::Bytes jpeg = test::ReadBytes(dir / "plain.jpg"), png = test::ReadBytes(dir / "plain.png");
  const test::Bytes srgb_table = test::RgbProfile(test::IccTable(64, test::SrgbDecode), "sRGB table");
  const test::Bytes adobe = test::RgbProfile(test::IccGamma(2.2), "Adobe RGB (1998)");
  const test::Bytes para = test::RgbProfile(test::IccPara(3, test::SrgbPara()), "sRGB para");
  const test::Bytes grey = test::IccProfile(
      {{"desc", test::IccMluc(u"Gray")}, {"kTRC", test::IccPara(0, {1.8})}}, "GRAY");
  test::WriteBytes(dir / "exif_le_r03.jpg",
                   test::WithJpegSegments(jpeg, {test::ExifSegment(test::ExifBlock(false, 0xFFFF, "R03"))}));
  std::vector<test::Bytes> icc = test::IccSegments(srgb_table, 2, {2, 1});
  icc.push_back(test::ExifSegment(test::ExifBlock(true, 1)));
  test::WriteBytes(dir / "icc_chunks_exif.jpg", test::WithJpegSegments(jpeg, icc));
  test::WriteBytes(dir / "iccp_srgb_gama.png",
                   test::WithPngChunks(png, {test::PngChunk("iCCP", test::IccpChunkData("Adobe", adobe)),
                                             test::PngChunk("sRGB", {0}),
                                             test::PngChunk("gAMA", test::GamaChunkData(45455))}));
  test::WriteBytes(dir / "cicp.png", test::WithPngChunks(png, {test::PngChunk("cICP", {1, 13, 0, 1})}));
  test::WriteTiff(dir / "float.tif", 32, {});
  test::WriteTiff(dir / "icc16.tif", 16, para);
  WriteExrImage(dir / "linear.exr", cv::Mat(2, 2, CV_32FC3, cv::Scalar(0.5, 0.25, 1)));
  test::WriteBytes(dir / "srgb_table.icc", srgb_table);
  test::WriteBytes(dir / "grey_para.icc", grey);
  test::WriteBytes(dir / "exif_be.exif", test::ExifBlock(true, 0xFFFF, "R98"));
}

}  // namespace
}  // namespace ptm

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds OUT_DIR\n");
    return 1;
  }
  const std::filesystem::path out = argv[1];
  ptm::PtmSeeds(out / "ptm");
  ptm::RtiSeeds(out / "rti");
  ptm::NativeModelSeeds(out / "native_model");
  ptm::LpSeeds(out / "lp");
  ptm::ManifestSeeds(out / "manifest");
  ptm::LightsJsonSeeds(out / "lights_json");
  ptm::ImageSeeds(out / "image");
  ptm::EncodingTagSeeds(out / "encoding_tags");
  return 0;
}
