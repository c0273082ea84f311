# The lights stage: sphere detection, outlines, highlights, Ceres refinement, near lights.
add_library(ptm_lights
  lights.cpp
  solve.cpp
  run.cpp
  image_stack.cpp
  detect.cpp
  outline.cpp
  highlight.cpp
  refine.cpp
  triangulate.cpp
  lights_io.cpp
  overlays.cpp
  synthetic.cpp
)

# Ceres from its shared library where there is one. Debian's Ceres::ceres names the static
# libceres.a, whose Eigen code was compiled for 16-byte alignment; linked with our -mavx2 objects
# the linker keeps one copy of each Eigen template for both, so a matrix allocated by one copy is
# freed by the other (an invalid free inside ceres::Covariance). libceres.so keeps its Eigen
# symbols hidden, so each side uses its own.
find_library(PTM_CERES_SHARED NAMES libceres.so.3 libceres.so)
if(PTM_CERES_SHARED)
  get_target_property(_ptm_ceres_include Ceres::ceres INTERFACE_INCLUDE_DIRECTORIES)
  add_library(ptm_ceres SHARED IMPORTED)
  set_target_properties(ptm_ceres PROPERTIES
    IMPORTED_LOCATION "${PTM_CERES_SHARED}"
    INTERFACE_INCLUDE_DIRECTORIES "${_ptm_ceres_include}"
    INTERFACE_LINK_LIBRARIES "Threads::Threads;glog::glog;Eigen3::Eigen")
  set(_ptm_ceres_target ptm_ceres)
else()
  message(WARNING "lights: no shared libceres found; linking Ceres::ceres (see lights/CMakeLists.txt)")
  set(_ptm_ceres_target Ceres::ceres)
endif()

target_link_libraries(ptm_lights
  PUBLIC ptm_capture nlohmann_json::nlohmann_json
  PRIVATE ${_ptm_ceres_target})
