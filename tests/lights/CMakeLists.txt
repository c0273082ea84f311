# Tests of the lights stage: simulator scenes, synthetic hard cases, the command line.
ptm_add_test(lights_test SOURCES lights_test.cpp LIBS ptm_lights ptm_test_support)
ptm_add_test(lights_cases_test SOURCES cases_test.cpp LIBS ptm_lights ptm_test_support)
ptm_add_test(lights_cli_test SOURCES lights_cli_test.cpp LIBS ptm_lights ptm_test_support)
add_dependencies(lights_cli_test ptm)
# The self-checks (trust regions, suspect lights, exit 3) and a person's overrides.
ptm_add_test(lights_checks_test SOURCES checks_test.cpp LIBS ptm_lights ptm_test_support)
add_dependencies(lights_checks_test ptm)
# Spheres as real photographs show them (samples/chrome_ball, small_spheres, border_spheres).
ptm_add_test(lights_real_spheres_test SOURCES real_spheres_test.cpp LIBS ptm_lights ptm_render ptm_test_support
             nlohmann_json::nlohmann_json)
# The real chrome ball of ../shared/data/real-captures (skipped when absent).
ptm_add_test(lights_real_chrome_test SOURCES real_chrome_test.cpp LIBS ptm_lights ptm_codecs ptm_test_support)
# The clip level estimated from the images (JPEG ringing, lossless, 16-bit, float).
ptm_add_test(lights_saturation_test SOURCES saturation_test.cpp LIBS ptm_lights ptm_test_support)
# The rim model's circle on synthetic blurred discs.
ptm_add_test(lights_rim_model_test SOURCES rim_model_test.cpp LIBS ptm_lights ptm_test_support)
