// Each image's flash power (docs/fit.md, "Flash power"), estimated before the fit from pixels
// sampled on a first pass. Every estimate is normalised to a geometric mean of 1 over the images
// it can tell: the absolute exposure is the user's choice, only the ratios are measured.
#pragma once

#include <vector>

#include "fit/fitter.h"
#include "fit/lamps.h"
#include "fit/sample_set.h"

namespace ptm {

// The pixels sampled before the fit: the grid for basis selection and the power estimates,
// and the reference region and sphere discs the power estimates read.
struct PowerSamples {
  const SampleSet* grid = nullptr;
  SampleSet region;
  std::vector<SampleSet> discs;
};

// Every image's power from options.power.source (kAuto: the spheres when they tell at least half
// the images, else the object; a reference or the spheres that tell fewer are not used), with
// every other source that can tell as a check, into summary (powers, estimates, warnings naming
// images by `paths`); returns the powers to fit with, geometric mean 1.
std::vector<double> EstimatePowers(const std::vector<std::filesystem::path>& paths, const FitOptions& options,
                                   const FitLights& lights, Basis basis, const PowerSamples& samples,
                                   FitSummary* summary);

// A power that changes with the light direction as the model's basis can is the same as a
// model that does: the object cannot tell them apart. Its estimate therefore says nothing of
// that part, which is removed: the log powers' least-squares fit by `basis` at the directions
// (a gain, a tilt, ...) is subtracted. Flash jitter from shot to shot is what remains; the
// richer the basis, the less of it (HSH-4 keeps 36 of 40 images' worth, HSH-16 24).
void RemoveSmoothPart(Basis basis, const std::vector<Eigen::Vector3d>& directions, std::vector<double>* power);

// From the object itself: the model is fitted to the samples with the current powers, each
// image's power becomes the median over the samples of its sample over its leave-one-out
// prediction (samples near full scale, and predictions too dark to tell, left out), less its
// smooth part (RemoveSmoothPart), and again, until the powers change by less than 1e-4 or
// after `iterations`.
PowerEstimate PowersFromObject(const SampleSet& samples, const FitLights& lights, Basis basis,
                               const FitOptions& options);

// From a flat, matte region facing the camera (normal +z: a grey card): per image, the median
// over its pixels of sample / (falloff * n.l). An image whose usable pixels (not clipped, lit at
// more than 6 degrees of elevation) are under a quarter of the region gets NaN and a note.
PowerEstimate PowersFromReference(const SampleSet& region, const FitLights& lights);

// From the diffuse part of spheres (cx, cy, r in pixels; `discs[k]` sampled from sphere k), the
// normal known at every pixel and the pixels near the highlight left out. NaN for an image
// when the spheres' diffuse signal is too faint to tell (a chrome ball has none).
PowerEstimate PowersFromSpheres(const std::vector<SampleSet>& discs, const std::vector<Eigen::Vector3d>& spheres,
                                const FitLights& lights);

// The two combined: the smooth part (RemoveSmoothPart's, of `basis`) of `smooth` (a reference's or the spheres': fitted over the
// images it tells, weighted by their uncertainty) and the rest from `object`, which tells the
// jitter from shot to shot best (every pixel of the object) but not the smooth part. Every
// image gets a power.
PowerEstimate CombineSmoothRough(Basis basis, const PowerEstimate& smooth, const PowerEstimate& object,
                                 const std::vector<Eigen::Vector3d>& directions);

// How far `estimate` and the object's estimate disagree from shot to shot: the RMS of what the
// basis cannot fit of their log ratio over the images both tell (the object lacks the smooth
// part), per degree of freedom left.
double JitterDisagreement(Basis basis, const PowerEstimate& estimate, const PowerEstimate& object,
                          const std::vector<Eigen::Vector3d>& directions);

// Fills the images `estimate` cannot tell from `fallback`, scaled by the median ratio of the two
// where both can (the same gauge), and renormalises. Returns how many were filled.
int FillFrom(const PowerEstimate& fallback, PowerEstimate* estimate);

// RMS of the log ratio of two estimates after one global gain, over the images both can tell.
double RmsLogDifference(const PowerEstimate& a, const PowerEstimate& b);

// How far an estimate's log powers jitter about a part smooth in the light direction (the
// basis' span, as RemoveSmoothPart), against their uncertainty (each with a 1% model floor):
// the chi-square of the weighted residual, its degrees of freedom, and their 99% quantile.
// dof 0 when too few images have an uncertainty to tell.
struct PowerSpread {
  double chi2 = 0, bound = 0;
  int dof = 0;
};
PowerSpread SpreadOf(const PowerEstimate& estimate, Basis basis, const std::vector<Eigen::Vector3d>& directions);

}  // namespace ptm
