add_executable(ptm
  main.cpp
  cli_util.cpp
  fit_input.cpp
  cmd_simulate.cpp
  cmd_capture.cpp
  cmd_fit.cpp
  cmd_render.cpp
  cmd_info.cpp
  cmd_evaluate.cpp
)
target_link_libraries(ptm PRIVATE ptm_render ptm_fit ptm_capture CLI11::CLI11 nlohmann_json::nlohmann_json)
