find_package(yaml-cpp CONFIG REQUIRED)
find_package(PNG REQUIRED)

add_library(densik_io
  src/file_error.cc
  src/yaml_fields.cc
  src/module_entry.cc
  src/manipulator_file.cc
  src/distinct_names.cc
  src/map_yaml.cc
  src/pgm_image.cc
  src/png_image.cc
  src/map_file.cc
)
add_library(densik::io ALIAS densik_io)
target_include_directories(densik_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(densik_io PUBLIC densik::core PRIVATE yaml-cpp PNG::PNG)
set_target_properties(densik_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
