// MP4 (H.264, yuv420p) recording through libavformat/libavcodec/libswscale with libx264, and a
// Recorder that renders and encodes scenes on their own threads, beside the simulation.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "render/renderer.hpp"
#include "render/scene.hpp"

namespace tracklab::render {

struct VideoOptions {
  std::filesystem::path file;       // .mp4
  int width = 1280, height = 720;   // pixels, both even (yuv420p halves chroma)
  int fps = 30;                     // frames per second of simulated time
  std::string preset = "veryfast";  // x264 preset
  int crf = 23;                     // x264 constant rate factor, 0..51
};

// Throws std::invalid_argument on sizes, frame rates or crf the encoder would reject.
void validate(const VideoOptions& options);

// Encodes RGBA frames in order; pts is the frame index (1/fps time base). Not thread-safe.
class VideoWriter {
 public:
  // Opens the encoder and the file and writes the header: every error is raised here, naming the
  // file (std::invalid_argument for bad options, std::runtime_error for the rest).
  explicit VideoWriter(const VideoOptions& options);
  ~VideoWriter();  // finish(), errors swallowed
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Appends frame (width x height RGBA) repeat times, i.e. for repeat / fps seconds.
  void write(const Image& frame, int repeat = 1);
  // Flushes the encoder and writes the trailer (moov at the front); idempotent.
  void finish();
  std::int64_t frames() const;  // frames written so far
  const VideoOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct RecorderOptions {
  VideoOptions video;
  RenderOptions render;  // width and height are taken from video
  int queue = 4;         // scenes waiting to be rendered; submit() blocks beyond that
};

// Records a run: submit() scenes at simulated times; frame k shows the latest scene submitted at
// or before k / fps. Rendering and encoding run on two threads of their own.
class Recorder {
 public:
  // Validates and opens everything (file, encoder, OpenGL context, font); throws before any run.
  explicit Recorder(const RecorderOptions& options);
  ~Recorder();  // finish(), errors swallowed: an abandoned recording is still a valid file
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Loads the scene's meshes now (throws naming a bad file), so a run does not start with them.
  void prepare(const Scene& scene);
  // True when a frame falls due at simulated time t (lets the caller skip building a scene).
  bool due(double t) const;
  // Queues scene for the frames due up to time t (none, one, or several repeats); copies it.
  // Rethrows an error of the render or encode thread.
  void submit(double t, const Scene& scene);
  // Renders what is queued, flushes the encoder and closes the file; idempotent and safe to call
  // from any thread, e.g. after a Ctrl-C flag ended the run loop (not from the signal handler).
  // Rethrows an error of the worker threads.
  void finish();
  std::int64_t frames() const;  // frames submitted (including repeats)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The FFmpeg libraries' version string (av_version_info), for a report's versions line.
std::string ffmpeg_version();

}  // namespace tracklab::render
