add_library(densik_core
  src/se2.cc
  src/module.cc
  src/manipulator.cc
  src/frame_memo.cc
  src/large_pages.cc
  src/density_function.cc
  src/section_densities.cc
  src/obstacle_map.cc
  src/map_io.cc
  src/collision.cc
  src/sectors.cc
  src/solver.cc
  src/reach.cc
  src/search.cc
  src/fewest_switches.cc
  src/transition.cc
  src/path_search.cc
  src/module_kinds.cc
  src/arm_model.cc
  src/density_memory.cc
)
add_library(densik::core ALIAS densik_core)
target_include_directories(densik_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(densik_core PUBLIC Eigen3::Eigen PRIVATE Threads::Threads)
set_target_properties(densik_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
