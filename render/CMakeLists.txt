add_library(ptm_render
  cpu_render.cpp
  derived.cpp
)
target_link_libraries(ptm_render PUBLIC ptm_model)

# GL 3.3 renderer: offscreen through surfaceless EGL or into any current context (libepoxy).
add_library(ptm_render_gl
  gl_context.cpp
  gl_util.cpp
  gl_shaders.cpp
  gl_upload.cpp
  gl_renderer.cpp
)
target_link_libraries(ptm_render_gl PUBLIC ptm_render PRIVATE PkgConfig::EPOXY PkgConfig::EGL)

# The GLFW viewer: the only library that links GLFW (design.md).
add_library(ptm_viewer
  viewer.cpp
  viewer_state.cpp
  viewer_overlay.cpp
)
target_link_libraries(ptm_viewer PUBLIC ptm_render_gl glm::glm PRIVATE glfw PkgConfig::EPOXY)
