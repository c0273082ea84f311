add_library(ptm_capture
  atomic_file.cpp
  raw_file.cpp
  progress.cpp
  lp.cpp
  manifest.cpp
  json_file.cpp
  image_io.cpp
  image_write.cpp
  row_reader.cpp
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
  PUBLIC ptm_flags Eigen3::Eigen opencv_core opencv_imgproc
  PRIVATE nlohmann_json::nlohmann_json OpenEXR::OpenEXR Imath::Imath PkgConfig::JPEG PkgConfig::PNG PkgConfig::TIFF)
# Image files are read and written by our own codecs (row_reader.cpp, image_write.cpp), never
# by OpenCV's imgcodecs: its GDAL plugin loads ~130 shared libraries at every start (0.1 s and
# 35 MB resident before any work). Only tests and benchmarks link imgcodecs, to cross-check.
target_include_directories(ptm_capture PUBLIC ${OpenCV_INCLUDE_DIRS})
