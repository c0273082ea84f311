// Whether near lamps explain the photographs better than distant lights do. The lamps a user
// states (--dome-diameter) or `ptm lights` places are trusted unless the images contradict
// them: each sampled pixel is fitted under both models with one light left out at a time,
// and the left-out photograph predicted back in its own values (the near model's prediction
// multiplied by the lamp's irradiance there, in linear light). When the near lamps predict
// worse than distant lights by more than a margin, they are refused with what was measured.
#pragma once

#include <string>

#include "fit/fitter.h"
#include "fit/lamps.h"
#include "fit/sample_set.h"

namespace ptm {

// LampCheck (fit/fitter.h): what CheckLamps measured.

// Leave-one-out RMS error of `basis` fitted per pixel of `samples` under `lights`, measured in
// the photographs' values (clipped samples count only when predicted below their value).
double PhotoLeaveOneOutRms(const SampleSet& samples, const FitLights& lights, Basis basis,
                           const FitOptions& options, long* compared = nullptr);

// Both models on the same samples, with `basis` (the fit's).
LampCheck CheckLamps(const SampleSet& samples, const FitLights& near, const FitLights& distant,
                     Basis basis, const FitOptions& options);

}  // namespace ptm
