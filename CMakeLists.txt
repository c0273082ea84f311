cmake_minimum_required(VERSION 3.22)
project(ptmkit VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PTM_WERROR "Treat warnings as errors" ON)
option(PTM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(PTM_BUILD_BENCH "Build the benchmarks" ON)
option(PTM_NATIVE "Optimise for this machine's CPU (-march=native)" OFF)
option(PTM_BUILD_FUZZ "Build the libFuzzer harnesses of every parser (clang; tests/fuzz/README.md)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# ---- every dependency, found in one place -------------------------------------------------
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video features2d calib3d)
find_package(Ceres 2 REQUIRED)
# Ceres from its shared library where there is one: Debian's Ceres::ceres names the static
# libceres.a, whose Eigen code was compiled for 16-byte alignment; linked with our -mavx2 objects
# the linker keeps one copy of each Eigen template for both, so a matrix allocated by one copy is
# freed by the other (an invalid free inside ceres::Covariance). libceres.so keeps its Eigen
# symbols hidden, so each side uses its own. Stages link `ptm_ceres`, never Ceres::ceres.
find_library(PTM_CERES_SHARED NAMES libceres.so.3 libceres.so)
if(PTM_CERES_SHARED)
  get_target_property(_ptm_ceres_include Ceres::ceres INTERFACE_INCLUDE_DIRECTORIES)
  add_library(ptm_ceres SHARED IMPORTED)
  set_target_properties(ptm_ceres PROPERTIES
    IMPORTED_LOCATION "${PTM_CERES_SHARED}"
    INTERFACE_INCLUDE_DIRECTORIES "${_ptm_ceres_include}"
    INTERFACE_LINK_LIBRARIES "Threads::Threads;glog::glog;Eigen3::Eigen")
else()
  message(WARNING "no shared libceres found; linking Ceres::ceres (see the comment above)")
  add_library(ptm_ceres INTERFACE)
  target_link_libraries(ptm_ceres INTERFACE Ceres::ceres)
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenEXR 3 REQUIRED)
find_package(Imath 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(JPEG REQUIRED IMPORTED_TARGET libjpeg)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(TIFF REQUIRED IMPORTED_TARGET libtiff-4)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
find_package(glfw3 3.3 REQUIRED)
find_package(glm REQUIRED)
if(PTM_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PTM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# ---- warnings and optimisation for our own targets ------------------------------------------
add_library(ptm_flags INTERFACE)
target_compile_options(ptm_flags INTERFACE -Wall -Wextra $<$<BOOL:${PTM_WERROR}>:-Werror>)
if(PTM_NATIVE)
  target_compile_options(ptm_flags INTERFACE -march=native)
else()
  # x86-64-v3 (AVX2, FMA) is what every machine this project runs on has; the fitting and
  # rendering loops are written so the compiler vectorises them.
  target_compile_options(ptm_flags INTERFACE $<$<STREQUAL:${CMAKE_SYSTEM_PROCESSOR},x86_64>:-mavx2 -mfma -mf16c>)
endif()
if(PTM_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PTM_BUILD_FUZZ needs clang: CC=clang CXX=clang++ cmake ...")
  endif()
  # Every library is instrumented for libFuzzer's coverage and for ASan/UBSan; only the
  # harnesses (tests/fuzz) link libFuzzer's main. UBSan findings abort, so the fuzzer sees them.
  set(_ptm_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  target_compile_options(ptm_flags INTERFACE -fsanitize=fuzzer-no-link ${_ptm_sanitizers}
                         -fno-omit-frame-pointer)
  target_link_options(ptm_flags INTERFACE ${_ptm_sanitizers})
endif()
target_include_directories(ptm_flags INTERFACE ${CMAKE_SOURCE_DIR})
target_link_libraries(ptm_flags INTERFACE Threads::Threads)

add_subdirectory(capture)
add_subdirectory(register)
add_subdirectory(lights)
add_subdirectory(model)
add_subdirectory(fit)
add_subdirectory(render)
add_subdirectory(publish)
add_subdirectory(apps/sweep)
add_subdirectory(apps)
if(PTM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PTM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PTM_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
