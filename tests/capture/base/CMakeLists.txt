# Tests of the ground floor: atomic outputs and positional raw files.
ptm_add_test(raw_file_test SOURCES raw_file_test.cpp LIBS ptm_test_support)
ptm_add_test(atomic_file_test SOURCES atomic_file_test.cpp LIBS ptm_test_support)
