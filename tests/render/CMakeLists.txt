# Tests of the renderers.
ptm_add_test(cpu_render_test SOURCES cpu_render_test.cpp LIBS ptm_render ptm_test_support)
# The GL renderer against the CPU (EGL, no X server; skips without EGL).
ptm_add_test(gl_render_test SOURCES gl_render_test.cpp LIBS ptm_render_gl ptm_test_support)
add_dependencies(gl_render_test ptm)
# The viewer: its interaction maths always; its window and `ptm view` only when DISPLAY is set.
ptm_add_test(viewer_test SOURCES viewer_test.cpp LIBS ptm_viewer ptm_test_support)
add_dependencies(viewer_test ptm)
