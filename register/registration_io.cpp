#include "register/registration_io.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "capture/base/error.h"
#include "capture/base/json_file.h"
#include "register/transform.h"

namespace ptm {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
constexpr const char* kFormatName = "ptmkit-registration";

json MatrixJson(const cv::Matx33d& m) {
  return json::array({json::array({m(0, 0), m(0, 1), m(0, 2)}),
                      json::array({m(1, 0), m(1, 1), m(1, 2)}),
                      json::array({m(2, 0), m(2, 1), m(2, 2)})});
}

std::string RelativeOrAbsolute(const fs::path& p, const fs::path& base) {
  const fs::path a = fs::absolute(p).lexically_normal();
  const fs::path rel = a.lexically_relative(fs::absolute(base));
  return (!rel.empty() && *rel.begin() != "..") ? rel.generic_string() : a.generic_string();
}

json OptionsJson(const RegisterOptions& o) {
  json j;
  j["methods"] = o.methods;
  j["motion"] = reg::ToString(o.motion);
  j["representation"] = reg::ToString(o.representation);
  j["pyramid_levels"] = o.ecc.pyramid_levels;
  j["ecc_iterations"] = o.ecc.iterations;
  j["ecc_epsilon"] = o.ecc.epsilon;
  j["detector"] = o.features.detector;
  j["feature_motion"] = o.features.motion;
  j["loss"] = o.turntable.loss;
  j["relit_iterations"] = o.relit_iterations;
  j["relit_basis"] = o.relit_basis;
  j["relit_levels"] = o.relit_levels;
  j["relit_align"] = o.relit_align;
  j["relit_steps"] = o.relit_steps;
  j["work_size"] = o.work_size;
  j["feature_size"] = o.feature_size;
  j["relit_fine_iterations"] = o.relit_fine_iterations;
  j["interpolation"] = o.interpolation;
  j["encoding"] = o.encoding;
  if (o.disc) j["disc"] = {o.disc->center_px.x(), o.disc->center_px.y(), o.disc->radius_px};
  j["max_nominal_gap_deg"] = o.max_nominal_gap_deg;
  j["outlier_residuals"] = o.outlier_residuals;
  j["max_model_residual_px"] = o.max_model_residual_px;
  j["keep_flagged"] = o.keep_flagged;
  j["min_ok_fraction"] = o.min_ok_fraction;
  if (!o.mask.empty()) j["mask"] = o.mask.generic_string();
  return j;
}

cv::Matx33d ReadMatrix(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw InputError(where + ": needs a 3x3 array");
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r) {
    const json& row = j[static_cast<size_t>(r)];
    if (!row.is_array() || row.size() != 3) throw InputError(where + ": needs a 3x3 array");
    for (int c = 0; c < 3; ++c) {
      if (!row[static_cast<size_t>(c)].is_number()) throw InputError(where + ": not a number");
      m(r, c) = row[static_cast<size_t>(c)].get<double>();
      if (!std::isfinite(m(r, c))) throw InputError(where + ": not finite");
    }
  }
  return m;
}
}  // namespace

json RegistrationJson(const RegisterResult& result, const Capture& capture,
                      const fs::path& capture_path, const fs::path& out_dir,
                      const RegisterOptions& options) {
  const RegisterSummary& s = result.summary;
  json j;
  j["format"] = kFormatName;
  j["format_version"] = kRegistrationFormatVersion;
  j["comment"] =
      "reference_from_image: 3x3, takes a pixel (x = column, y = row, top-left pixel centre 0,0) "
      "of the original image into the reference image. turntable_deg: counter-clockwise (y up); "
      "light_in_object = R(-turntable_deg) light_in_camera.";
  j["capture"] = RelativeOrAbsolute(capture_path, out_dir);
  j["kind"] = ToString(capture.kind);
  j["reference"] = s.reference;
  j["reference_name"] = capture.images[static_cast<size_t>(s.reference)].path.filename().string();
  j["image_size"] = {result.size.width, result.size.height};
  if (s.center_px) j["center_px"] = {s.center_px->x(), s.center_px->y()};
  j["methods"] = s.methods;
  j["working_scale"] = s.working_scale;
  j["options"] = OptionsJson(options);
  j["summary"] = {{"images", s.images},
                  {"ok", s.ok},
                  {"fallback", s.fallback},
                  {"suspect", s.suspect},
                  {"failed", s.failed},
                  {"relit_iterations", s.relit_iterations},
                  {"relit_last_update_px", s.relit_last_update_px},
                  {"static_fraction", s.static_fraction},
                  {"static_fraction_masks", s.static_fraction_masks},
                  {"turntable_report", s.turntable_report},
                  {"search_report", s.search_report},
                  {"input", s.input},
                  {"encoding", s.encoding.Name()},
                  {"encoding_source", s.encoding.source},
                  {"encoding_report", s.encoding_report},
                  {"valid_fraction_min", s.valid_fraction_min},
                  {"valid_fraction_mean", s.valid_fraction_mean},
                  {"valid_fraction_common", s.valid_fraction_common},
                  {"seconds",
                   {{"read", s.seconds_read},
                    {"search", s.seconds_search},
                    {"features", s.seconds_features},
                    {"ecc", s.seconds_ecc},
                    {"turntable", s.seconds_turntable},
                    {"relit", s.seconds_relit},
                    {"write", s.seconds_write},
                    {"masks", s.seconds_masks},
                    {"overlays", s.seconds_overlays},
                    {"total", s.seconds_total}}}};
  json images = json::array();
  for (const ImageRegistration& im : result.images) {
    json ji;
    ji["name"] = im.path.filename().string();
    ji["original"] = RelativeOrAbsolute(im.path, out_dir);
    ji["status"] = ToString(im.status);
    if (!im.reason.empty()) ji["reason"] = im.reason;
    if (!im.notes.empty()) ji["notes"] = im.notes;
    ji["method"] = im.method;
    ji["reference_from_image"] = MatrixJson(im.reference_from_image);
    if (im.turntable_deg) ji["turntable_deg"] = *im.turntable_deg;
    if (s.center_px) ji["turntable_center_px"] = {s.center_px->x(), s.center_px->y()};
    ji["score"] = im.score;
    ji["iterations"] = im.iterations;
    ji["feature_matches"] = im.feature_matches;
    ji["feature_inliers"] = im.feature_inliers;
    ji["residual_px"] = im.residual_px;
    if (im.mismatch != 0) ji["mismatch"] = im.mismatch;
    if (im.mismatch_ratio != 0) ji["mismatch_ratio"] = im.mismatch_ratio;
    if (im.search_margin != 0) ji["search_margin"] = im.search_margin;
    if (!im.valid_mask.empty()) {
      ji["valid_mask"] = RelativeOrAbsolute(im.valid_mask, out_dir);
      ji["valid_fraction"] = im.valid_fraction;
    }
    images.push_back(ji);
  }
  j["images"] = images;
  return j;
}

RegistrationFile ReadRegistration(const fs::path& path) {
  const json j = ReadVersionedJson(path, kFormatName, kRegistrationFormatVersion, "registration file");
  const std::string src = path.string();
  RegistrationFile file;
  try {
    file.reference = j.at("reference").get<int>();
    file.size = {j.at("image_size").at(0).get<int>(), j.at("image_size").at(1).get<int>()};
    if (j.contains("center_px"))
      file.center_px = Eigen::Vector2d(j["center_px"].at(0).get<double>(),
                                       j["center_px"].at(1).get<double>());
    int index = 0;
    for (const json& ji : j.at("images")) {
      const std::string where = src + ": images[" + std::to_string(index++) + "]";
      RegistrationFileImage im;
      im.name = ji.at("name").get<std::string>();
      if (!ParseRegisterStatus(ji.at("status").get<std::string>(), &im.status))
        throw InputError(where + ": unknown status '" + ji["status"].get<std::string>() + "'");
      im.reason = ji.value("reason", "");
      im.method = ji.value("method", "");
      im.reference_from_image = ReadMatrix(ji.at("reference_from_image"), where + ".reference_from_image");
      if (ji.contains("turntable_deg")) im.turntable_deg = ji["turntable_deg"].get<double>();
      im.score = ji.value("score", 0.0);
      im.iterations = ji.value("iterations", 0);
      file.images.push_back(std::move(im));
    }
  } catch (const json::exception& e) {
    throw InputError(src, std::string("malformed registration file: ") + e.what());
  }
  return file;
}

namespace {
// A lamp position (object-plane pixels about the image centre, y up; formats.md) carried by
// the image's registration into the reference frame: its footprint on the plane moves as a
// pixel does, its height stays (the turntable turns about the view axis).
Eigen::Vector3d PositionInReference(const Eigen::Vector3d& position, const cv::Matx33d& reference_from_image,
                                    cv::Size size) {
  const double cx = (size.width - 1) / 2.0, cy = (size.height - 1) / 2.0;
  const cv::Vec3d p = reference_from_image * cv::Vec3d(cx + position.x(), cy - position.y(), 1);
  return {p[0] / p[2] - cx, cy - p[1] / p[2], position.z()};
}
}  // namespace

Capture RegisteredCapture(const Capture& capture, const RegisterResult& result,
                          const fs::path& out_dir, bool keep_flagged) {
  Capture out = capture;
  out.images.clear();
  for (size_t i = 0; i < capture.images.size(); ++i) {
    const ImageRegistration& r = result.images[i];
    if (r.status == RegisterStatus::kFailed || (r.status == RegisterStatus::kSuspect && !keep_flagged))
      continue;
    CaptureImage image = capture.images[i];
    image.path = fs::absolute(out_dir / "images" / capture.images[i].path.filename());
    // The original's mask is in its own frame: the registered image has its own (RunRegister).
    image.valid_mask = r.valid_mask;
    if (capture.kind == CaptureKind::kTurntable) {
      image.turntable_deg = r.turntable_deg.value_or(0);
      if (image.light_in_camera)
        image.light_in_object = reg::RotateAboutZ(*image.light_in_camera, -*image.turntable_deg);
      if (image.light_position_in_camera)
        image.light_position_in_object = PositionInReference(*image.light_position_in_camera, r.reference_from_image,
                                                             result.size);
    }
    out.images.push_back(image);
  }
  // Sphere hints are camera-frame positions; the registered images are in the object's frame.
  if (capture.kind == CaptureKind::kTurntable) out.spheres.clear();
  out.valid_mask.clear();
  out.encoding = result.summary.encoding;
  out.notes = "registered by ptm register (" + result.summary.methods + ")" +
              (capture.notes.empty() ? "" : "; " + capture.notes);
  return out;
}

}  // namespace ptm
