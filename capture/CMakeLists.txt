# The capture stage proper: the capture manifest (capture.json) and RTIBuilder's .lp light files.
# Beside it, each its own library: base/ (errors, atomic files, JSON files, progress: what every
# stage stands on), codecs/ (our image readers and writers) and sim/ (the simulator).
add_subdirectory(base)
add_subdirectory(codecs)
add_subdirectory(sim)

add_library(ptm_capture
  lp.cpp
  encoding.cpp
  encoding_test.cpp
  encoding_choice.cpp
  valid_mask.cpp
  manifest.cpp
)
target_link_libraries(ptm_capture
  PUBLIC ptm_base ptm_codecs Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json opencv_imgproc)
