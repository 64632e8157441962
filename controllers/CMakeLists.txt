# The plugin ABI (one C header) and the built-in controllers, each a plugin built through it.
add_library(tracklab_abi INTERFACE)
add_library(tracklab::abi ALIAS tracklab_abi)
target_include_directories(tracklab_abi INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
