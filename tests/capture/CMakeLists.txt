# Tests of the capture library (manifest, .lp, images, simulator).
ptm_add_test(lp_test SOURCES lp_test.cpp LIBS ptm_test_support)
ptm_add_test(manifest_test SOURCES manifest_test.cpp LIBS ptm_test_support)
ptm_add_test(simulate_test SOURCES simulate_test.cpp LIBS ptm_capture)
# Our codecs against OpenCV's imgcodecs (linked by the tests only) and libpng directly.
ptm_add_test(row_reader_test SOURCES row_reader_test.cpp LIBS ptm_test_support PkgConfig::PNG PkgConfig::TIFF)
ptm_add_test(image_write_test SOURCES image_write_test.cpp LIBS ptm_test_support)
ptm_add_test(raw_file_test SOURCES raw_file_test.cpp LIBS ptm_test_support)
ptm_add_test(atomic_file_test SOURCES atomic_file_test.cpp LIBS ptm_test_support)
