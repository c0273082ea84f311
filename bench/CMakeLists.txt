# Benchmarks: throughput (Google Benchmark) and the tools the bench scripts call.
add_executable(decode_bench decode_bench.cpp)
target_link_libraries(decode_bench PRIVATE ptm_flags ${OpenCV_LIBS})
target_include_directories(decode_bench PRIVATE ${OpenCV_INCLUDE_DIRS})

add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE ptm_render benchmark::benchmark)

# GL (EGL offscreen) versus CPU frames per second at 4096^2.
add_executable(gl_render_bench gl_render_bench.cpp)
target_link_libraries(gl_render_bench PRIVATE ptm_render_gl benchmark::benchmark)

# Lights stage: highlight finding per 2048^2 image, joint refinement of 40 and 100 images.
add_executable(lights_bench lights_bench.cpp)
target_link_libraries(lights_bench PRIVATE ptm_lights opencv_imgcodecs benchmark::benchmark)
# Scene variants and light-error comparison for bench/lights_accuracy.sh.
add_executable(lights_tool lights_tool.cpp)
target_link_libraries(lights_tool PRIVATE ptm_lights ptm_capture ptm_codecs nlohmann_json::nlohmann_json)
# Register stage: corner error against the simulator's truth, perturbed nominal angles.
add_executable(register_tool register_tool.cpp)
target_link_libraries(register_tool PRIVATE ptm_register)
# What fresh memory costs against a scratch file (bench/README.md).
add_executable(fresh_memory_bench fresh_memory_bench.cpp)
target_link_libraries(fresh_memory_bench PRIVATE ptm_flags)
# The published site's first view and relighting rate in headless Chromium (bench/publish_bench.sh);
# its browser harness lives with the tests (tests/publish).
if(TARGET ptm_browser_harness)
  add_executable(publish_view_bench publish_view_bench.cpp)
  target_link_libraries(publish_view_bench PRIVATE ptm_browser_harness)
endif()
# The viewer's frame times on a 24 MP learned model (needs an X display: xvfb-run -a).
add_executable(viewer_bench viewer_bench.cpp)
target_link_libraries(viewer_bench PRIVATE ptm_viewer)
