// Times recording N frames at 640x480 / 30 fps (scene update, render and encode, all included)
// against `ffmpeg -f lavfi -i testsrc ...` encoding N frames with the same preset, in the same
// run, and reports the ratio (goal <= 1.5); then frames per second at 1280x720.
//   bench_render [N=300] [PRESET=veryfast]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "render/video.hpp"

namespace tr = tracklab::render;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

Eigen::Vector2d square(double s) {  // 4 m square, perimeter 16 m, s in metres along it
  s = std::fmod(s, 16.0);
  if (s < 4) return {s, 0};
  if (s < 8) return {4, s - 4};
  if (s < 12) return {12 - s, 4};
  return {0, 16 - s};
}

// A Pioneer-like robot (body, two wheels, caster) driving the square with the HUD on.
class Scenario {
 public:
  Scenario() {
    for (int i = 0; i <= 160; ++i) scene_.reference.points.push_back(square(i * 0.1));
    tr::Robot r;
    r.name = "lacr";
    r.truth_trail.color = r.color;
    r.odometry_trail.color = {0.55f, 0.65f, 0.95f, 1};
    scene_.robots.push_back(r);
  }
  const tr::Scene& at(double t) {
    const double s = 0.3 * t;
    const Eigen::Vector2d p = square(s), ahead = square(s + 0.05);
    const double heading = std::atan2(ahead.y() - p.y(), ahead.x() - p.x());
    tr::Robot& r = scene_.robots[0];
    r.pose = Eigen::Translation3d(p.x(), p.y(), 0) *
             Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ());
    r.shapes.clear();
    auto add = [&](tr::Shape::Kind kind, Eigen::Vector3d size, Eigen::Vector3d at, tr::Rgba c,
                   bool sideways) {
      tr::Shape sh;
      sh.kind = kind, sh.size = size, sh.color = c;
      sh.pose = r.pose * Eigen::Translation3d(at);
      if (sideways) sh.pose = sh.pose * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX());
      r.shapes.push_back(sh);
    };
    add(tr::Shape::Kind::box, {0.44, 0.38, 0.19}, {0, 0, 0.2}, {0.8f, 0.1f, 0.1f, 1}, false);
    add(tr::Shape::Kind::cylinder, {0.0975, 0, 0.05}, {0, 0.19, 0.0975}, {0.1f, 0.1f, 0.1f, 1},
        true);
    add(tr::Shape::Kind::cylinder, {0.0975, 0, 0.05}, {0, -0.19, 0.0975}, {0.1f, 0.1f, 0.1f, 1},
        true);
    add(tr::Shape::Kind::sphere, {0.04, 0, 0}, {-0.2, 0, 0.04}, {0.3f, 0.3f, 0.3f, 1}, false);
    r.truth_trail.points.push_back(p);
    r.odometry_trail.points.push_back(p + Eigen::Vector2d(0.02, 0.01) * std::sin(t));
    r.status.v_cmd = 0.3, r.status.w_cmd = 0.0, r.status.v = 0.29, r.status.w = 0.01;
    r.status.position_error = 0.012;
    scene_.time = t;
    return scene_;
  }

 private:
  tr::Scene scene_;
};

double record(const fs::path& file, int w, int h, int samples, int frames,
              const std::string& preset) {
  const auto t0 = Clock::now();
  tr::RecorderOptions o;
  o.video.file = file;
  o.video.width = w, o.video.height = h, o.video.fps = 30, o.video.preset = preset;
  o.render.samples = samples;
  tr::Recorder rec(o);
  Scenario scenario;
  for (int k = 0; k < frames; ++k) rec.submit(k / 30.0, scenario.at(k / 30.0));
  rec.finish();
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double ffmpeg_baseline(const fs::path& file, int frames, const std::string& preset) {
  const std::string cmd =
      "ffmpeg -hide_banner -loglevel error -y -f lavfi -i testsrc=size=640x480:rate=30 "
      "-frames:v " +
      std::to_string(frames) + " -c:v libx264 -preset " + preset + " -pix_fmt yuv420p '" +
      file.string() + "'";
  const auto t0 = Clock::now();
  if (std::system(cmd.c_str()) != 0) {
    std::fprintf(stderr, "bench_render: the baseline failed: %s\n", cmd.c_str());
    std::exit(1);
  }
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 300;
  const std::string preset = argc > 2 ? argv[2] : "veryfast";
  unsetenv("DISPLAY");
  const fs::path dir = fs::temp_directory_path() / "tracklab-bench-render";
  fs::create_directories(dir);

  // Baseline before and after, averaged, so a change of machine load hits both sides.
  const double base1 = ffmpeg_baseline(dir / "baseline.mp4", n, preset);
  const double msaa = record(dir / "msaa4.mp4", 640, 480, 4, n, preset);
  const double plain = record(dir / "samples1.mp4", 640, 480, 1, n, preset);
  const double video = record(dir / "samples2.mp4", 640, 480, 2, n, preset);
  const double base2 = ffmpeg_baseline(dir / "baseline.mp4", n, preset);
  const double base = (base1 + base2) / 2;
  std::printf("frames: %d at 640x480, 30 fps, x264 preset %s\n", n, preset.c_str());
  std::printf("%-44s %8.3f s  %7.1f fps\n", "baseline: ffmpeg testsrc encode (mean of 2)", base,
              n / base);
  std::printf("%-44s %8.3f s  %7.1f fps  ratio %.2f\n", "record, 4x multisampling (default)", msaa,
              n / msaa, msaa / base);
  std::printf("%-44s %8.3f s  %7.1f fps  ratio %.2f\n", "record, samples=1 (smooth lines; --video)",
              plain, n / plain, plain / base);
  std::printf("%-44s %8.3f s  %7.1f fps  ratio %.2f\n", "record, 2x multisampling", video,
              n / video, video / base);

  const int n720 = std::max(30, n / 3);
  const double hd_msaa = record(dir / "hd_msaa4.mp4", 1280, 720, 4, n720, preset);
  const double hd_plain = record(dir / "hd_samples1.mp4", 1280, 720, 1, n720, preset);
  const double hd_video = record(dir / "hd_samples2.mp4", 1280, 720, 2, n720, preset);
  std::printf("1280x720, %d frames: 4x multisampling %.1f fps, 2x %.1f fps, samples=1 %.1f fps\n",
              n720, n720 / hd_msaa, n720 / hd_video, n720 / hd_plain);
  auto verdict = [&](double t) { return t / base <= 1.5 ? "met" : "MISSED"; };
  std::printf("goal: ratio <= 1.5 -> 4x %s, 2x %s, samples=1 (the --video setting) %s\n",
              verdict(msaa), verdict(video), verdict(plain));
  return 0;
}
