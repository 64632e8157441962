tracklab_add_gtests(LIBS tracklab_render PkgConfig::FFMPEG
  TESTS render_plots_test render_renderer_test render_video_test)
