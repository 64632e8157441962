tracklab_add_gtests(tracklab_render PkgConfig::FFMPEG)
