# The relightable model: its types, basis evaluation, colour factorings, the light matrix's
# solve, and every model format's readers, writers and streaming sinks. The fitter (fit/) and
# the renderers (render/) both stand on it; it knows nothing of fitting photographs.
add_library(ptm_model
  basis.cpp
  learned.cpp
  learned_grid.cpp
  learned_json.cpp
  compact_write.cpp
  compact_read.cpp
  model.cpp
  factoring.cpp
  light_solve.cpp
  ptm_jpeg.cpp
  ptm_quantise.cpp
  ptm_reader.cpp
  ptm_writer.cpp
  ptm_sink.cpp
  rti_format.cpp
  rti_sink.cpp
  exr_sink.cpp
  convert_sink.cpp
  model_io.cpp
  model_rows.cpp
  describe.cpp
)
target_link_libraries(ptm_model
  PUBLIC ptm_capture ptm_codecs
  PRIVATE nlohmann_json::nlohmann_json OpenEXR::OpenEXR Imath::Imath)
