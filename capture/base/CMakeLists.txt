# The ground floor every stage stands on: the error types and exit codes, atomic and raw files,
# JSON files, progress on stderr. Depends on nothing of ours.
add_library(ptm_base
  atomic_file.cpp
  raw_file.cpp
  json_file.cpp
  progress.cpp
  memory.cpp
)
target_link_libraries(ptm_base
  PUBLIC ptm_flags opencv_core nlohmann_json::nlohmann_json)
target_include_directories(ptm_base PUBLIC ${OpenCV_INCLUDE_DIRS})
