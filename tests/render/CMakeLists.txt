# Tests of the renderers.
ptm_add_test(cpu_render_test SOURCES cpu_render_test.cpp LIBS ptm_render ptm_test_support)
