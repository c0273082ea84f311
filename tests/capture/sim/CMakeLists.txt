# Tests of the simulator: each effect on the smallest scene that shows it.
ptm_add_test(simulate_test SOURCES simulate_test.cpp sphere_effects_test.cpp
  texture_effects_test.cpp turntable_effects_test.cpp near_lamp_test.cpp LIBS ptm_sim)
