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
  cmd_lights.cpp
  cmd_register.cpp
)
target_link_libraries(ptm PRIVATE ptm_render ptm_fit ptm_lights ptm_register ptm_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
# `render --gpu` (GL through EGL) and `view` (GLFW): the only executable that links them.
target_sources(ptm PRIVATE cmd_view.cpp)
target_link_libraries(ptm PRIVATE ptm_render_gl ptm_viewer)
# `bench`: the accuracy-versus-time sweep (apps/sweep).
target_sources(ptm PRIVATE cmd_bench.cpp)
target_link_libraries(ptm PRIVATE ptm_sweep)
# `publish`: the static web site (publish/).
target_sources(ptm PRIVATE cmd_publish.cpp)
target_link_libraries(ptm PRIVATE ptm_publish)
