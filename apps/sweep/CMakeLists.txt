# `ptm bench`: the accuracy-versus-time sweep of every stage on simulated scenes (sweep.h).
# Built with ptm whatever PTM_BUILD_BENCH says, since the CLI links it.
add_library(ptm_sweep STATIC
  bench.cpp
  scenes.cpp
  sweep_register.cpp
  sweep_lights.cpp
  sweep_fit.cpp
  sweep_render.cpp
  report.cpp
  plot.cpp
)
target_link_libraries(ptm_sweep PUBLIC ptm_render_gl ptm_render ptm_fit ptm_lights ptm_register ptm_sim
                      nlohmann_json::nlohmann_json)
# Where the sample scenes are when `ptm bench` runs outside the source tree (--samples overrides).
target_compile_definitions(ptm_sweep PRIVATE PTM_SAMPLES_DIR="${CMAKE_SOURCE_DIR}/samples")
