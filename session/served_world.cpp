#include "session/served_world.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "physics/sim_robot.hpp"
#include "physics/world.hpp"
#include "robot/firmware.hpp"
#include "robot/motor.hpp"

namespace tracklab::session {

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
      : world_(world), robot_(world, p, [&] {
          SimRobotOptions o;  // defaults: tyre friction 1, no rolling friction, the URDF's body
          o.start = start;
          return o;
        }()) {}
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
  BulletWorld(const RobotProfile& p, int n)
      : world_(std::make_unique<World>(world_params(p.physics, {}))) {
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

}  // namespace

std::unique_ptr<arcos::ServedWorld> make_served_world(const RobotProfile& profile, int robots,
                                                      const std::string& physics) {
  if (robots < 1) throw std::invalid_argument("--robots must be at least 1");
  if (physics == "bullet") return std::make_unique<BulletWorld>(profile, robots);
  if (physics == "firmware") return std::make_unique<FirmwareWorld>(profile, robots);
  throw std::invalid_argument("--physics must be bullet or firmware, not '" + physics + "'");
}

}  // namespace tracklab::session
