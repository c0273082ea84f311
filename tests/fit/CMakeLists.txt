# Tests of the fit library (solver, streaming passes, near lamps, sinks fed by the fitter).
ptm_add_test(fitter_test SOURCES fitter_test.cpp LIBS ptm_test_support)
ptm_add_test(ptm_sink_test SOURCES ptm_sink_test.cpp LIBS ptm_test_support)
ptm_add_test(accumulate_test SOURCES accumulate_test.cpp LIBS ptm_test_support)
ptm_add_test(near_lamp_fit_test SOURCES near_lamp_fit_test.cpp LIBS ptm_test_support)
ptm_add_test(stream_sinks_test SOURCES stream_sinks_test.cpp LIBS ptm_test_support)
ptm_add_test(masked_fit_test SOURCES masked_fit_test.cpp LIBS ptm_test_support ptm_render)
ptm_add_test(learned_fit_test SOURCES learned_fit_test.cpp LIBS ptm_test_support ptm_render OpenEXR::OpenEXR)
ptm_add_test(compact_model_test SOURCES compact_model_test.cpp LIBS ptm_test_support)
