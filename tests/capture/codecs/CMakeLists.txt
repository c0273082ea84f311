# Our codecs against OpenCV's imgcodecs (linked by the tests only) and libpng directly.
ptm_add_test(row_reader_test SOURCES row_reader_test.cpp LIBS ptm_test_support PkgConfig::PNG PkgConfig::TIFF)
ptm_add_test(image_write_test SOURCES image_write_test.cpp LIBS ptm_test_support)
# Encoding tags: metadata built byte by byte (tag_builders.h: zlib for PNG CRCs and iCCP),
# TIFFs written through libtiff.
find_package(ZLIB REQUIRED)
ptm_add_test(encoding_tags_test SOURCES encoding_tags_test.cpp LIBS ptm_test_support PkgConfig::TIFF ZLIB::ZLIB)
