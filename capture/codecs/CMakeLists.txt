# Image codecs: row readers and whole-image reading and writing of PNG, JPEG, TIFF and OpenEXR.
# Image files are read and written by our own codecs (row_reader.cpp, image_write.cpp), never
# by OpenCV's imgcodecs: its GDAL plugin loads ~130 shared libraries at every start (0.1 s and
# 35 MB resident before any work). Only tests and benchmarks link imgcodecs, to cross-check.
# encoding_tags.cpp reads what the files' metadata say about their encoding (ICC profiles,
# Exif, PNG chunks); it uses capture/encoding.h's type and inline constructors only, so this
# library still stands below ptm_capture. zlib inflates PNG iCCP profiles (libpng's own
# dependency, zlib1g-dev in scripts/install-deps.sh).
find_package(ZLIB REQUIRED)
add_library(ptm_codecs
  image_io.cpp
  image_write.cpp
  row_reader.cpp
  encoding_tags.cpp
  icc_profile.cpp
  exif.cpp
  tag_bytes.cpp
)
target_link_libraries(ptm_codecs
  PUBLIC ptm_base opencv_core opencv_imgproc
  PRIVATE OpenEXR::OpenEXR Imath::Imath PkgConfig::JPEG PkgConfig::PNG PkgConfig::TIFF ZLIB::ZLIB)
