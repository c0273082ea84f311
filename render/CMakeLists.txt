add_library(ptm_render
  cpu_render.cpp
  derived.cpp
)
target_link_libraries(ptm_render PUBLIC ptm_fit)
