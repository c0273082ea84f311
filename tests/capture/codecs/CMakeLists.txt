# Our codecs against OpenCV's imgcodecs (linked by the tests only) and libpng directly.
ptm_add_test(row_reader_test SOURCES row_reader_test.cpp LIBS ptm_test_support PkgConfig::PNG PkgConfig::TIFF)
ptm_add_test(image_write_test SOURCES image_write_test.cpp LIBS ptm_test_support)
