# `cmake --install` makes densik a CMake package: find_package(densik) gives densik::client and
# densik::core (and densik::proto and densik::wire, which densik::client's headers need).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# densik_core, densik_proto and densik_wire are defined in core/, proto/ and wire/;
# install(TARGETS) may name them from here (CMake >= 3.13). Their export names follow the
# densik:: aliases.
set_target_properties(densik_core PROPERTIES EXPORT_NAME core)
set_target_properties(densik_proto PROPERTIES EXPORT_NAME proto)

# proto/ puts its generated folder on the include path as a plain build-tree path, which an
# exported target must not carry; wrap it so that the installed target points at include/.
# (Better done in proto/CMakeLists.txt itself: target_include_directories(densik_proto SYSTEM
# PUBLIC $<BUILD_INTERFACE:${DENSIK_PROTO_OUT}> $<INSTALL_INTERFACE:include>).)
get_target_property(densik_proto_binary_dir densik_proto BINARY_DIR)
set(densik_proto_gen_dir ${densik_proto_binary_dir}/gen)
set_target_properties(densik_proto PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES
    "$<BUILD_INTERFACE:${densik_proto_gen_dir}>;$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>"
  INTERFACE_SYSTEM_INCLUDE_DIRECTORIES
    "$<BUILD_INTERFACE:${densik_proto_gen_dir}>;$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")

install(TARGETS densik_core densik_proto densik_wire densik_client
  EXPORT densikTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

install(DIRECTORY ${PROJECT_SOURCE_DIR}/core/include/densik ${PROJECT_SOURCE_DIR}/wire/include/densik
                  ${CMAKE_CURRENT_SOURCE_DIR}/include/densik
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${densik_proto_gen_dir}/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h")
install(EXPORT densikTargets
  NAMESPACE densik::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/densik)

configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/cmake/densikConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/densikConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/densik)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/densikConfigVersion.cmake
  VERSION ${PROJECT_VERSION}
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/densikConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/densikConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/densik)
