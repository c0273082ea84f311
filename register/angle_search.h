// A start that needs no angles (turntable captures). About a known or estimated centre, each
// image's motion has one parameter, its angle, so it can be searched globally: every image is
// resampled on polar coordinates about the centre at a coarse scale, where a turn is a circular
// shift along the angle axis, and correlated with the others at every shift at once (the DFT
// along the angle). What is correlated is what moving shading and cast shadows fool least: the
// gradient magnitude of the log image (sign-free, so a relief edge lit from the other side still
// matches; a change of exposure cancels) and, for colour photographs, the chromaticity channels
// (shading and shadows scale r, g, b together); shadowed and black pixels are masked. The
// correlation is the masked normalised cross-correlation (Padfield, IEEE TIP 2012), so the black
// beyond a turned frame and the shadows never count.
//
// Images lit alike vouch for each other: each image is correlated with the reference and with
// its nearest neighbours in light direction, whose shading differs least from its own. The
// angles are chosen greedily, the most certain image first, each scored by its correlation with
// the reference plus its correlations with the neighbours already placed, shifted by their
// angles. Every image keeps its best few peaks as candidates: a periodic texture or a
// symmetric object can correlate as well a period or a quarter turn away, and the whole-object
// relit residual (relit.h) decides between them.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace ptm::reg {

struct AngleSearchOptions {
  int coarse_size = 192;       // Longer side of the images searched on (pixels).
  int angle_bins = 720;        // Angles per turn (0.5 degree bins).
  int neighbours = 4;          // Images lit most alike each image is also correlated with.
  int candidates = 3;          // Peaks kept per image.
  double peak_separation_deg = 5;  // Peaks closer than this are one.
  double dark_fraction = 0.2;  // Pixels below this share of the image's median are shadowed.
  // Nominal angles (one per image, the reference's 0) and how far the answer may be from them:
  // the search looks only inside that window. Empty: every angle.
  std::vector<std::optional<double>> nominal_deg;
  double nominal_tolerance_deg = 3;
};

struct AngleCandidate {
  double angle_deg = 0;  // Turntable angle (CCW, y up), relative to the reference.
  double score = 0;      // Combined correlation (1: identical up to gain and offset).
};

struct AngleSearchResult {
  // Per image, best first (the reference: {0, 1}); empty for an inactive image.
  std::vector<std::vector<AngleCandidate>> candidates;
  std::vector<double> margin;  // Best score minus the runner-up's (how certain the choice is).
  std::string report;          // One line: how many images were certain, the median score.
};

// `grey`: working grey images (CV_32F), `chroma`: optional extra channels per image (8-bit or
// float, any scale: resized to the coarse size; empty vectors when none). `lights_in_camera`:
// one per image, for the neighbours. `active`: which images take part. `center_px`: the
// turntable centre in working pixels.
AngleSearchResult SearchAngles(const std::vector<cv::Mat>& grey,
                               const std::vector<std::vector<cv::Mat>>& chroma,
                               const std::vector<Eigen::Vector3d>& lights_in_camera,
                               const std::vector<bool>& active, int reference,
                               const Eigen::Vector2d& center_px, const AngleSearchOptions& options);

}  // namespace ptm::reg
