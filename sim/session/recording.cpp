#include "sim/session/recording.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <set>
#include <stdexcept>

#include "render/camera.hpp"
#include "render/plots.hpp"
#include "render/renderer.hpp"
#include "render/video.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/session/run_session.hpp"
#include "sim/session/scene_shapes.hpp"

namespace tracklab::session {

namespace fs = std::filesystem;

namespace {

constexpr double kMarkerHeight = 0.30;  // m, above the Pioneer's top plate (~0.24 m)

struct Snapshot {
  double t;
  fs::path file;
  bool done = false;
};

// Colours told apart in a legend, one per robot.
const render::Rgba kPalette[] = {{0.10f, 0.35f, 0.90f, 1},
                                 {0.05f, 0.60f, 0.20f, 1},
                                 {0.85f, 0.45f, 0.00f, 1},
                                 {0.55f, 0.15f, 0.75f, 1},
                                 {0.00f, 0.60f, 0.65f, 1}};

std::pair<int, int> parse_resolution(const std::string& text) {
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w <= 0 || h <= 0)
    throw std::runtime_error("--resolution: expected WxH with positive integers, got '" + text +
                             "'");
  return {w, h};
}

Snapshot parse_snapshot(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos || colon + 1 >= text.size())
    throw std::runtime_error("--snapshot: expected T:FILE.png or T:FILE.jpg, got '" + text + "'");
  std::size_t used = 0;
  double t = -1;
  try {
    t = std::stod(text.substr(0, colon), &used);
  } catch (const std::exception&) {
  }
  if (used != colon || !std::isfinite(t) || t < 0)
    throw std::runtime_error("--snapshot: '" + text.substr(0, colon) +
                             "' is not a time in seconds >= 0");
  return {t, fs::path(text.substr(colon + 1))};
}

}  // namespace

render::Shape to_shape(const UrdfMultiBody::PlacedVisual& pv, const fs::path& urdf_dir) {
  render::Shape s;
  const Geometry& g = pv.visual->geometry;
  switch (g.type) {
    case Geometry::Type::Box:
      s.kind = render::Shape::Kind::box;
      break;
    case Geometry::Type::Cylinder:
      s.kind = render::Shape::Kind::cylinder;
      break;
    case Geometry::Type::Sphere:
      s.kind = render::Shape::Kind::sphere;
      break;
    case Geometry::Type::Mesh:
      s.kind = render::Shape::Kind::mesh;
      s.mesh = fs::path(g.mesh).is_absolute() ? g.mesh : (urdf_dir / g.mesh).string();
      break;
  }
  s.size = g.size;
  s.color = pv.visual->rgba.cast<float>();
  s.pose = pv.pose;
  return s;
}

// The world's obstacles as the renderer's shapes, standing on the floor.
std::vector<render::Shape> obstacle_shapes(const std::vector<Obstacle>& obstacles) {
  std::vector<render::Shape> out;
  out.reserve(obstacles.size());
  for (const Obstacle& o : obstacles) {
    render::Shape s;
    const bool box = o.shape == Obstacle::Shape::Box;
    s.kind = box ? render::Shape::Kind::box : render::Shape::Kind::cylinder;
    s.size = box ? Eigen::Vector3d(o.length, o.width, o.height)
                 : Eigen::Vector3d(o.radius, o.radius, o.height);
    s.color = {0.55f, 0.5f, 0.45f, 1.0f};  // brick-grey: apart from the robot's colours
    s.pose = Eigen::Translation3d(o.x, o.y, o.height / 2) *
             Eigen::AngleAxisd(o.yaw, Eigen::Vector3d::UnitZ());
    out.push_back(s);
  }
  return out;
}

struct Recording::Impl {
  RecordingOptions options;
  std::vector<PreparedRun*> runs;
  std::vector<SimBackend*> sims;
  int width = 0, height = 0;
  render::CameraSpec camera;
  std::unique_ptr<render::Recorder> recorder;
  std::unique_ptr<render::Renderer> snapshot_renderer;
  std::vector<Snapshot> snapshots;
  render::Scene scene;
  std::int64_t origin = 0;  // physics step at the run's t = 0 (a backend may settle before it)
  std::vector<std::string> files;
  std::vector<std::string> figure_errors;  // figures drawn but not written
  bool finished = false;

  void update_robot(std::size_t i) {
    render::Robot& r = scene.robots[i];
    const fs::path dir = runs[i]->scenario.robot.urdf.parent_path();
    r.shapes.clear();
    for (const auto& pv : sims[i]->visuals()) r.shapes.push_back(to_shape(pv, dir));
    const Pose2 p = sims[i]->pose();
    r.pose =
        Eigen::Translation3d(p.x, p.y, 0) * Eigen::AngleAxisd(p.theta, Eigen::Vector3d::UnitZ());
    if (sims.size() > 1) {
      // Identical robots race: a disc in the legend colour on each top plate tells them apart.
      render::Shape disc;
      disc.kind = render::Shape::Kind::cylinder;
      disc.size = {0.12, 0.12, 0.01};
      disc.color = r.color;
      disc.pose = r.pose * Eigen::Translation3d(0, 0, kMarkerHeight + 0.005 * i);  // no z-fight
      r.shapes.push_back(disc);
    }
  }

  void capture(double t) {
    scene.time = t;
    if (recorder && recorder->due(t)) {
      for (std::size_t i = 0; i < sims.size(); ++i) update_robot(i);
      recorder->submit(t, scene);
    }
    for (Snapshot& s : snapshots) {
      if (s.done || t + 1e-9 < s.t) continue;
      for (std::size_t i = 0; i < sims.size(); ++i) update_robot(i);
      render::write_image(snapshot_renderer->render(scene), s.file);  // PNG or JPEG by name
      files.push_back(s.file.string());
      s.done = true;
    }
  }
};

Recording::Recording(const RecordingOptions& options, std::vector<PreparedRun*> runs)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  m.runs = runs;
  const bool wants_frames = !options.video.empty() || !options.snapshots.empty();
  if (!wants_frames) return;

  try {
    m.camera = render::parse_camera(options.camera);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("--camera: ") + e.what());
  }
  std::tie(m.width, m.height) = parse_resolution(options.resolution);
  for (PreparedRun* r : runs) {
    auto* sim = dynamic_cast<SimBackend*>(r->backend.get());
    if (!sim)
      throw std::runtime_error("--video/--snapshot: recording needs the simulated backend (" +
                               r->backend->name() + " has no scene to draw)");
    m.sims.push_back(sim);
  }

  // The scene: the reference over the run, one robot per run with its trails and colour.
  const PreparedRun& first = *runs.front();
  const double T = first.config.T;
  // The run's last period is at round(duration / T) * T: a later snapshot would never be taken.
  const double duration = std::llround(first.config.duration / T) * T;
  for (double t = 0; t <= duration + 1e-9; t += T / 4)
    m.scene.reference.points.push_back(first.reference->position(t));
  // One scene holds every run's robot: their worlds must be the same, or the picture would show
  // robots passing through walls that only the first run had.
  for (std::size_t i = 1; i < m.sims.size(); ++i)
    if (m.sims[i]->obstacles() != m.sims.front()->obstacles())
      throw std::runtime_error("--video/--snapshot: the runs' worlds differ (scenario " +
                               std::to_string(i + 1) +
                               "'s obstacles are not the first's): one video shows one world");
  m.scene.world = obstacle_shapes(m.sims.front()->obstacles());  // drawn by every camera
  for (std::size_t i = 0; i < runs.size(); ++i) {
    render::Robot r;
    r.name = runs[i]->scenario.controller.name;
    r.color = kPalette[i % std::size(kPalette)];
    r.truth_trail.color = r.color;
    r.odometry_trail.color = {r.color.x() * 0.5f + 0.5f, r.color.y() * 0.5f + 0.5f,
                              r.color.z() * 0.5f + 0.5f, 1};
    r.odometry_trail.width_px = 2;
    m.scene.robots.push_back(std::move(r));
  }
  m.scene.show_legend = runs.size() > 1;
  m.origin = m.sims.front()->world().steps();
  for (std::size_t i = 0; i < runs.size(); ++i) m.update_robot(i);

  for (const std::string& s : options.snapshots) {
    Snapshot snap = parse_snapshot(s);
    if (snap.t > duration + 1e-9)
      throw std::runtime_error("--snapshot: t = " + s.substr(0, s.find(':')) +
                               " s is after the run's end (" + std::to_string(duration) + " s)");
    try {
      render::image_format_for(snap.file);  // .png or .jpg, refused before the run otherwise
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("--snapshot ") + s + ": " + e.what());
    }
    render::check_writable(snap.file);
    m.snapshots.push_back(snap);
  }
  if (!m.snapshots.empty()) {
    render::RenderOptions ro;
    ro.width = m.width, ro.height = m.height, ro.camera = m.camera;
    m.snapshot_renderer = std::make_unique<render::Renderer>(ro);
    m.snapshot_renderer->prepare(m.scene);
  }
  if (!options.video.empty()) {
    render::RecorderOptions ro;
    ro.video.file = options.video;
    ro.video.width = m.width, ro.video.height = m.height, ro.video.fps = options.fps;
    ro.render.camera = m.camera;
    // Video frames without multisampling: lines, trails, grid and text stay anti-aliased (blended
    // smooth lines); llvmpipe's multisampling costs the same at 2x as at 4x, 2.2x the ffmpeg
    // encode alone against 0.9x without (bench/render). Snapshots keep the renderer's 4x.
    ro.render.samples = 1;
    try {
      render::validate(ro.video);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("--video: ") + e.what());
    }
    m.recorder = std::make_unique<render::Recorder>(ro);
    m.recorder->prepare(m.scene);
  }
  m.capture(0);
}

Recording::~Recording() {
  try {
    finish();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tracklab: finishing the video: %s\n", e.what());
  }
}

bool Recording::captures() const {
  return !impl_->sims.empty();
}

void Recording::on_row(std::size_t i, const LogRow& row) {
  Impl& m = *impl_;
  if (m.sims.empty()) return;
  render::Robot& r = m.scene.robots[i];
  // One trail point per control period, whether or not a frame falls in it.
  r.odometry_trail.points.emplace_back(row.x, row.y);
  if (!std::isnan(row.x_true)) r.truth_trail.points.emplace_back(row.x_true, row.y_true);
  r.status.v_cmd = row.v_cmd, r.status.w_cmd = row.w_cmd;
  r.status.v = row.v, r.status.w = row.w;
  const double ex = row.x_ref - (std::isnan(row.x_true) ? row.x : row.x_true);
  const double ey = row.y_ref - (std::isnan(row.y_true) ? row.y : row.y_true);
  r.status.position_error = std::hypot(ex, ey);
}

void Recording::advance(double period) {
  Impl& m = *impl_;
  // Every simulation steps the same integer number of physics steps per period; frames fall on
  // the physics step nearest their time.
  const double dt = m.sims.front()->world().dt();
  const std::int64_t start = m.sims.front()->world().steps() - m.origin;
  const std::int64_t end = start + m.sims.front()->world().steps_for(period);
  std::int64_t at = start;
  const double frame = 1.0 / std::max(1, m.options.fps);
  std::int64_t k = static_cast<std::int64_t>(std::floor(start * dt / frame)) + 1;
  while (at < end) {
    std::int64_t next = std::min<std::int64_t>(end, std::llround(k * frame / dt));
    if (next <= at) {
      ++k;
      continue;
    }
    for (SimBackend* s : m.sims) s->advance((next - at) * dt);
    at = next;
    m.capture(at * dt);
    ++k;
  }
}

void Recording::finish() {
  Impl& m = *impl_;
  if (m.finished) return;
  m.finished = true;
  for (const Snapshot& s : m.snapshots)
    if (!s.done)
      std::fprintf(stderr, "tracklab: snapshot %s at t = %g s not taken: the run ended before\n",
                   s.file.c_str(), s.t);
  if (m.recorder) {
    m.recorder->finish();
    m.files.push_back(m.options.video);
  }
}

void Recording::plot(const std::vector<fs::path>& run_dirs, const fs::path& compare_dir) {
  // A figure left by an earlier run into the same folder would pass for this run's (a rerun with
  // --no-plots, a run that failed before its first row, a comparison of one): remove the ones
  // render::write_figures writes before drawing any.
  // Figures are a by-product: one that cannot be removed or drawn (a run that failed before its
  // first row) is reported and must not hide how the run itself ended.
  std::vector<fs::path> dirs = run_dirs;
  if (!compare_dir.empty()) dirs.push_back(compare_dir);
  for (const fs::path& dir : dirs) try {
      remove_figures(dir);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "tracklab: %s\n", e.what());
    }
  if (!impl_->options.plots) return;
  auto draw = [&](const std::vector<render::RunLog>& logs, const fs::path& dir) {
    try {
      std::string manifest;
      for (const auto& f : render::write_figures(logs, dir)) {
        impl_->files.push_back(f.string());
        manifest += f.filename().string() + "\n";
      }
      write_file_atomically(dir / kFigureManifest, manifest);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "tracklab: figures in %s not drawn: %s\n", dir.c_str(), e.what());
      impl_->figure_errors.push_back(e.what());
    }
  };
  std::vector<render::RunLog> logs;
  for (const fs::path& dir : run_dirs) {
    try {
      render::RunLog log = render::read_log_csv(dir / "log.csv");
      log.label = render::run_label(dir);
      draw({log}, dir);
      logs.push_back(std::move(log));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "tracklab: figures of %s not drawn: %s\n", dir.c_str(), e.what());
    }
  }
  if (!compare_dir.empty() && logs.size() > 1) draw(logs, compare_dir);
}

void remove_figures(const fs::path& dir) {
  std::ifstream in(dir / kFigureManifest);
  if (!in) return;  // no figures of tracklab's here
  std::set<std::string> ours;
  for (const char* stem : {"xy", "speeds", "errors"})
    for (const char* ext : {".png", ".svg"}) ours.insert(std::string(stem) + ext);
  for (std::string name; std::getline(in, name);) {
    if (!ours.count(name)) continue;  // a manifest names only what plot draws
    std::error_code ec;
    fs::remove(dir / name, ec);
    if (ec)
      throw std::runtime_error((dir / name).string() +
                               ": cannot remove the earlier run's figure: " + ec.message());
  }
  std::error_code ec;
  fs::remove(dir / kFigureManifest, ec);
}

std::vector<std::string> Recording::files() const {
  return impl_->files;
}

std::vector<std::string> Recording::figure_errors() const {
  return impl_->figure_errors;
}

}  // namespace tracklab::session
