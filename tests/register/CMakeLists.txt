# Tests of the register stage: conventions and parts on synthetic data, small simulated
# turntable scenes (accuracy and the hard cases), the command line.
ptm_add_test(register_test PREFIX register: SOURCES parts_test.cpp scenes_test.cpp masks_test.cpp LIBS ptm_register ptm_test_support)
ptm_add_test(register_cli_test PREFIX register: SOURCES register_cli_test.cpp valid_pixels_test.cpp LIBS ptm_register ptm_test_support)
add_dependencies(register_cli_test ptm)
# Hard captures (issue 12): the samples turntable_hard and turntable_spin without angles, a
# nominal angle far off, the real texture of ../shared's tablet turned at random.
ptm_add_test(register_hard_test PREFIX register: SOURCES hard_captures_test.cpp LIBS ptm_register ptm_render ptm_test_support)
