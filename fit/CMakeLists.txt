add_library(ptm_fit
  basis.cpp
  model.cpp
  ptm_reader.cpp
  ptm_writer.cpp
  ptm_quantise.cpp
  ptm_sink.cpp
  rti_sink.cpp
  exr_sink.cpp
  convert_sink.cpp
  ptm_jpeg.cpp
  rti_format.cpp
  light_solve.cpp
  factoring.cpp
  samples.cpp
  band_stream.cpp
  accumulate.cpp
  sample_set.cpp
  fitter.cpp
  model_io.cpp
  describe.cpp
  evaluate.cpp
)
target_link_libraries(ptm_fit
  PUBLIC ptm_capture ptm_codecs
  PRIVATE nlohmann_json::nlohmann_json OpenEXR::OpenEXR Imath::Imath)
