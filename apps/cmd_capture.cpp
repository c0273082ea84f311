// ptm capture IMAGES [--lp F] [--turntable ...] -o capture.json: the capture manifest.
#include <algorithm>
#include <cstdio>
#include <map>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "capture/encoding_choice.h"
#include "capture/valid_mask.h"
#include "capture/lp.h"
#include "capture/manifest.h"

namespace ptm {
namespace fs = std::filesystem;
namespace {

struct CaptureCommandOptions {
  std::vector<std::string> inputs;     // Image files and/or folders of images.
  std::string lp;                      // Optional .lp with a light per image.
  std::string frame = "camera";        // Frame the .lp lights are in: camera | object.
  bool turntable = false;              // The object turns between shots.
  std::vector<double> angles;          // Turntable angle per image, degrees.
  double angle_step = 0;               // Or: equal steps, degrees (first image at 0).
  std::vector<double> elevations;      // Light-arc elevation per image, degrees.
  std::string encoding;                // Overrides what the files say: srgb | linear | gamma G.
  std::string mask;                    // Validity mask: one image for all, or a folder of one per image.
  std::string output;                  // capture.json
};

bool IsImage(const fs::path& p) {
  const std::string e = LowerExtension(p);
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".tif" || e == ".tiff" || e == ".exr";
}

std::vector<fs::path> ListImages(const std::vector<std::string>& inputs) {
  std::vector<fs::path> images;
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<fs::path> found;
      for (const auto& entry : fs::directory_iterator(in))
        if (entry.is_regular_file() && IsImage(entry.path())) found.push_back(fs::absolute(entry.path()));
      std::sort(found.begin(), found.end());
      if (found.empty()) throw InputError(in, "folder holds no images (.png .jpg .tif .exr)");
      images.insert(images.end(), found.begin(), found.end());
    } else if (fs::is_regular_file(in, ec)) {
      images.push_back(fs::absolute(in));
    } else {
      throw InputError(in, "no such image or folder");
    }
  }
  return images;
}

// --mask: a file is every image's validity mask; a folder holds one per image, named as the
// image with .png (every image needs its own). Each is read and checked now (size, a valid
// pixel), so that a bad mask is named before any stage runs.
void AddMasks(const std::string& mask, cv::Size size, Capture* capture) {
  if (mask.empty()) return;
  std::error_code ec;
  if (!fs::is_directory(mask, ec)) {
    ReadValidMask(mask, size);
    capture->valid_mask = fs::absolute(mask);
    return;
  }
  for (CaptureImage& image : capture->images) {
    const fs::path own = fs::path(mask) / (image.path.stem().string() + ".png");
    if (!fs::is_regular_file(own, ec))
      throw InputError(own.string(), "no validity mask for " + image.path.filename().string() +
                                         " (a --mask folder holds one NAME.png per image)");
    ReadValidMask(own, size);
    image.valid_mask = fs::absolute(own);
  }
}

void Run(const CaptureCommandOptions& o) {
  if (o.frame != "camera" && o.frame != "object") throw UsageError("--frame must be camera or object");
  Capture capture;
  capture.kind = o.turntable ? CaptureKind::kTurntable : CaptureKind::kManual;
  std::vector<fs::path> images = ListImages(o.inputs);
  if (!o.lp.empty()) {
    // Images listed in the .lp's order; IMAGES narrows where basenames are looked up.
    std::map<std::string, fs::path> by_name;
    for (const fs::path& p : images) by_name[p.filename().string()] = p;
    std::vector<fs::path> ordered;
    for (const LpEntry& e : ReadLp(o.lp)) {
      auto it = by_name.find(LpBasename(e.name));
      fs::path p = it != by_name.end() ? it->second : ResolveLpImage(e.name, fs::path(o.lp).parent_path());
      if (p.empty()) throw InputError(o.lp, "image '" + e.name + "' is not among the given images");
      CaptureImage image;
      image.path = fs::absolute(p);
      (o.frame == "object" ? image.light_in_object : image.light_in_camera) = e.direction;
      capture.images.push_back(image);
      ordered.push_back(image.path);
    }
    images = ordered;
  } else {
    for (const fs::path& p : images) capture.images.emplace_back().path = p;
  }
  const size_t n = capture.images.size();
  if (!o.angles.empty() && o.angles.size() != n)
    throw UsageError("--angles gives " + std::to_string(o.angles.size()) + " values for " + std::to_string(n) + " images");
  if (!o.elevations.empty() && o.elevations.size() != n)
    throw UsageError("--arc-elevations gives " + std::to_string(o.elevations.size()) + " values for " + std::to_string(n) + " images");
  for (size_t i = 0; i < n; ++i) {
    if (!o.angles.empty()) capture.images[i].turntable_deg = o.angles[i];
    else if (o.turntable && o.angle_step != 0) capture.images[i].turntable_deg = o.angle_step * static_cast<double>(i);
    if (!o.elevations.empty()) capture.images[i].arc_elevation_deg = o.elevations[i];
  }
  EncodingInputs encoding;
  encoding.images = images;
  const ImageSetInfo info = CheckImageSet(images, cli::QuietRequested(), &encoding.coarse, kLambertianTestPx);
  encoding.depth = CV_MAT_DEPTH(info.type);
  AddMasks(o.mask, info.size, &capture);
  if (!o.encoding.empty()) {
    Encoding e;
    if (!ParseEncoding(o.encoding, &e))
      throw UsageError("--encoding must be srgb, linear or 'gamma G', not '" + o.encoding + "'");
    e.source = "stated (ptm capture --encoding)";
    encoding.forced = e;
  }
  // The test needs the pixels aligned and lit in one frame: a manual capture with lights (a
  // turntable capture is tested by ptm register, once aligned).
  if (capture.kind == CaptureKind::kManual && !o.lp.empty()) {
    encoding.lights = capture.LightsInObject(o.output);
    if (!capture.valid_mask.empty()) encoding.valid = ReadValidMask(capture.valid_mask, info.size);
  }
  const EncodingChoice chosen = ChooseCaptureEncoding(encoding);
  for (const std::string& w : chosen.warnings) std::fprintf(stderr, "capture: warning: %s\n", w.c_str());
  capture.encoding = chosen.encoding;
  capture.notes = "written by ptm capture";
  WriteCapture(o.output, capture);
  if (!cli::QuietRequested())
    std::fprintf(stderr, "capture: %s: %s capture, %zu images %dx%d%s\n", o.output.c_str(),
                 ToString(capture.kind).c_str(), n, info.size.width, info.size.height,
                 o.lp.empty() ? " (no lights yet: run ptm lights or give --lp)" : "");
  if (!cli::QuietRequested())
    std::fprintf(stderr, "capture: encoding %s (%s)\n", capture.encoding->Name().c_str(),
                 capture.encoding->source.c_str());
}

}  // namespace

void AddCaptureCommand(CLI::App& app) {
  auto o = std::make_shared<CaptureCommandOptions>();
  CLI::App* cmd = app.add_subcommand("capture", "Write a capture manifest for a set of photographs");
  cmd->add_option("images", o->inputs, "Image files and/or folders of images")->required();
  cmd->add_option("--lp", o->lp, "RTIBuilder/relight .lp file with one light per image");
  cmd->add_option("--frame", o->frame, "Frame of the .lp lights: camera | object")->capture_default_str();
  cmd->add_flag("--turntable", o->turntable, "The object turns between shots (register before fitting)");
  cmd->add_option("--angles", o->angles, "Turntable angle per image, degrees (comma-separated)")->delimiter(',');
  cmd->add_option("--angle-step", o->angle_step, "Turntable step per image, degrees (first image at 0)");
  cmd->add_option("--arc-elevations", o->elevations, "Light-arc elevation per image, degrees")->delimiter(',');
  cmd->add_option("--encoding", o->encoding,
                  "How the values encode light, overriding the files' tags and the Lambertian test: srgb | "
                  "linear | gamma G (default: the tags, else the test, else assumed; docs/formats.md)");
  cmd->add_option("--mask", o->mask,
                  "Validity mask (non-zero: the camera saw the object): one image for every photograph, or a "
                  "folder of NAME.png, one per photograph");
  cmd->add_option("-o,--output", o->output, "Manifest to write (capture.json)")->required();
  cli::AddQuietFlag(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
