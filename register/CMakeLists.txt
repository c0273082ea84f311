# The register stage: ECC and feature registration, the turntable model (Ceres), the relit
# refinement, overlays and registration.json (docs/register.md).
add_library(ptm_register
  transform.cpp
  prepare.cpp
  ecc.cpp
  features.cpp
  turntable_model.cpp
  angle_search.cpp
  search_step.cpp
  self_check.cpp
  encoding_step.cpp
  relit_model.cpp
  align.cpp
  relit.cpp
  steps.cpp
  register.cpp
  registration_io.cpp
  valid_masks.cpp
  static_surround.cpp
  overlays.cpp
  run.cpp
)
target_link_libraries(ptm_register
  PUBLIC ptm_capture ptm_codecs opencv_video opencv_features2d opencv_calib3d
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE ptm_ceres)
