include(GoogleTest)

# ptm_add_test(NAME SOURCES... LIBS ...): one GoogleTest executable, its tests registered with
# ctest. Tests run from the build folder; PTM_SOURCE_DIR and PTM_SHARED_DIR (../shared beside
# the checkout, which may be absent) are compiled in.
# PREFIX (optional) goes before every test name, so `ctest -R PREFIX` selects a stage's tests.
function(ptm_add_test name)
  cmake_parse_arguments(T "" "PREFIX" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} opencv_imgcodecs GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    PTM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    PTM_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared"
    PTM_BINARY="$<TARGET_FILE:ptm>")
  gtest_discover_tests(${name} TEST_PREFIX "${T_PREFIX}" DISCOVERY_TIMEOUT 60)
endfunction()

add_library(ptm_test_support STATIC support/test_support.cpp)
target_link_libraries(ptm_test_support PUBLIC ptm_fit ptm_sim opencv_imgcodecs)

add_subdirectory(capture)
add_subdirectory(lights)
add_subdirectory(register)
add_subdirectory(model)
add_subdirectory(fit)
add_subdirectory(render)
add_subdirectory(apps)
add_subdirectory(hard_cases)
add_subdirectory(publish)
