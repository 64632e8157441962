# Offscreen rendering (OSMesa), MP4 recording (FFmpeg's libraries) and the paper's figures
# (PLplot). Knows nothing of the simulator: the app maps a run into render::Scene.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET GLOBAL osmesa)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET GLOBAL libavcodec libavformat libswscale libavutil)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET GLOBAL freetype2)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET GLOBAL plplot)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET GLOBAL assimp)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET GLOBAL libpng)
pkg_check_modules(LIBJPEG REQUIRED IMPORTED_TARGET GLOBAL libjpeg)  # --snapshot F.jpg

add_library(tracklab_render STATIC camera.cpp font.cpp image.cpp plots.cpp renderer.cpp video.cpp)
target_include_directories(tracklab_render PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(tracklab_render
  PUBLIC Eigen3::Eigen
  PRIVATE tracklab_core PkgConfig::OSMESA PkgConfig::FFMPEG PkgConfig::FREETYPE PkgConfig::PLPLOT
          PkgConfig::ASSIMP PkgConfig::LIBPNG PkgConfig::LIBJPEG yaml-cpp Threads::Threads)
