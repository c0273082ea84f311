// Fit: basis, colour factoring, refit, censored (robust) fitting of clipped samples, linear
// light, the basis-choice sample, 8-bit files (.ptm, .rti) against the native float model, and
// the learned kinds (issue 22) and rbf's compact 8-bit form. Each row says its bytes a pixel (file
// size over pixels). Error: RMSE in 8-bit levels at the simulator's held-out lights against its
// noise-free truth.
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "apps/sweep/scenes.h"
#include "capture/base/atomic_file.h"
#include "capture/manifest.h"
#include "fit/evaluate.h"
#include "fit/fitter.h"
#include "model/compact_model.h"
#include "model/model_io.h"

namespace ptm::bench {
namespace {
namespace fs = std::filesystem;

struct FitSetting {
  std::string name;
  FitOptions fit;
  std::string ext = ".exr";                // .exr: native float; .ptm / .rti: 8-bit, read back.
  PtmFormat ptm_format = PtmFormat::kRgb;  // For .ptm.
};

FitSetting Make(const std::string& name, const std::string& basis, Factoring f = Factoring::kRgb) {
  FitSetting s;
  s.name = name;
  s.fit.basis = basis;
  s.fit.factoring = f;
  return s;
}

FitSetting File(FitSetting s, const std::string& ext, PtmFormat format = PtmFormat::kRgb) {
  s.ext = ext;
  s.ptm_format = format;
  return s;
}

std::vector<FitSetting> FitSettings(const BenchOptions& o) {
  std::vector<FitSetting> s;
  if (o.tiny) {
    s.push_back(Make("ptm rgb", "ptm"));
    s.push_back(Make("hsh9 rgb", "hsh9"));
    s.push_back(File(Make("ptm rgb -> .ptm RGB 8-bit", "ptm"), ".ptm"));
    return s;
  }
  // The CLI's default for an .exr: auto among the polynomial and the learned kinds.
  FitSetting default_auto = Make("auto (default: polynomial or learned)", "auto");
  default_auto.fit.allow_learned = true;
  s.push_back(default_auto);
  s.push_back(Make("auto rgb, polynomial only (--no-learned)", "auto"));
  for (const char* b : {"ptm", "hsh4", "hsh9", "hsh16"})
    s.push_back(Make(std::string(b) + " rgb", b));
  for (int planes : o.quick ? std::vector<int>{27} : std::vector<int>{27, 18, 9}) {
    FitSetting learned = Make("rbf, " + std::to_string(planes) + " planes", "rbf");
    learned.fit.planes = planes;
    s.push_back(learned);
  }
  s.push_back(Make("bilinear, 27 planes", "bilinear"));
  s.push_back(File(Make("rbf, 27 planes -> compact 8-bit .json", "rbf"), ".json"));
  const std::vector<std::string> factored_bases =
      o.quick ? std::vector<std::string>{"ptm"} : std::vector<std::string>{"ptm", "hsh9", "hsh16"};
  for (const std::string& b : factored_bases) {
    for (Factoring f : {Factoring::kMalzbender, Factoring::kLength, Factoring::kPlane}) {
      if (o.quick && f == Factoring::kLength) continue;
      s.push_back(Make(b + " " + FactoringName(f) + " (refit)", b, f));
      FitSetting no = Make(b + " " + FactoringName(f) + " (no refit)", b, f);
      no.fit.refit = false;
      s.push_back(no);
    }
  }
  FitSetting nocensor = Make("auto rgb, no censoring (robust off)", "auto");  // Polynomial.
  nocensor.fit.censor_clipped = false;
  s.push_back(nocensor);
  if (!o.quick) {
    FitSetting ptm_nocensor = Make("ptm rgb, no censoring (robust off)", "ptm");
    ptm_nocensor.fit.censor_clipped = false;
    s.push_back(ptm_nocensor);
    for (int it : {1, 10}) {
      FitSetting em =
          Make("auto rgb, censored, " + std::to_string(it) + " EM iteration" + (it > 1 ? "s" : ""),
               "auto");
      em.fit.censor_iterations = it;
      s.push_back(em);
    }
    FitSetting linear = Make("auto rgb, linear light", "auto");
    linear.fit.fit_space = FitSpace::kLinear;
    s.push_back(linear);
    FitSetting sample = Make("auto rgb, basis chosen on 2000 pixels", "auto");
    sample.fit.sample_pixels = 2000;
    s.push_back(sample);
  }
  s.push_back(File(Make("ptm rgb -> .ptm RGB 8-bit", "ptm"), ".ptm"));
  s.push_back(File(Make("ptm malzbender -> .ptm LRGB 8-bit", "ptm", Factoring::kMalzbender), ".ptm",
                   PtmFormat::kLrgb));
  s.push_back(File(Make("hsh16 rgb -> .rti 8-bit", "hsh16"), ".rti"));
  if (!o.quick) {
    FitSetting nc = File(Make("ptm rgb, no censoring -> .ptm RGB 8-bit", "ptm"), ".ptm");
    nc.fit.censor_clipped = false;
    s.push_back(nc);
    s.push_back(
        File(Make("ptm plane -> .ptm RGB 8-bit (converted)", "ptm", Factoring::kPlane), ".ptm"));
    s.push_back(File(Make("hsh9 rgb -> .rti 8-bit", "hsh9"), ".rti"));
  }
  return s;
}

std::string Slug(const std::string& name) {
  std::string s;
  for (char c : name) s += std::isalnum(static_cast<unsigned char>(c)) ? c : '-';
  return s;
}

// Fits, converts a plane model for an 8-bit file, writes: what `ptm fit` does for one setting.
// Appends the seconds of the fit (with any conversion) and of the write.
void FitAndWrite(const std::vector<fs::path>& images, const std::vector<Eigen::Vector3d>& lights,
                 const FitSetting& s, const fs::path& path, Model* model, FitSummary* summary,
                 std::vector<double>* fit_seconds, std::vector<double>* write_seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  *summary = FitModel(images, lights, s.fit, model);
  if (s.ext != ".exr" && model->factoring == Factoring::kPlane)
    *model = ConvertToRgb(*model, model->basis, lights);
  const auto t1 = std::chrono::steady_clock::now();
  WriteModel(path, *model, ModelWriteOptions{s.ptm_format, {}});
  fit_seconds->push_back(std::chrono::duration<double>(t1 - t0).count());
  write_seconds->push_back(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
}

void SweepScene(const BenchOptions& o, const SimScene& scene, StageResult* result) {
  const Capture capture = ReadCapture(scene.capture);
  std::vector<fs::path> images;
  for (const CaptureImage& im : capture.images) images.push_back(im.path);
  const std::vector<Eigen::Vector3d> lights = capture.LightsInObject(scene.capture.string());
  const Heldout heldout = ReadHeldout(scene);
  const fs::path models = o.out_dir / "models" / "fit" / scene.name;
  EnsureDirectory(models);
  for (FitSetting s : FitSettings(o)) {
    if (capture.encoding) s.fit.encoding = *capture.encoding;
    s.fit.threads = o.threads;
    s.fit.quiet = true;
    const fs::path path = models / (Slug(s.name) + s.ext);
    Model model;
    FitSummary summary;
    BenchRow row;
    std::vector<double> fit_s, write_s;
    row.seconds = MedianSeconds(o.Repeats(), [&] {
      FitAndWrite(images, lights, s, path, &model, &summary, &fit_s, &write_s);
    });
    // An 8-bit file is measured as it is read back, with its quantisation.
    const Model measured = ReadModel(path);
    row.psnr_db = ModelPsnr(measured, heldout.images, heldout.lights);
    row.stage = "fit";
    row.scene = scene.name;
    row.setting = s.name;
    row.error = 255 * std::pow(10.0, -row.psnr_db / 20);
    row.error_unit = "levels RMSE";
    row.time_unit = "fit + write, " + std::to_string(scene.images) + " images " +
                    std::to_string(scene.width) + "x" + std::to_string(scene.height);
    row.repeats = o.Repeats();
    // A compact .json's bytes are its images' too.
    const uint64_t file_bytes =
        s.ext == ".json" ? CompactModelFileBytes(path) : fs::file_size(path);
    const double bytes_per_pixel = static_cast<double>(file_bytes) / model.Pixels();
    row.detail = (summary.kind.empty()
                      ? "basis " + BasisName(summary.basis)
                      : summary.kind + " " + std::to_string(summary.learned_planes) + " planes") +
                 "; fit " + Fixed(Median(fit_s), 3) + " s + write " + Fixed(Median(write_s), 3) +
                 " s; " + Fixed(file_bytes / 1e6, 2) + " MB " + s.ext + ", " +
                 Fixed(bytes_per_pixel, 1) + " B/px (" +
                 std::to_string(measured.FloatsPerPixel() +
                                (measured.factoring == Factoring::kRgb ? 0 : 3)) +
                 " values a pixel)";
    AddRow(o, result, std::move(row));
  }
}

}  // namespace

StageResult SweepFit(const BenchOptions& o) {
  StageResult result;
  std::vector<std::string> samples = {"relief", "specular_clip", "washed_out"};
  if (o.quick) samples = {"relief", "specular_clip"};
  if (o.tiny) samples = {"relief"};
  for (const std::string& sample : samples) {
    const SimScene scene = o.tiny ? PrepareScene(o, sample, sample + "_tiny", TinyPatch(20, 4))
                                  : PrepareScene(o, sample, sample);
    SweepScene(o, scene, &result);
  }
  result.description =
      "Scenes: samples/relief.json (Lambertian relief), specular_clip.json (highlights, channels "
      "clipping one by one), washed_out.json (a camera shoulder washing colours out), 400x300, "
      "8-bit "
      "PNG. Error: RMSE in 8-bit levels of the model rendered at the scene's held-out lights "
      "against "
      "the simulator's noise-free renders there (all pixels and channels, clamped as displayed); "
      "PSNR "
      "beside it. 8-bit rows are measured on the file as read back (.ptm, .rti), native rows on "
      "the "
      "float .exr. Seconds: the fit (with basis choice for auto, and the per-channel conversion of "
      "a "
      "plane model for an 8-bit file) plus writing the model file, as `ptm fit` spends them; the "
      "detail "
      "column splits the two (writing the compressed float .exr costs more than an 8-bit file) and "
      "gives "
      "the file's bytes a pixel. The learned rows (rbf, K planes) are the PCA-and-RBF kind of "
      "issue 22 in "
      "the native .exr (and rbf's compact 8-bit form, read back); the default row is auto as `ptm "
      "fit -o m.exr` runs it (learned kinds candidates).";
  return result;
}

}  // namespace ptm::bench
