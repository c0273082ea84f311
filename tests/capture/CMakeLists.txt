# Tests of the capture library (manifest, .lp, images, simulator).
ptm_add_test(lp_test SOURCES lp_test.cpp LIBS ptm_test_support)
ptm_add_test(manifest_test SOURCES manifest_test.cpp LIBS ptm_test_support)
ptm_add_test(simulate_test SOURCES simulate_test.cpp LIBS ptm_capture)
