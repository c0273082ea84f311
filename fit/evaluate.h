// Measuring a model against photographs: PSNR at lights (the leave-k-out check of
// `ptm fit --report`), and converting a model to a per-channel fit of another basis.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <vector>

#include "fit/fitter.h"
#include "model/model.h"

namespace ptm {

// PSNR of a model at each of the images' lights.
struct PsnrReport {
  double pooled_db = 0;               // Over every pixel, channel and image together.
  double mean_db = 0;                 // The mean of the per-image PSNRs (the real captures' protocol).
  std::vector<double> per_image_db;   // One per image.
};

// The same measurement as ModelPsnr(FitLights) below, with the per-image breakdown. Pixels the
// model marks empty (coverage 0) are left out, and with `region` (CV_8U, the model's size) the
// pixels where it is 0.
PsnrReport MeasurePsnr(const Model& model, const std::vector<std::filesystem::path>& images,
                       const FitLights& lights, const cv::Mat& region = cv::Mat());

// PSNR (dB, peak = full scale) of the model rendered at `lights` against the images,
// over all pixels and channels, model values (re-encoded to sRGB for linear-light models) clamped to 0..1 as they would be displayed.
double ModelPsnr(const Model& model, const std::vector<std::filesystem::path>& images,
                 const std::vector<Eigen::Vector3d>& lights);
// The same at lamps that may be near and powers that may differ: each pixel rendered at its own
// direction and scaled by its irradiance (fit/lamps.h), as the photographs saw it.
double ModelPsnr(const Model& model, const std::vector<std::filesystem::path>& images, const FitLights& lights);

// The PSNR after the one gain g (returned in *gain) that brings the model's renders closest to
// the images in least squares: the absolute exposure is the user's choice, and a power
// normalisation (fit/power.h) leaves it free.
double ModelPsnrAfterGain(const Model& model, const std::vector<std::filesystem::path>& images,
                          const std::vector<Eigen::Vector3d>& lights, double* gain);

struct HoldoutResult {
  std::vector<int> held_out;  // Indices of the lights left out.
  double psnr_db = 0;         // At those lights, model fitted without them.
};

// Fits without k evenly spread lights (same options, same kind: a basis name, or a learned
// kind with options.planes) and measures PSNR there.
// With FitLights: the held-out images measured as ModelPsnr(FitLights) does, every image at
// the powers `lights` carries (no power estimate of its own).
HoldoutResult LeaveOutCheck(const std::vector<std::filesystem::path>& images,
                            const std::vector<Eigen::Vector3d>& lights, FitOptions options,
                            const std::string& kind, int k);
HoldoutResult LeaveOutCheck(const std::vector<std::filesystem::path>& images, const FitLights& lights,
                            FitOptions options, const std::string& kind, int k);

// A per-channel (rgb factoring) model of `basis` fitted by least squares to `model`'s own
// reconstruction at `lights`: how a plane-factored model is exported to an RGB .ptm.
Model ConvertToRgb(const Model& model, Basis basis, const std::vector<Eigen::Vector3d>& lights);

}  // namespace ptm
