// `tracklab serve`: the simulated Pioneer behind the ARCOS protocol on TCP (MobileSim's port
// convention), so ARIA, RosAria, p2os or `tracklab run --backend arcos` drive it unchanged.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "hardware/arcos/server.hpp"
#include "hardware/arcos/transport.hpp"
#include "sim/firmware.hpp"
#include "sim/motor.hpp"
#include "sim/profile.hpp"
#include "sim/robot.hpp"
#include "sim/world.hpp"

namespace tracklab::app {

namespace {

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
      : world_(world), robot_(world, p, SimRobotOptions{start, 1.0, 0.0, {}}) {}
  arcos::RobotCaps caps() const override { return caps_of(robot_.firmware().params()); }
  void command(const Twist2& cmd) override { robot_.firmware().command(world_.time(), cmd); }
  void keepalive() override { robot_.firmware().keepalive(world_.time()); }
  void enable(bool on) override { robot_.firmware().enable(on); }
  void set_max_speeds(double v, double w) override { robot_.firmware().set_max_speeds(v, w); }
  void set_accelerations(double ta, double td, double ra, double rd) override {
    robot_.firmware().set_accelerations(ta, td, ra, rd);
  }
  void reset_odometry() override { robot_.firmware().reset_odometry(); }
  void estop() override {
    robot_.firmware().command(world_.time(), {0, 0});
    robot_.firmware().enable(false);
  }
  RobotReport report() const override { return robot_.firmware().report(world_.time()); }
  std::int64_t encoder_left() const override { return robot_.encoders().left; }
  std::int64_t encoder_right() const override { return robot_.encoders().right; }
  Pose2 true_pose() const { return robot_.true_pose(); }

 private:
  World& world_;
  SimRobot robot_;
};

// N robots in one Bullet world, 3 m apart along y so they never meet by accident.
class BulletWorld : public arcos::ServedWorld {
 public:
  BulletWorld(const RobotProfile& p, int n) : world_(std::make_unique<World>(WorldParams{})) {
    for (int i = 0; i < n; ++i)
      robots_.push_back(std::make_unique<BulletRobot>(*world_, p, Pose2{0, 3.0 * i, 0}));
  }
  std::size_t robot_count() const override { return robots_.size(); }
  arcos::ServedRobot& robot(std::size_t i) override { return *robots_.at(i); }
  double time() const override { return world_->time(); }
  double step_period() const override { return world_->dt(); }
  void advance() override { world_->step(); }

 private:
  std::unique_ptr<World> world_;  // declared first: outlives the robots, which unhook from it
  std::vector<std::unique_ptr<BulletRobot>> robots_;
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
  void estop() override {
    fw_.command(*clock_, {0, 0});
    fw_.enable(false);
  }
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

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

}  // namespace

// The served world for a profile: exposed for the end-to-end tests (tests/hardware/arcos_sim_*).
std::unique_ptr<arcos::ServedWorld> make_served_world(const RobotProfile& profile, int robots,
                                                      const std::string& physics) {
  if (robots < 1) throw std::invalid_argument("--robots must be at least 1");
  if (physics == "bullet") return std::make_unique<BulletWorld>(profile, robots);
  if (physics == "firmware") return std::make_unique<FirmwareWorld>(profile, robots);
  throw std::invalid_argument("--physics must be bullet or firmware, not '" + physics + "'");
}

void add_serve_command(CLI::App& app) {
  struct Opts {
    std::string listen = "127.0.0.1:8101";
    int robots = 1;
    double speed = 1.0;
    std::string profile = std::string(TRACKLAB_SOURCE_DIR) + "/robots/pioneer3dx/profile.yaml";
    std::string name = "tracklab";
    double duration = 0;
    std::string physics = "bullet";
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub =
      app.add_subcommand("serve", "Serve the simulated robot(s) over the ARCOS protocol (TCP)");
  sub->add_option("--listen", o->listen, "ADDR:PORT of the first robot; more on the next ports")
      ->capture_default_str();
  sub->add_option("--robots", o->robots, "Number of robots, on consecutive ports")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  sub->add_option("--speed", o->speed, "Simulated seconds per wall-clock second")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--profile", o->profile, "Robot profile (YAML)")->check(CLI::ExistingFile);
  sub->add_option("--physics", o->physics,
                  "bullet: the full simulation; firmware: firmware and motors only, no physics")
      ->check(CLI::IsMember({"bullet", "firmware"}))
      ->capture_default_str();
  sub->add_option("--name", o->name, "Robot name in the SYNC2 reply")->capture_default_str();
  sub->add_option("--duration", o->duration,
                  "Stop after this many wall-clock seconds (0: run until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  sub->callback([o] {
    auto [host, port] = arcos::parse_host_port(o->listen, 8101);
    if (port + o->robots - 1 > 65535)
      throw std::invalid_argument("--listen port + --robots exceeds 65535");
    RobotProfile profile = load_profile(o->profile);
    auto world = make_served_world(profile, o->robots, o->physics);
    arcos::ServerOptions so;
    so.speed = o->speed;
    so.identity.name = o->name;
    arcos::Server server(*world, so);
    for (int i = 0; i < o->robots; ++i) server.listen_tcp(i, host, port == 0 ? 0 : port + i);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::fprintf(stderr, "serve: %d robot(s), speed %gx, profile %s; Ctrl-C stops\n", o->robots,
                 o->speed, o->profile.c_str());
    if (o->duration > 0) {
      // jthread: joined even when run() throws, so an error is reported, not std::terminate.
      std::jthread timer([d = o->duration] {
        auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(d);
        while (!g_stop && std::chrono::steady_clock::now() < end)
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        g_stop = true;
      });
      try {
        server.run(g_stop);
      } catch (...) {
        g_stop = true;
        throw;
      }
    } else {
      server.run(g_stop);
    }
    // ~Server commands every connected robot to stop.
    std::fprintf(stderr, "serve: stopped\n");
  });
}

}  // namespace tracklab::app
