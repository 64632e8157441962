#include "sim/serve/served_world.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "render/camera.hpp"
#include "render/video.hpp"
#include "sim/core/angle.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/physics/obstacles.hpp"
#include "sim/physics/sim_robot.hpp"
#include "sim/physics/sonar.hpp"
#include "sim/physics/world.hpp"
#include "sim/robot/firmware.hpp"
#include "sim/robot/motor.hpp"
#include "sim/session/scene_shapes.hpp"

namespace tracklab::session {

namespace {

// Bumper planes of the P3-DX in the robot frame (robots/pioneer3dx/pioneer3dx.urdf, from
// shared/docs/pioneer3dx.md: front 210 mm, rear 301 mm from the rotation centre). Each bumper is
// 28 mm deep in front of the chassis box (which ends at +182 / -273 mm): a contact counts when it
// lies beyond the middle of that depth, 14 mm inside the face. That covers Bullet's penetration
// and contact-point placement (a few mm) and never takes a point on the chassis' sides, which
// ends 28 mm short of the face, for a bumper.
constexpr double kFrontBumperFace = 0.210, kRearBumperFace = 0.301, kBumperMargin = 0.014;

// The firmware's numbers as the ARCOS server wants them.
arcos::RobotCaps caps_of(const FirmwareParams& f) {
  arcos::RobotCaps c;
  c.trans_vel_top = f.trans_vel_top;
  c.rot_vel_top = f.rot_vel_top;
  c.trans_vel_max = f.trans_vel_max;
  c.rot_vel_max = f.rot_vel_max;
  c.trans_accel = f.trans_accel;
  c.trans_decel = f.trans_decel;
  c.rot_accel = f.rot_accel;
  c.rot_decel = f.rot_decel;
  c.wheel_separation = f.wheel_separation;
  c.ticks_per_m = f.encoder_ticks_per_rev / (2 * std::numbers::pi * f.wheel_radius_left);
  c.watchdog_timeout = f.watchdog_timeout;
  c.report_period = f.report_period;
  return c;
}

// One Bullet robot (sim/robot.hpp) of a shared World, as the server sees it: the host's commands
// go to its firmware at the world's time.
class BulletRobot : public arcos::ServedRobot {
 public:
  BulletRobot(World& world, const RobotProfile& p, const Pose2& start)
      : world_(world), start_(start), robot_(world, p, [&] {
          SimRobotOptions o;  // defaults: tyre friction 1, no rolling friction, the URDF's body
          o.start = start;
          return o;
        }()) {}
  arcos::RobotCaps caps() const override {
    arcos::RobotCaps c = caps_of(robot_.firmware().params());
    c.sonars = static_cast<int>(sonar_.discs.size());
    c.sonar_max_range = sonar_.max_range;
    c.bumpers = true;
    return c;
  }
  double sonar_range(int disc) override {
    return tracklab::sonar_range(world_, robot_.true_pose(), sonar_, disc);
  }
  arcos::Bumps bumps() const override { return bumps_; }
  // After each world step: which bumper segments the obstacles press (P3-DX: 5 front, 5 rear),
  // and whether the robot touches anything at all (the log's contact column).
  void sense() {
    bumps_ = {};
    const Pose2 p = robot_.true_pose();
    const double c = std::cos(p.theta), s = std::sin(p.theta);
    const auto contacts = obstacle_contacts(world_, robot_.body().multibody());
    touched_ = touched_ || !contacts.empty();
    for (const auto& w : contacts) {
      double dx = w.x() - p.x, dy = w.y() - p.y;
      double bx = c * dx + s * dy, by = -s * dx + c * dy;  // robot frame
      // Five equal sectors per bumper, front segment 0 on the robot's left: bearing from +90 deg
      // clockwise. Rear segment i is opposite front segment i (ARIA), so from -90 deg clockwise:
      // rear segment 0 is the rear right.
      double b = std::atan2(by, bx) * 180 / std::numbers::pi;
      if (bx >= kFrontBumperFace - kBumperMargin) {
        int i = std::clamp(static_cast<int>((90 - b) / 36), 0, 4);
        bumps_.front |= static_cast<std::uint8_t>(1u << i);
      } else if (bx <= -(kRearBumperFace - kBumperMargin)) {
        double from_right = b < 0 ? -90 - b : 270 - b;  // 0 at -90 deg, 180 at +90 deg
        int i = std::clamp(static_cast<int>(from_right / 36), 0, 4);
        bumps_.rear |= static_cast<std::uint8_t>(1u << i);
      }
    }
  }
  void command(const Twist2& cmd) override {
    robot_.firmware().command(world_.time(), cmd);
    last_cmd_ = cmd;
  }
  void keepalive() override { robot_.firmware().keepalive(world_.time()); }
  void enable(bool on) override { robot_.firmware().enable(on); }
  void set_max_speeds(double v, double w) override { robot_.firmware().set_max_speeds(v, w); }
  void set_accelerations(double ta, double td, double ra, double rd) override {
    robot_.firmware().set_accelerations(ta, td, ra, rd);
  }
  void reset_odometry() override { robot_.firmware().reset_odometry(); }
  void estop() override {
    robot_.firmware().emergency_stop();
    last_cmd_ = {};
  }
  void connected() override {
    ever_connected_ = true;
    if (!log_path_.empty() && !log_) {
      log_ = std::make_unique<AtomicFile>(log_path_);
      log_->write(log_csv_header());
      log_->write("\n");
      t0_ = world_.time();
      next_row_ = 0;
      touched_ = false;  // contacts before the connection are not the first row's
      log_step();        // the row at t = 0, the connection
    }
  }
  void log_to(const std::filesystem::path& file) { log_path_ = file; }
  bool ever_connected() const { return ever_connected_; }
  // The robot's shapes where they are now, for the video.
  void draw(render::Robot& r) const {
    r.shapes.clear();
    const auto dir = robot_.profile().urdf.parent_path();
    for (const auto& pv : robot_.body().visuals()) r.shapes.push_back(to_shape(pv, dir));
    const Pose2 p = robot_.true_pose();
    r.pose =
        Eigen::Translation3d(p.x, p.y, 0) * Eigen::AngleAxisd(p.theta, Eigen::Vector3d::UnitZ());
    r.truth_trail.points.emplace_back(p.x, p.y);
    RobotReport rep = report();
    const Pose2 odom = compose(start_, rep.odom);  // the world frame, as the truth
    r.odometry_trail.points.emplace_back(odom.x, odom.y);
    r.status.v_cmd = last_cmd_.v;
    r.status.w_cmd = last_cmd_.w;
    r.status.v = rep.twist.v;
    r.status.w = rep.twist.w;
  }
  // After each world step: a log row each report period once a client has connected.
  void log_step() {
    if (!log_) return;
    const double t = world_.time() - t0_;
    const double period = robot_.firmware().params().report_period;
    if (t + 1e-9 < next_row_ * period) return;
    ++next_row_;
    // The run's row (sim/experiment/tracking_run.hpp): contact during the period since the last
    // row.
    LogRow row = make_log_row(t, start_, report(),
                              LogTruth{robot_.true_pose(), robot_.true_twist(), touched_});
    touched_ = false;
    row.x_ref = row.x;
    row.y_ref = row.y;
    row.v_ref = row.v_cmd = row.v_ctl = last_cmd_.v;
    row.w_ref = row.w_cmd = row.w_ctl = last_cmd_.w;
    log_->write(format_log_row(row));
    log_->write("\n");
  }
  std::string finish_log() {
    if (!log_) return {};
    log_->commit();
    return log_->path().string();
  }
  RobotReport report() const override { return robot_.firmware().report(world_.time()); }
  std::int64_t encoder_left() const override { return robot_.encoders().left; }
  std::int64_t encoder_right() const override { return robot_.encoders().right; }
  std::optional<Pose2> true_pose() const override { return robot_.true_pose(); }
  std::optional<Twist2> true_twist() const override { return robot_.true_twist(); }

 private:
  World& world_;
  Pose2 start_;  // where the robot was placed: its odometry frame in the world
  SimRobot robot_;
  SonarParams sonar_ = pioneer3dx_sonar();
  arcos::Bumps bumps_;
  bool touched_ = false;  // any obstacle contact since the last log row
  Twist2 last_cmd_;
  std::filesystem::path log_path_;
  std::unique_ptr<AtomicFile> log_;
  double t0_ = 0;
  std::int64_t next_row_ = 0;
  bool ever_connected_ = false;
};

// N robots in one Bullet world, 3 m apart along y so they never meet by accident.
class BulletWorld : public arcos::ServedWorld {
 public:
  BulletWorld(const RobotProfile& p, int n, const ServedWorldOptions& o)
      : world_(std::make_unique<World>([&] {
          WorldParams w;
          w.floor.friction = o.floor_friction;
          return world_params(p.physics, w);
        }())) {
    if (!o.obstacles.empty()) field_ = std::make_unique<ObstacleField>(*world_, o.obstacles);
    for (int i = 0; i < n; ++i) {
      Pose2 start = o.start;
      start.y += 3.0 * i;
      robots_.push_back(std::make_unique<BulletRobot>(*world_, p, start));
      if (!o.out.empty()) {
        const auto dir = o.out / ("robot-" + std::to_string(i));
        std::filesystem::create_directories(dir);
        robots_.back()->log_to(dir / "log.csv");
      }
    }
    if (!o.video.empty()) {
      open_video(o);
      video_file_ = o.video.string();
    }
  }
  void open_video(const ServedWorldOptions& o) {
    render::RecorderOptions ro;
    ro.video.file = o.video;
    ro.video.width = o.width, ro.video.height = o.height, ro.video.fps = o.fps;
    try {
      ro.render.camera = render::parse_camera(o.camera);
      render::validate(ro.video);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--video: ") + e.what());
    }
    ro.render.samples = 1;  // as run's videos: smooth lines, no multisampling
    scene_.world = obstacle_shapes(o.obstacles);
    // The top-down camera frames the reference: here the world's bounding box, drawn unseen.
    if (!o.obstacles.empty()) {
      double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
      for (const Obstacle& b : o.obstacles) {
        const double c = std::abs(std::cos(b.yaw)), s = std::abs(std::sin(b.yaw));
        const bool box = b.shape == Obstacle::Shape::Box;
        const double rx = box ? (c * b.length + s * b.width) / 2 : b.radius;
        const double ry = box ? (s * b.length + c * b.width) / 2 : b.radius;
        lo_x = std::min(lo_x, b.x - rx), hi_x = std::max(hi_x, b.x + rx);
        lo_y = std::min(lo_y, b.y - ry), hi_y = std::max(hi_y, b.y + ry);
      }
      scene_.reference.points = {{lo_x, lo_y}, {hi_x, lo_y}, {hi_x, hi_y}, {lo_x, hi_y}};
      scene_.reference.color = {0, 0, 0, 0};
    }
    scene_.show_legend = false;
    for (std::size_t i = 0; i < robots_.size(); ++i) {
      render::Robot r;
      r.name = "robot-" + std::to_string(i);
      r.truth_trail.color = {0.10f, 0.35f, 0.90f, 1};
      r.odometry_trail.color = {0.55f, 0.67f, 0.95f, 1};
      r.odometry_trail.width_px = 2;
      robots_[i]->draw(r);
      r.truth_trail.points.clear();
      r.odometry_trail.points.clear();
      scene_.robots.push_back(std::move(r));
    }
    video_ = std::make_unique<render::Recorder>(ro);
    video_->prepare(scene_);
  }
  void video_step() {
    if (!video_) return;
    if (video_t0_ < 0) {
      for (auto& r : robots_)
        if (r->ever_connected()) video_t0_ = time();
      if (video_t0_ < 0) return;
    }
    const double t = time() - video_t0_;
    if (!video_->due(t)) return;
    scene_.time = t;
    for (std::size_t i = 0; i < robots_.size(); ++i) robots_[i]->draw(scene_.robots[i]);
    video_->submit(t, scene_);
  }
  std::vector<std::string> finish() {
    std::vector<std::string> files;
    if (video_) {
      video_->finish();
      files.push_back(video_file_);
    }
    for (auto& r : robots_)
      if (auto f = r->finish_log(); !f.empty()) files.push_back(f);
    return files;
  }
  std::size_t robot_count() const override { return robots_.size(); }
  arcos::ServedRobot& robot(std::size_t i) override { return *robots_.at(i); }
  double time() const override { return world_->time(); }
  double step_period() const override { return world_->dt(); }
  void advance() override {
    world_->step();
    for (auto& r : robots_) {
      r->sense();
      r->log_step();
    }
    video_step();
  }

 private:
  std::unique_ptr<World> world_;  // declared first: outlives the robots, which unhook from it
  std::unique_ptr<ObstacleField> field_;
  std::vector<std::unique_ptr<BulletRobot>> robots_;
  std::unique_ptr<render::Recorder> video_;
  std::string video_file_;
  render::Scene scene_;
  double video_t0_ = -1;
};

// A fast drive train without Bullet (`--physics firmware`): the profile's real Firmware and Motor
// on each wheel, each wheel carrying half the robot's mass at its rim (no slip, no coupling).
// The firmware sees encoder ticks and returns duties exactly as it would in the physics world.
class FirmwareRobot : public arcos::ServedRobot {
 public:
  static constexpr double kMass = 9.0;  // kg, robots/pioneer3dx/pioneer3dx.urdf total

  explicit FirmwareRobot(const RobotProfile& p, const double* clock)
      : p_(p), fw_(p.firmware), motor_(p.motor), clock_(clock) {}

  arcos::RobotCaps caps() const override { return caps_of(fw_.params()); }
  void command(const Twist2& cmd) override { fw_.command(*clock_, cmd); }
  void keepalive() override { fw_.keepalive(*clock_); }
  void enable(bool on) override { fw_.enable(on); }
  void set_max_speeds(double v, double w) override { fw_.set_max_speeds(v, w); }
  void set_accelerations(double ta, double td, double ra, double rd) override {
    fw_.set_accelerations(ta, td, ra, rd);
  }
  void reset_odometry() override { fw_.reset_odometry(); }
  void estop() override { fw_.emergency_stop(); }
  RobotReport report() const override { return fw_.report(*clock_); }
  std::int64_t encoder_left() const override { return ticks(angle_[0]); }
  std::int64_t encoder_right() const override { return ticks(angle_[1]); }

  double servo_period() const { return fw_.servo_period(); }
  // One servo period ending at t: the firmware's duties, integrated over physics sub-steps.
  void servo(double t, double dt) {
    WheelDuty d = fw_.servo(t, {ticks(angle_[0]), ticks(angle_[1])});
    const double r = p_.firmware.wheel_radius_left;
    const double inertia = kMass / 2 * r * r + motor_.reflected_inertia();
    const int sub = 5;
    for (int k = 0; k < sub; ++k) {
      for (int i = 0; i < 2; ++i) {
        double duty = i == 0 ? d.left : d.right;
        double tq = motor_.torque(duty, omega_[i]).torque - p_.motor.viscous_friction * omega_[i];
        omega_[i] += tq / inertia * dt / sub;
        angle_[i] += omega_[i] * dt / sub;
      }
    }
  }

 private:
  std::int64_t ticks(double angle) const {
    return static_cast<std::int64_t>(
        std::floor(angle / (2 * std::numbers::pi) * p_.firmware.encoder_ticks_per_rev));
  }
  RobotProfile p_;
  Firmware fw_;
  Motor motor_;
  const double* clock_;
  double omega_[2] = {0, 0}, angle_[2] = {0, 0};  // rad/s, rad of each wheel
};

class FirmwareWorld : public arcos::ServedWorld {
 public:
  FirmwareWorld(const RobotProfile& p, int n) {
    for (int i = 0; i < n; ++i) robots_.push_back(std::make_unique<FirmwareRobot>(p, &t_));
    dt_ = robots_.front()->servo_period();
  }
  std::size_t robot_count() const override { return robots_.size(); }
  arcos::ServedRobot& robot(std::size_t i) override { return *robots_.at(i); }
  double time() const override { return t_; }
  double step_period() const override { return dt_; }
  void advance() override {
    double t = t_ + dt_;
    for (auto& r : robots_) r->servo(t, dt_);
    t_ = t;
  }

 private:
  std::vector<std::unique_ptr<FirmwareRobot>> robots_;
  double t_ = 0, dt_ = 0.005;
};

}  // namespace

std::unique_ptr<arcos::ServedWorld> make_served_world(const RobotProfile& profile, int robots,
                                                      const std::string& physics,
                                                      const ServedWorldOptions& options) {
  if (robots < 1) throw std::invalid_argument("--robots must be at least 1");
  if (physics == "bullet") return std::make_unique<BulletWorld>(profile, robots, options);
  if (!options.obstacles.empty())
    throw std::invalid_argument("--physics firmware has no world for the obstacles: use bullet");
  if (!options.out.empty() || !options.video.empty())
    throw std::invalid_argument(
        "--out and --video need the ground truth, which --physics "
        "firmware lacks: use bullet");
  if (physics == "firmware") return std::make_unique<FirmwareWorld>(profile, robots);
  throw std::invalid_argument("--physics must be bullet or firmware, not '" + physics + "'");
}

std::vector<std::string> finish_served_world(arcos::ServedWorld& world) {
  if (auto* b = dynamic_cast<BulletWorld*>(&world)) return b->finish();
  return {};
}

}  // namespace tracklab::session
