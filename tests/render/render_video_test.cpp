// Records videos and reads them back with libavformat/libavcodec: codec, size, pixel format,
// frame count against simulated duration x fps, and that interrupted recordings still decode.
#include <gtest/gtest.h>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "render/video.hpp"

namespace tr = tracklab::render;
namespace fs = std::filesystem;

namespace {

struct Probe {
  AVCodecID codec = AV_CODEC_ID_NONE;
  int width = 0, height = 0;
  AVPixelFormat pix_fmt = AV_PIX_FMT_NONE;
  int frames = 0;                       // decoded
  double duration = 0;                  // s, container
  double fps = 0;                       // stream's average frame rate
  std::vector<std::uint8_t> first_rgb;  // first decoded frame, RGB24
};

// Decodes every frame of file; fails the test (returns what it got) on errors.
Probe probe(const fs::path& file) {
  Probe p;
  AVFormatContext* fmt = nullptr;
  if (avformat_open_input(&fmt, file.c_str(), nullptr, nullptr) < 0) {
    ADD_FAILURE() << "cannot open " << file;
    return p;
  }
  EXPECT_GE(avformat_find_stream_info(fmt, nullptr), 0);
  const int index = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  EXPECT_GE(index, 0);
  if (index < 0) return avformat_close_input(&fmt), p;
  const AVStream* st = fmt->streams[index];
  p.codec = st->codecpar->codec_id;
  p.width = st->codecpar->width;
  p.height = st->codecpar->height;
  p.pix_fmt = AVPixelFormat(st->codecpar->format);
  p.duration = double(fmt->duration) / AV_TIME_BASE;
  p.fps = av_q2d(st->avg_frame_rate);
  const AVCodec* dec = avcodec_find_decoder(p.codec);
  AVCodecContext* ctx = avcodec_alloc_context3(dec);
  avcodec_parameters_to_context(ctx, st->codecpar);
  EXPECT_EQ(avcodec_open2(ctx, dec, nullptr), 0);
  AVPacket* pkt = av_packet_alloc();
  AVFrame* frame = av_frame_alloc();
  auto receive = [&] {
    while (avcodec_receive_frame(ctx, frame) == 0) {
      if (p.frames++ == 0) {
        p.first_rgb.resize(std::size_t(frame->width) * frame->height * 3);
        SwsContext* sws = sws_getContext(frame->width, frame->height, AVPixelFormat(frame->format),
                                         frame->width, frame->height, AV_PIX_FMT_RGB24,
                                         SWS_BILINEAR, nullptr, nullptr, nullptr);
        std::uint8_t* dst[1] = {p.first_rgb.data()};
        const int stride[1] = {frame->width * 3};
        sws_scale(sws, frame->data, frame->linesize, 0, frame->height, dst, stride);
        sws_freeContext(sws);
      }
    }
  };
  while (av_read_frame(fmt, pkt) >= 0) {
    if (pkt->stream_index == index) {
      EXPECT_GE(avcodec_send_packet(ctx, pkt), 0);
      receive();
    }
    av_packet_unref(pkt);
  }
  avcodec_send_packet(ctx, nullptr);
  receive();
  av_frame_free(&frame);
  av_packet_free(&pkt);
  avcodec_free_context(&ctx);
  avformat_close_input(&fmt);
  return p;
}

const tr::Rgba kBox{0.9f, 0.3f, 0.1f, 1};

// A big box under a fixed camera straight above it: the image centre is its lit top face.
tr::Scene scene_at(double t) {
  tr::Scene s;
  s.time = t;
  s.show_hud = false;
  tr::Shape b;
  b.size = {3, 3, 0.5};
  b.color = kBox;
  b.pose = Eigen::Translation3d(0, 0, 0.25) * Eigen::Isometry3d::Identity();
  s.world.push_back(b);
  s.reference.points = {{-4, -2}, {4 * std::cos(t), 2}};
  return s;
}

tr::RecorderOptions options(const fs::path& file, int w, int h) {
  tr::RecorderOptions o;
  o.video.file = file;
  o.video.width = w, o.video.height = h;
  o.video.fps = 30;
  o.render.samples = 1;  // keeps the test quick; anti-aliasing is the renderer test's business
  o.render.camera = tr::parse_camera("fixed:0,0,10:0,0,0");
  return o;
}

fs::path out(const std::string& name) {
  const fs::path dir = fs::path(TRACKLAB_BINARY_DIR) / "render_test_videos";
  fs::create_directories(dir);
  fs::remove(dir / name);
  return dir / name;
}

class VideoTest : public ::testing::Test {
 protected:
  void SetUp() override { unsetenv("DISPLAY"); }
};

}  // namespace

TEST_F(VideoTest, TwoSecondsOfSimulationGiveTwoSecondsOfH264) {
  const fs::path file = out("two_seconds.mp4");
  {
    tr::Recorder rec(options(file, 320, 240));
    // A 10 ms control period for 2 s: frames fall due at k/30 s, k = 0..60.
    for (int i = 0; i <= 200; ++i) rec.submit(i * 0.01, scene_at(i * 0.01));
    EXPECT_EQ(rec.frames(), 61);
    rec.finish();
  }
  const Probe p = probe(file);
  EXPECT_EQ(p.codec, AV_CODEC_ID_H264);
  EXPECT_EQ(p.width, 320);
  EXPECT_EQ(p.height, 240);
  EXPECT_EQ(p.pix_fmt, AV_PIX_FMT_YUV420P);
  EXPECT_NEAR(p.fps, 30, 1e-9);
  // duration x fps = frames, +-1 (the container may count the last frame's length or not).
  EXPECT_NEAR(p.duration * 30, p.frames, 1.0);
  EXPECT_EQ(p.frames, 61);
  EXPECT_NEAR(p.duration, 2.0, 2.0 / 30 + 1e-6);

  // Colours survive RGB -> yuv420p -> H.264 -> RGB: the centre is the box's lit top,
  // 0.35 + 0.65 * (0,0,1).l of its colour; lossy coding and BT.601 rounding: within 12 levels.
  ASSERT_FALSE(p.first_rgb.empty());
  const tr::RenderOptions ro;
  const double k = ro.ambient + ro.diffuse * ro.light_direction.normalized().z();
  const std::uint8_t* c = &p.first_rgb[(120 * 320 + 160) * 3];
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(c[ch], kBox[ch] * k * 255, 12) << "channel " << ch;

  // faststart: the index (moov) precedes the media data (mdat), so browsers start at once.
  std::ifstream f(file, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(f)), {});
  ASSERT_NE(bytes.find("moov"), std::string::npos);
  EXPECT_LT(bytes.find("moov"), bytes.find("mdat"));
}

TEST_F(VideoTest, CoarseControlPeriodsRepeatFramesSoTimeIsKept) {
  // Submitting every 0.1 s for 3 s still gives 3 s at 30 fps: each scene covers 3 frames.
  const fs::path file = out("coarse.mp4");
  {
    tr::Recorder rec(options(file, 160, 120));
    for (int i = 0; i <= 30; ++i) {
      EXPECT_TRUE(rec.due(i * 0.1));
      rec.submit(i * 0.1, scene_at(i * 0.1));
    }
    EXPECT_FALSE(rec.due(3.0));  // already covered
  }
  const Probe p = probe(file);
  EXPECT_EQ(p.frames, 91);
  EXPECT_NEAR(p.duration, 3.0, 2.0 / 30);
}

TEST_F(VideoTest, AnAbandonedRecordingStillDecodes) {
  // As an interrupted run: 1 s of frames, then the recorder is destroyed without finish().
  const fs::path file = out("abandoned.mp4");
  {
    tr::Recorder rec(options(file, 320, 240));
    for (int k = 0; k < 30; ++k) rec.submit(k / 30.0, scene_at(k / 30.0));
  }
  const Probe p = probe(file);
  EXPECT_EQ(p.codec, AV_CODEC_ID_H264);
  EXPECT_EQ(p.frames, 30);
  EXPECT_NEAR(p.duration, 1.0, 2.0 / 30);
}

TEST_F(VideoTest, FinishIsIdempotentAndThreadSafe) {
  const fs::path file = out("finish_twice.mp4");
  tr::Recorder rec(options(file, 160, 120));
  for (int k = 0; k < 10; ++k) rec.submit(k / 30.0, scene_at(0));
  std::thread other([&] { rec.finish(); });  // as a shutdown path on another thread would
  rec.finish();
  other.join();
  rec.finish();
  EXPECT_THROW(rec.submit(1.0, scene_at(1)), std::logic_error);
  EXPECT_EQ(probe(file).frames, 10);
}

TEST_F(VideoTest, VideoWriterEncodesGivenFrames) {
  const fs::path file = out("writer.mp4");
  {
    tr::VideoOptions o;
    o.file = file;
    o.width = 64, o.height = 48, o.fps = 25, o.preset = "ultrafast";
    tr::VideoWriter w(o);
    tr::Image img{64, 48, std::vector<std::uint8_t>(64 * 48 * 4, 128)};
    w.write(img, 20);
    w.write(img);
    EXPECT_EQ(w.frames(), 21);
    tr::Image wrong{32, 48, std::vector<std::uint8_t>(32 * 48 * 4, 0)};
    EXPECT_THROW(w.write(wrong), std::runtime_error);
  }
  const Probe p = probe(file);
  EXPECT_EQ(p.frames, 21);
  EXPECT_NEAR(p.fps, 25, 1e-9);
}

// The video is written under a temporary name and renamed once its trailer is written: while
// it records, nothing lies under the final name that a player would find unplayable.
TEST_F(VideoTest, TheFinalNameAppearsOnlyOnceTheVideoIsWhole) {
  const fs::path file = out("whole.mp4");
  {
    tr::VideoOptions o;
    o.file = file;
    o.width = 64, o.height = 48, o.fps = 25, o.preset = "ultrafast";
    tr::VideoWriter w(o);
    w.write(tr::Image{64, 48, std::vector<std::uint8_t>(64 * 48 * 4, 128)}, 5);
    EXPECT_FALSE(fs::exists(file));
    w.finish();
    EXPECT_TRUE(fs::exists(file));
  }
  EXPECT_EQ(probe(file).frames, 5);
  for (const auto& e : fs::directory_iterator(file.parent_path()))
    EXPECT_EQ(e.path().extension(), ".mp4") << "left behind: " << e.path();
}

// MP4 bytes under another name would be a file that lies about itself; a run's own log.csv or
// xy.png given as the video would be overwritten.
TEST_F(VideoTest, ANameOtherThanMp4IsRefused) {
  for (const char* name : {"run.avi", "log.csv", "xy.png", "video"}) {
    tr::VideoOptions o;
    o.file = out(name);
    o.width = 64, o.height = 48;
    try {
      tr::validate(o);
      ADD_FAILURE() << name << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("give a FILE.mp4"), std::string::npos) << e.what();
    }
  }
  tr::VideoOptions o;
  o.file = out("upper.MP4");
  o.width = 64, o.height = 48;
  EXPECT_NO_THROW(tr::validate(o));
}

TEST_F(VideoTest, BadInputIsRejectedWhenOpening) {
  auto message = [](const tr::RecorderOptions& o) -> std::string {
    try {
      tr::Recorder rec(o);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  };
  const fs::path file = out("bad.mp4");
  auto m = message(options(file, 321, 240));
  EXPECT_NE(m.find("odd"), std::string::npos) << m;
  m = message(options(file, 320, 0));
  EXPECT_NE(m.find("320x0"), std::string::npos) << m;
  m = message(options("/nonexistent-dir/run.mp4", 320, 240));
  EXPECT_NE(m.find("/nonexistent-dir/run.mp4"), std::string::npos) << m;
  auto o = options(file, 320, 240);
  o.video.fps = 0;
  EXPECT_NE(message(o).find("frame rate"), std::string::npos);
  o = options(file, 320, 240);
  o.video.preset = "warp-speed";
  m = message(o);
  EXPECT_NE(m.find("warp-speed"), std::string::npos) << m;
  EXPECT_FALSE(fs::exists(file)) << "a rejected recording left a file";

  // A mesh that cannot load is reported by prepare(), before the run.
  tr::Recorder rec(options(out("mesh.mp4"), 160, 120));
  tr::Scene s;
  tr::Shape mesh;
  mesh.kind = tr::Shape::Kind::mesh;
  mesh.mesh = "/nonexistent/base.stl";
  s.world.push_back(mesh);
  EXPECT_THROW(rec.prepare(s), std::runtime_error);
}
