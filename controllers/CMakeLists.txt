# The plugin ABI (one C header) and the built-in controllers, each a plugin built through it.
add_library(tracklab_abi INTERFACE)
add_library(tracklab::abi ALIAS tracklab_abi)
set_target_properties(tracklab_abi PROPERTIES EXPORT_NAME abi)
target_include_directories(tracklab_abi INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

# Where the host loader (sim/controller_plugin.cpp) looks besides TRACKLAB_PLUGIN_PATH: this
# build's plugin folder, and the install's relative to the installed executable. Carried by the
# ABI target in the build tree only, since tracklab_sim links it; the installed package has none.
file(RELATIVE_PATH _tracklab_bin_to_plugins /_/${CMAKE_INSTALL_BINDIR} /_/${TRACKLAB_INSTALL_PLUGIN_DIR})
target_compile_definitions(tracklab_abi INTERFACE
  $<BUILD_INTERFACE:TRACKLAB_HOST_BUILD_PLUGIN_DIR="${TRACKLAB_BUILD_PLUGIN_DIR}">
  $<BUILD_INTERFACE:TRACKLAB_HOST_INSTALL_PLUGIN_REL="${_tracklab_bin_to_plugins}">)

# The kinematic layer every built-in shares, compiled into each plugin.
add_library(tracklab_kinematic_layer STATIC builtin/kinematic_layer.cpp)
target_include_directories(tracklab_kinematic_layer PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(tracklab_kinematic_layer PUBLIC tracklab::abi)
set_target_properties(tracklab_kinematic_layer PROPERTIES
  POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)

# Built-in plugins: <target> -> ${TRACKLAB_BUILD_PLUGIN_DIR}/libtracklab_<name>.so.
set(TRACKLAB_BUILTIN_CONTROLLERS)
foreach(spec "lacr-kinematic:lacr_kinematic" "lacr:lacr" "pi:pi")
  string(REPLACE ":" ";" spec ${spec})
  list(GET spec 0 name)
  list(GET spec 1 source)
  string(REPLACE "-" "_" target tracklab_${name})
  add_library(${target} MODULE builtin/${source}.cpp)
  target_link_libraries(${target} PRIVATE tracklab_kinematic_layer)
  set_target_properties(${target} PROPERTIES
    PREFIX "lib" OUTPUT_NAME tracklab_${name}
    LIBRARY_OUTPUT_DIRECTORY ${TRACKLAB_BUILD_PLUGIN_DIR}
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  list(APPEND TRACKLAB_BUILTIN_CONTROLLERS ${target})
endforeach()
add_custom_target(tracklab_controllers DEPENDS ${TRACKLAB_BUILTIN_CONTROLLERS})
set(TRACKLAB_BUILTIN_CONTROLLERS ${TRACKLAB_BUILTIN_CONTROLLERS} PARENT_SCOPE)

# Install, all in the `controllers` component: the ABI header, the plugins, and a CMake package
# whose find_package(tracklab) gives tracklab::abi for out-of-tree plugins.
include(CMakePackageConfigHelpers)
set(_tracklab_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/tracklab)
install(FILES tracklab/controller.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tracklab
  COMPONENT controllers)
install(TARGETS tracklab_abi EXPORT tracklabTargets COMPONENT controllers)
install(TARGETS ${TRACKLAB_BUILTIN_CONTROLLERS}
  LIBRARY DESTINATION ${TRACKLAB_INSTALL_PLUGIN_DIR} COMPONENT controllers)
install(EXPORT tracklabTargets NAMESPACE tracklab:: DESTINATION ${_tracklab_cmake_dir}
  COMPONENT controllers)
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/tracklabConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/tracklabConfig.cmake
  INSTALL_DESTINATION ${_tracklab_cmake_dir}
  PATH_VARS TRACKLAB_INSTALL_PLUGIN_DIR CMAKE_INSTALL_INCLUDEDIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tracklabConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tracklabConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/tracklabConfigVersion.cmake
  DESTINATION ${_tracklab_cmake_dir} COMPONENT controllers)
