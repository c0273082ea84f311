# Benchmarks: throughput (Google Benchmark) and the tools the bench scripts call.
add_executable(decode_bench decode_bench.cpp)
target_link_libraries(decode_bench PRIVATE ptm_flags ${OpenCV_LIBS})
target_include_directories(decode_bench PRIVATE ${OpenCV_INCLUDE_DIRS})

add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE ptm_render benchmark::benchmark)
