# Tests of the model library (model types, bases, factorings, every model format).
ptm_add_test(ptm_format_test SOURCES ptm_format_test.cpp LIBS ptm_render)
ptm_add_test(rti_format_test SOURCES rti_format_test.cpp LIBS ptm_render)
ptm_add_test(real_files_test SOURCES real_files_test.cpp LIBS ptm_render)
ptm_add_test(ptm_lrgb_test SOURCES ptm_lrgb_test.cpp LIBS ptm_test_support)
ptm_add_test(model_io_test SOURCES model_io_test.cpp LIBS ptm_test_support OpenEXR::OpenEXR Imath::Imath)
ptm_add_test(learned_eval_test SOURCES learned_eval_test.cpp LIBS ptm_test_support)
