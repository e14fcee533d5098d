# densik_svg: the figures of densik-sim, densik-cli and densik-loadtest as SVG, from core types
# only (no client, no gRPC), so that the in-process densik-sim can draw them too.
add_library(densik_svg STATIC
  src/svg_document.cc
  src/arm_figure.cc
  src/tradeoff_plot.cc
  src/latency_plot.cc
)
add_library(densik::svg ALIAS densik_svg)
target_include_directories(densik_svg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(densik_svg PUBLIC densik::core)
