# libFuzzer harnesses, one per parser (README.md: build, seeds, run commands, results). Built
# only with -DPTM_BUILD_FUZZ=ON under clang; the libraries they link are instrumented by the
# top-level CMakeLists (fuzzer-no-link, ASan, UBSan), the harnesses link libFuzzer's main.
function(ptm_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})
endfunction()

add_custom_target(fuzzers)
ptm_add_fuzzer(fuzz_ptm LIBS ptm_model)
ptm_add_fuzzer(fuzz_rti LIBS ptm_model)
ptm_add_fuzzer(fuzz_native_model LIBS ptm_model)
ptm_add_fuzzer(fuzz_lp LIBS ptm_capture)
ptm_add_fuzzer(fuzz_manifest LIBS ptm_capture)
ptm_add_fuzzer(fuzz_scene LIBS ptm_sim nlohmann_json::nlohmann_json)
ptm_add_fuzzer(fuzz_lights_json LIBS ptm_lights)
ptm_add_fuzzer(fuzz_image LIBS ptm_codecs)
ptm_add_fuzzer(fuzz_encoding_tags LIBS ptm_codecs)

# Writes the seed corpora with our own writers (README.md); not a fuzzer.
add_executable(fuzz_make_seeds make_seeds.cpp)
# The encoding-tag seeds are built with tests/capture/codecs/tag_builders.h (zlib, libtiff).
find_package(ZLIB REQUIRED)
target_link_libraries(fuzz_make_seeds PRIVATE ptm_model opencv_imgcodecs ZLIB::ZLIB PkgConfig::TIFF)
