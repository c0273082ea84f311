// The first pass over the photographs (fitter.cpp): samples gathered, the decoded bands
// recorded for the passes after it to replay (fit/band_stream.h).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "fit/band_stream.h"
#include "fit/fitter.h"
#include "fit/sample_set.h"

namespace ptm {

// Each set gathers through its own decoder.
using GatherTarget = std::pair<SampleSet*, const SampleDecoder*>;
void GatherSamples(const FitOptions& options, BandStream& stream,
                   const std::vector<GatherTarget>& sets, const std::string& label,
                   FitSummary* summary);

}  // namespace ptm
