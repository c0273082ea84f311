# The hard-case suite (issue 6): each case its own minimal simulated scene; bad input of every
# kind through the real `ptm` binary.
ptm_add_test(hard_fit_cases_test SOURCES fit_cases_test.cpp LIBS ptm_test_support)
ptm_add_test(hard_lights_cases_test SOURCES lights_cases_test.cpp LIBS ptm_lights ptm_test_support)
ptm_add_test(hard_bad_model_input_test SOURCES bad_model_input_test.cpp LIBS ptm_test_support)
add_dependencies(hard_bad_model_input_test ptm)
ptm_add_test(hard_bad_capture_input_test SOURCES bad_capture_input_test.cpp
             LIBS ptm_test_support nlohmann_json::nlohmann_json)
add_dependencies(hard_bad_capture_input_test ptm)
ptm_add_test(hard_register_cases_test SOURCES register_cases_test.cpp
             LIBS ptm_test_support nlohmann_json::nlohmann_json)
add_dependencies(hard_register_cases_test ptm)
ptm_add_test(hard_parser_regression_test SOURCES parser_regression_test.cpp LIBS ptm_lights ptm_test_support)
