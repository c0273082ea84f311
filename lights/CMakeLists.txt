# The lights stage: sphere detection, outlines, highlights, Ceres refinement, near lights.
add_library(ptm_lights
  lights.cpp
  passes.cpp
  solve.cpp
  run.cpp
  image_stack.cpp
  detect.cpp
  outline.cpp
  rim_model.cpp
  rim_cells.cpp
  highlight.cpp
  refine.cpp
  saturation.cpp
  triangulate.cpp
  lights_io.cpp
  overlays.cpp
  checks.cpp
  synthetic.cpp
)

target_link_libraries(ptm_lights
  PUBLIC ptm_capture ptm_codecs nlohmann_json::nlohmann_json
  PRIVATE ptm_ceres)
