# Tests of the capture library (manifest, .lp) and, in the subfolders, of its neighbours: base/
# (atomic and raw files), codecs/ (our image readers and writers), sim/ (the simulator).
ptm_add_test(lp_test SOURCES lp_test.cpp LIBS ptm_test_support)
ptm_add_test(manifest_test SOURCES manifest_test.cpp LIBS ptm_test_support)
add_subdirectory(base)
add_subdirectory(codecs)
add_subdirectory(sim)
