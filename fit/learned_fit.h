// Fitting the learned kinds (model/learned.h, docs/accuracy.md "Learned kinds"): on the sampled
// pixels, the light interpolator's pair (rbf: sigma, ridge; bilinear: grid, smoothness) by
// stratified cross-validation over the lights, the PCA of the RGB-concatenated responses, then one streaming pass projecting every
// pixel onto the K eigen-responses.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include "fit/band_stream.h"
#include "fit/fitter.h"
#include "fit/sample_set.h"
#include "model/learned.h"

namespace ptm {

inline constexpr int kMinLearnedLights =
    8;  // Folds of at least 7 training lights for the 4-term trend.
// The learned kinds --basis names and auto scores, in order (ties go to the first).
inline constexpr const char* kLearnedKinds[] = {"rbf", "bilinear"};

// auto's race (ChooseLearned): the kinds within kRaceMarginDb of the best on the first
// partition of the lights into folds are scored again on kPartitions of them and ranked by the
// mean. The margin is over twice the largest change of two kinds' difference between one
// partition and the mean of eight measured on the real captures (0.23 dB; docs/accuracy.md),
// so a kind left out of the race could not have won it.
inline constexpr int kPartitions = 8;
inline constexpr double kRaceMarginDb = 0.5;

// Fold of each light (F = min(8, N)): ordered by convex-hull layer of (x, y) (outermost first,
// the last fewer than 4 one layer), then azimuth, dealt round robin, so every fold holds outer
// (extrapolated when held out) and grazing lights. Partition p > 0 deals the b-th run of F
// lights rotated by b * p: as stratified, grouped otherwise.
std::vector<int> StratifiedFolds(const std::vector<Eigen::Vector3d>& lights, int folds,
                                 int partition = 0);

// Mean held-out PSNR (dB, peak 1) over every light held out once in its fold, of predictions
// made by `weights(train, test)` (test x train light weights), on the complete samples;
// predictions clipped to 0..1 as displayed.
using FoldWeights = std::function<Eigen::MatrixXf(const std::vector<Eigen::Vector3d>& train,
                                                  const std::vector<Eigen::Vector3d>& test)>;
double FoldedPsnr(const SampleSet& samples, const std::vector<Eigen::Vector3d>& lights,
                  const std::vector<int>& folds, const FoldWeights& weights);
// The weights of the interpolator of `params`' kind, sigma, ridge and grid fitted to the
// training lights, at the test lights (the hull limit from the training lights).
Eigen::MatrixXf LearnedFoldWeights(const LearnedTables& params,
                                   const std::vector<Eigen::Vector3d>& train,
                                   const std::vector<Eigen::Vector3d>& test);

struct LearnedFit {
  std::shared_ptr<LearnedTables> tables;
  double cv_psnr = 0;                // The chosen interpolator's folded PSNR.
  std::vector<double> cv_per_light;  // Its held-out PSNR at each light (in its fold).
  std::vector<double> eigen_values;  // Of the K planes kept.
  double explained = 0;              // Share of the sample's variance the K planes hold.
};
// Cross-validation, PCA and tables of the learned `kind` ("rbf" or "bilinear") from the
// complete samples (code values of 3 channels). Throws InputError when there are too few lights
// or complete samples.
LearnedFit FitLearnedTables(const SampleSet& samples, const std::vector<Eigen::Vector3d>& lights,
                            int planes, const std::string& kind);

// Whether the capture and options allow a learned kind (colour, enough distant lights at equal
// power, rgb, no masks); else why not.
bool LearnedEligible(const FitLights& lights, const FitOptions& options, int channels,
                     std::string* why);
// The coefficient pass and the summary's learned fields, from the first pass's samples (the
// stream replays it); seconds_select and seconds_total are the caller's.
void FitLearnedFromSamples(BandStream& stream, const SampleSet& samples, const LearnedFit& fit,
                           const FitLights& lights, const FitOptions& options, FitSink* sink,
                           FitSummary* summary);
// Folded PSNR of a per-channel least-squares fit with the basis (dB), on the same folds, with
// samples at full scale censored as the fit censors them (censor_iterations > 0).
double PolynomialFoldedPsnr(const SampleSet& samples, const std::vector<Eigen::Vector3d>& lights,
                            const std::vector<int>& folds, Basis basis, int censor_iterations,
                            std::vector<double>* per_light = nullptr);

// auto among every kind: each learned kind's and polynomial basis' folded PSNRs on the same
// samples and folds (into summary->kind_scores; the polynomial fits censored when `censor`); true,
// with the best learned kind's tables in `chosen`, when it scores best of all. False when it is not
// eligible or loses (the polynomial choice is then ChooseBasis's, as without it).
bool ChooseLearned(const FitOptions& options, const FitLights& lights, const SampleSet& samples,
                   int channels, bool censor, FitSummary* summary, LearnedFit* chosen);

// The whole fit of a learned kind (FitToSink dispatches here for --basis rbf or bilinear).
FitSummary FitLearnedToSink(const std::vector<std::filesystem::path>& images,
                            const FitLights& lights, const FitOptions& options, FitSink* sink);

}  // namespace ptm
