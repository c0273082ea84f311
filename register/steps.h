// The steps of RegisterImages (register.h), sharing one working state. Internal to the library.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "capture/manifest.h"
#include "register/features.h"
#include "register/register.h"

namespace ptm::reg {

// Which methods run, resolved from RegisterOptions::methods and the capture's kind.
struct Methods {
  bool nominal = false, search = false, features = false, ecc = false, turntable = false, relit = false;
  std::string Describe() const;  // "features,turntable,relit".
};
// Throws UsageError for an unknown or impossible combination.
Methods ResolveMethods(const std::string& text, CaptureKind kind);

struct Work {
  const Capture* capture = nullptr;
  const RegisterOptions* options = nullptr;
  Methods methods;
  cv::Size size;                 // Full size.
  double scale = 1;              // Working pixels per full pixel.
  double feature_scale = 1;      // Feature-image pixels per working pixel.
  std::vector<cv::Mat> grey;     // Working grey, image frames.
  std::vector<cv::Mat> originals;                   // Decoded, when kept.
  std::vector<std::vector<cv::Mat>> feature_images;  // When features run (prepare.h).
  cv::Mat mask;                  // Working reference-frame mask (255: use).
  std::vector<ImageRegistration> images;
  std::vector<cv::Matx33d> transform;  // reference_from_image, working pixels.
  std::vector<bool> has_estimate;      // Some method (or the nominal start) placed it.
  std::vector<std::vector<std::string>> parts;  // Methods that produced each transform.
  std::vector<FeatureMatch> matches;            // Against the reference.
  std::vector<PairEvidence> feature_pairs;      // Reference and neighbour matches.
  std::vector<EccResult> ecc;                   // Pairwise ECC against the reference.
  Eigen::Vector2d center{0, 0};                 // Turntable centre, working pixels.
  bool center_known = false;
  std::vector<double> angle_deg;                // Turntable angle per image.
  std::vector<cv::Mat> predictions;             // Relit predictions (reference frame).
  int relit_iterations = 0;
  double static_fraction = 0;                   // Share of the frame found static.
  double relit_last_update_px = 0;              // Full pixels.
  std::string turntable_report;
  std::string search_report;                    // The angle search's line.
  bool encoded = false;                         // 8/16-bit photographs (may be sRGB).
  Encoding encoding = Encoding::Linear();       // How their values encode light, with why.
  bool encoding_decided = false;                // Forced, tagged or stated: no test decides.
  bool greys_decoded = false;                   // `grey` holds linear light decoded with it.
  std::string encoding_report;                  // ChooseEncoding's line.
  std::vector<std::string> warnings;            // For the summary.
  std::vector<cv::Mat> input_masks;             // The images' own validity masks (or empty).
  cv::Mat still;             // Static region for the masks, working scale (or empty).
  double seconds_still = 0;  // Finding it.
  std::vector<std::vector<double>> candidates_deg;  // Angle search peaks per image, best first.
  int reference = 0;
  int Threads() const;
  bool Active(size_t i) const { return images[i].status != RegisterStatus::kFailed; }
  void Fail(size_t i, const std::string& reason);
  void Fallback(size_t i, const std::string& reason);
  void Suspect(size_t i, const std::string& reason);  // Overrides ok and fallback.
  void Note(size_t i, const std::string& note);  // Something that did not work, but others did.
};

void StartNominal(Work& w);      // Nominal turntable angles about the start centre.
void RunAngleSearch(Work& w);   // Global angles (search_step.cpp).
void RunFeatures(Work& w);
void RunPairwiseEcc(Work& w);
void RunTurntable(Work& w);      // From the feature and ECC evidence.
void RunRelit(Work& w);

struct RelitImage;
struct RelitOptions;
// The encoding as far as --encoding, the files' tags and the manifest tell (before the images
// are read, so they are decoded with it); `depth` the photographs' (encoding_step.cpp).
void DecideEncodingBeforeReading(Work& w, int depth);
// After alignment: the Lambertian test on coarse copies at the transforms found so far decides
// an encoding nothing stated (and the working greys are decoded with it), or checks a stated one
// (a warning when it contradicts it). Says which in encoding_report (encoding_step.cpp).
void ChooseEncoding(Work& w);
// The relit model's choice between the angle search's candidates, for images that match their
// prediction clearly worse than the others or that the search could hardly tell: each other
// candidate is tried (TryAngles) and taken when it matches clearly better. Returns how many
// images changed (self_check.cpp).
int ChooseCandidates(Work& w, std::vector<RelitImage>& images, const cv::Mat& mask,
                     const Eigen::Vector2d& center_px, const RelitOptions& options,
                     const std::vector<cv::Mat>& predictions);
// After the relit refinement: marks suspect (with the reason) every image that matches its
// prediction far worse than the capture's median, disagrees with the turntable model, was still
// moving, or ended beyond --max-nominal-gap from its nominal angle (self_check.cpp).
void SelfCheck(Work& w, const std::vector<double>& last_move_px);

}  // namespace ptm::reg
