# The simulator: synthetic captures with ground truth from a JSON scene, each effect a pass
# that runs only when the scene names it (docs/simulator.md).
add_library(ptm_sim
  simulate.cpp
  json.cpp
  scene_read.cpp
  scene_effects.cpp
  lights.cpp
  surface.cpp
  shadow.cpp
  render.cpp
  spheres.cpp
  lamp.cpp
  flare.cpp
  lens_blur.cpp
  output.cpp
)
target_link_libraries(ptm_sim
  PUBLIC ptm_capture ptm_codecs Eigen3::Eigen opencv_core
  PRIVATE nlohmann_json::nlohmann_json opencv_imgproc)
