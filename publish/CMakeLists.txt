# Publishing a model on the web: the compact 8-bit form, its Deep Zoom tiles and the static
# site with our WebGL2 viewer (publish/web/, embedded at build time). Stands on model/ and the
# CPU renderer's derived quantities (render/derived.h), never on fit/.
set(PTM_WEB_FILES index.html ptmkit-gl.js ptmkit-viewer.js ptmkit-viewer.css)
set(_web_paths "")
foreach(_f ${PTM_WEB_FILES})
  list(APPEND _web_paths ${CMAKE_CURRENT_SOURCE_DIR}/web/${_f})
endforeach()
string(REPLACE ";" "\\;" _web_list "${PTM_WEB_FILES}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp "-DFILES=${_web_list}"
          -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/web -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${_web_paths} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "Embedding publish/web/")
add_library(ptm_publish
  compact.cpp
  planes.cpp
  dzi.cpp
  tile_codec.cpp
  tiles.cpp
  page.cpp
  site.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
)
target_link_libraries(ptm_publish
  PUBLIC ptm_model ptm_render nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::JPEG PkgConfig::PNG)
