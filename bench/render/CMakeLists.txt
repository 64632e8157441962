# Recording cost (scene update + render + encode) against the ffmpeg command line encoding the
# same number of testsrc frames with the same x264 preset, measured in the same run.
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE tracklab_render)
