// A hand-calculable robot for the server tests: (v, w) set-points reached at constant
// acceleration, exact unicycle odometry, the 2 s watchdog. Not the simulator: the expected values
// in the tests follow from these few lines by hand.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <vector>

#include "sim/hardware/arcos/served_robot.hpp"

namespace tracklab::arcos::testing {

class RampRobot : public ServedRobot, public ServedWorld {
 public:
  static constexpr double kDt = 0.01;           // s per step
  static constexpr double kTicksPerM = 128000;  // caps().ticks_per_m
  static constexpr double kHalfTrack = 0.165;   // m, half caps().wheel_separation

  RobotCaps caps() const override {
    RobotCaps c;
    c.trans_vel_top = 1.2;
    c.rot_vel_top = 5.0;
    c.trans_vel_max = 1.0;
    c.rot_vel_max = 1.7;
    c.trans_accel = c.trans_decel = 0.3;
    c.rot_accel = c.rot_decel = 1.0;
    c.wheel_separation = 0.33;
    c.ticks_per_m = kTicksPerM;
    return c;
  }
  void command(const Twist2& c) override {
    std::lock_guard l(m_);
    target_ = {std::clamp(c.v, -v_max_, v_max_), std::clamp(c.w, -w_max_, w_max_)};
    last_command_ = t_;
    ++commands_;
  }
  void keepalive() override {
    std::lock_guard l(m_);
    last_command_ = t_;
  }
  void enable(bool on) override {
    std::lock_guard l(m_);
    enabled_ = on;
  }
  void set_max_speeds(double v, double w) override {
    std::lock_guard l(m_);
    v_max_ = v;
    w_max_ = w;
  }
  void set_accelerations(double ta, double td, double, double) override {
    std::lock_guard l(m_);
    accel_ = ta;
    decel_ = td;
  }
  void reset_odometry() override {
    std::lock_guard l(m_);
    pose_ = {};
  }
  void estop() override {
    std::lock_guard l(m_);
    target_ = {};
    speed_ = {};
    enabled_ = false;
  }
  // Wheel rim travel in ticks (ticks_per_m of caps()), integrated from the speeds; SETO leaves
  // them alone, as a real robot's encoders.
  std::int64_t encoder_left() const override {
    std::lock_guard l(m_);
    return std::llround(wheel_l_ * kTicksPerM);
  }
  std::int64_t encoder_right() const override {
    std::lock_guard l(m_);
    return std::llround(wheel_r_ * kTicksPerM);
  }
  RobotReport report() const override {
    std::lock_guard l(m_);
    RobotReport r;
    r.t = t_;
    r.odom = pose_;
    r.twist = speed_;
    r.v_left = speed_.v - speed_.w * 0.165;
    r.v_right = speed_.v + speed_.w * 0.165;
    r.battery = 12.6;
    r.motors_enabled = enabled_;
    return r;
  }

  std::size_t robot_count() const override { return 1; }
  ServedRobot& robot(std::size_t) override { return *this; }
  double time() const override {
    std::lock_guard l(m_);
    return t_;
  }
  double step_period() const override { return kDt; }
  void advance() override {
    std::lock_guard l(m_);
    Twist2 want = enabled_ && t_ - last_command_ < 2.0 ? target_ : Twist2{};
    auto ramp = [&](double cur, double goal, double up, double down) {
      double rate = std::abs(goal) > std::abs(cur) ? up : down;
      return cur + std::clamp(goal - cur, -rate * kDt, rate * kDt);
    };
    speed_.v = ramp(speed_.v, want.v, accel_, decel_);
    speed_.w = ramp(speed_.w, want.w, 1.0, 1.0);
    pose_.x += speed_.v * std::cos(pose_.theta) * kDt;
    pose_.y += speed_.v * std::sin(pose_.theta) * kDt;
    pose_.theta = std::remainder(pose_.theta + speed_.w * kDt, 2 * M_PI);
    wheel_l_ += (speed_.v - speed_.w * kHalfTrack) * kDt;
    wheel_r_ += (speed_.v + speed_.w * kHalfTrack) * kDt;
    t_ += kDt;
  }

  Twist2 speed() const {
    std::lock_guard l(m_);
    return speed_;
  }
  Pose2 pose() const {
    std::lock_guard l(m_);
    return pose_;
  }
  int commands() const {
    std::lock_guard l(m_);
    return commands_;
  }
  Twist2 target() const {
    std::lock_guard l(m_);
    return target_;
  }
  bool enabled() const {
    std::lock_guard l(m_);
    return enabled_;
  }
  double v_max() const {
    std::lock_guard l(m_);
    return v_max_;
  }

 private:
  mutable std::mutex m_;
  double t_ = 0;
  Twist2 target_, speed_;
  Pose2 pose_;
  bool enabled_ = false;
  double last_command_ = 0;
  double wheel_l_ = 0, wheel_r_ = 0;  // m of rim travel
  double v_max_ = 1.0, w_max_ = 1.7, accel_ = 0.3, decel_ = 0.3;
  int commands_ = 0;
};

// N RampRobots stepped together: a world where one client's robot can be watched while another
// client misbehaves on its neighbour.
class RampWorld : public ServedWorld {
 public:
  explicit RampWorld(int n) {
    for (int i = 0; i < n; ++i) robots_.push_back(std::make_unique<RampRobot>());
  }
  std::size_t robot_count() const override { return robots_.size(); }
  ServedRobot& robot(std::size_t i) override { return *robots_.at(i); }
  RampRobot& ramp(std::size_t i) { return *robots_.at(i); }
  double time() const override { return robots_.front()->time(); }
  double step_period() const override { return RampRobot::kDt; }
  void advance() override {
    for (auto& r : robots_) r->advance();
  }

 private:
  std::vector<std::unique_ptr<RampRobot>> robots_;
};

}  // namespace tracklab::arcos::testing
