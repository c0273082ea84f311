# Tests of `ptm publish` (publish/): the compact form and its tiles, the command's bad input and
# folder handling, the pipeline's PUBLISH=yes, and the viewer in a real headless Chromium.
add_library(ptm_browser_harness STATIC browser_harness.cpp)
target_link_libraries(ptm_browser_harness PUBLIC ptm_base opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)
ptm_add_test(publish_test SOURCES publish_test.cpp LIBS ptm_publish ptm_test_support OpenEXR::OpenEXR
  PREFIX Publish.)
ptm_add_test(publish_cli_test SOURCES publish_cli_test.cpp LIBS ptm_publish ptm_test_support PREFIX PublishCli.)
add_dependencies(publish_cli_test ptm)
ptm_add_test(publish_browser_test SOURCES publish_browser_test.cpp
  LIBS ptm_publish ptm_browser_harness ptm_test_support PREFIX PublishBrowser.)
add_dependencies(publish_browser_test ptm)
