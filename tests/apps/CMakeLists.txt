# End-to-end tests of the ptm command line.
ptm_add_test(cli_test SOURCES cli_test.cpp LIBS ptm_test_support)
add_dependencies(cli_test ptm)
ptm_add_test(pipeline_test SOURCES pipeline_test.cpp LIBS ptm_test_support)
add_dependencies(pipeline_test ptm)
# `ptm bench --tiny`: the accuracy-versus-time reports (about 15 s).
ptm_add_test(bench_test SOURCES bench_test.cpp LIBS ptm_test_support)
add_dependencies(bench_test ptm)
# Issue 13 end to end: the near_lamp sample through lights and fit (about 20 s).
ptm_add_test(near_lamp_cli_test SOURCES near_lamp_cli_test.cpp LIBS ptm_test_support nlohmann_json::nlohmann_json)
add_dependencies(near_lamp_cli_test ptm)
# Issue 21 end to end: encodings, fit spaces, validity masks.
ptm_add_test(encoding_cli_test SOURCES encoding_cli_test.cpp LIBS ptm_test_support)
add_dependencies(encoding_cli_test ptm)
# The real photographs of ../shared/data/real-captures (skipped when absent).
ptm_add_test(real_captures_test SOURCES real_captures_test.cpp LIBS ptm_test_support)
add_dependencies(real_captures_test ptm)
# register then fit on a turntable capture, against the same scene unturned (about 15 s).
ptm_add_test(turntable_chain_test SOURCES turntable_chain_test.cpp LIBS ptm_test_support nlohmann_json::nlohmann_json)
add_dependencies(turntable_chain_test ptm)
