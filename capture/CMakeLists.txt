add_library(ptm_capture
  atomic_file.cpp
  progress.cpp
  lp.cpp
  manifest.cpp
  image_io.cpp
  simulate.cpp
  sim_json.cpp
  sim_scene_read.cpp
  sim_scene_effects.cpp
  sim_lights.cpp
  sim_surface.cpp
  sim_shadow.cpp
  sim_render.cpp
  sim_output.cpp
)
target_link_libraries(ptm_capture
  PUBLIC ptm_flags Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE nlohmann_json::nlohmann_json OpenEXR::OpenEXR Imath::Imath)
target_include_directories(ptm_capture PUBLIC ${OpenCV_INCLUDE_DIRS})
