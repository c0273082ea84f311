# The fit stage: per-pixel fitting of photographs to a model (model/): sample decoding, the
# streaming band passes, near lamps' tiles, flash power estimates, basis selection, held-out
# checks.
add_library(ptm_fit
  lamps.cpp
  tile_pass.cpp
  samples.cpp
  band_stream.cpp
  accumulate.cpp
  power.cpp
  sample_set.cpp
  mask_bands.cpp
  masked_pixel.cpp
  lamp_check.cpp
  fitter.cpp
  learned_fit.cpp
  learned_pass.cpp
  evaluate.cpp
)
target_link_libraries(ptm_fit
  PUBLIC ptm_model ptm_capture ptm_codecs
  PRIVATE nlohmann_json::nlohmann_json)
