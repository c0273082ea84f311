// ptm evaluate MODEL LIGHTS.lp [--images DIR]: PSNR of a model against photographs (or truth
// renders) at the lights an .lp names; what the accuracy benchmarks run.
#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "apps/fit_input.h"
#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/valid_mask.h"
#include "fit/evaluate.h"
#include "fit/lamps.h"
#include "capture/codecs/image_io.h"
#include "model/model_io.h"

namespace ptm {
namespace {

struct EvaluateOptions {
  std::string model;       // .exr, .ptm or .rti
  std::string lights;      // .lp (or capture.json) naming images and their lights
  std::string images_dir;  // Where .lp names are found by basename.
  std::string json;        // Optional JSON result file.
  bool fit_gain = false;   // PSNR after the one gain that fits best (the exposure is free).
  std::string
      region;  // Only the pixels where this mask is non-zero (e.g. register's valid_common.png).
  double dome_diameter =
      0;  // The photographs were lit from a dome of this diameter (image widths), as ptm fit's.
};

void Run(const EvaluateOptions& o) {
  const Model model = ReadModel(o.model);
  const FitInput input = LoadFitInput(o.lights, o.images_dir);
  double gain = 1;
  PsnrReport report;
  if (o.fit_gain) {
    report.pooled_db = ModelPsnrAfterGain(model, input.images, input.lights_in_object, &gain);
  } else {
    FitLights lights;
    lights.directions = input.lights_in_object;
    if (o.dome_diameter > 0) {
      // The lamps where `ptm fit --dome-diameter` put them: each pixel's direction and falloff.
      const cv::Size size(model.width, model.height);
      Eigen::Vector3d from = Eigen::Vector3d::Zero();
      if (input.spheres.size() == 1)
        from = PlanePoint(input.spheres[0].x(), input.spheres[0].y(), size);
      const double radius = o.dome_diameter * size.width / 2;
      if (from.norm() >= radius)
        throw UsageError("--dome-diameter: the sphere lies outside a dome that small");
      PlaceLampsOnDome(radius, from, &lights);
    }
    cv::Mat region;
    if (!o.region.empty()) region = ReadValidMask(o.region, cv::Size(model.width, model.height));
    report = MeasurePsnr(model, input.images, lights, region);
  }
  const double psnr = report.pooled_db;
  // A compact .json's bytes are its images' too.
  const double bytes = static_cast<double>(LowerExtension(o.model) == ".json" ? CompactModelFileBytes(o.model)
                                                                             : std::filesystem::file_size(o.model)) /
                       model.Pixels();
  std::printf("%s: PSNR %.3f dB at %zu lights%s (%.2f bytes per pixel on disk)\n", o.model.c_str(), psnr,
              input.images.size(), o.fit_gain ? (" after a gain of " + std::to_string(gain)).c_str() : "", bytes);
  if (!report.per_image_db.empty())
    std::printf("  mean of the per-light PSNRs %.3f dB (worst %.3f)\n", report.mean_db,
                *std::min_element(report.per_image_db.begin(), report.per_image_db.end()));
  if (!o.json.empty()) {
    nlohmann::json j{{"model", o.model}, {"lights", o.lights}, {"psnr_db", psnr},
                     {"mean_psnr_db", report.per_image_db.empty() ? nlohmann::json(nullptr) : nlohmann::json(report.mean_db)},
                     {"per_light_psnr_db", report.per_image_db},
                     {"images", input.images.size()}, {"file_bytes_per_pixel", bytes},
                     {"basis", model.KindName()}, {"factoring", FactoringName(model.factoring)},
                     {"gain", gain}, {"gain_fitted", o.fit_gain}};
    WriteFileAtomic(o.json, j.dump(2) + "\n");
  }
}

}  // namespace

void AddEvaluateCommand(CLI::App& app) {
  auto o = std::make_shared<EvaluateOptions>();
  CLI::App* cmd = app.add_subcommand("evaluate", "PSNR of a model against images at known lights");
  cmd->add_option("model", o->model, "Model file (.exr, .ptm, .rti, compact .json)")->required();
  cmd->add_option("lights", o->lights, ".lp (or capture.json) naming the reference images and lights")
      ->required();
  cmd->add_option("--images", o->images_dir, "Folder where .lp image names are found by basename");
  cmd->add_option("--json", o->json, "Also write the result as JSON");
  cmd->add_option(
      "--mask", o->region,
      "Measure only where this 8-bit mask of the model's size is non-zero (e.g. the pixels every "
      "registered image saw: register's masks/valid_common.png)");
  cmd->add_option("--dome-diameter", o->dome_diameter,
                  "The photographs' lamps on a dome of this diameter (image widths), as `ptm fit "
                  "--dome-diameter`: "
                  "each pixel relit with its own direction and falloff")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--fit-gain", o->fit_gain,
                "PSNR after the one gain that fits the renders best (a power-normalised fit leaves "
                "the exposure free)")
      ->excludes("--dome-diameter")
      ->excludes("--mask");
  cli::AddQuietFlag(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
