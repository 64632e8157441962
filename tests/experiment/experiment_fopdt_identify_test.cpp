// identify() on two robots behind the Backend interface: one whose channels are exact FOPDT
// systems (so the answer is known), and the real Firmware driving ideal first-order wheels.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include <yaml-cpp/yaml.h>

#include "sim/experiment/identify.hpp"
#include "sim/robot/firmware.hpp"
#include "tests/support/files.hpp"
#include "tests/support/wheel_plant.hpp"

using namespace tracklab;
namespace fs = std::filesystem;

namespace {

// Each channel: the command reaches a first-order lag after a dead time; stepped exactly on a
// 1 ms integer clock. read() reports the present outputs.
class FopdtBackend : public Backend {
 public:
  FopdtBackend(FopdtModel v, FopdtModel w) : v_(v), w_(w) {}
  std::string name() const override { return "fopdt"; }
  RobotLimits limits() const override { return {2.0, 4.0}; }
  double step_period() const override { return kH; }
  std::string step_name() const override { return "clock ticks"; }
  RobotReport read() override {
    RobotReport r;
    r.t = now();
    r.twist = {yv_, yw_};
    return r;
  }
  void write(const Twist2& c) override {
    qv_.push_back({tick_ + std::llround(v_.t0 / kH), c.v});
    qw_.push_back({tick_ + std::llround(w_.t0 / kH), c.w});
  }
  void advance(double period) override {
    for (std::int64_t n = std::llround(period / kH); n > 0; --n) {
      ++tick_;
      step(qv_, uv_, yv_, v_);
      step(qw_, uw_, yw_, w_);
    }
  }
  void stop() noexcept override {}

 private:
  static constexpr double kH = 0.001;
  struct Pending {
    std::int64_t tick;
    double u;
  };
  double now() const { return static_cast<double>(tick_) * kH; }
  // Exact over one step of constant input; the input switches on the tick boundary, so the
  // sampled response is exactly y0 + k du (1 - e^(-(t - ts - t0)/tau)).
  void step(std::deque<Pending>& q, double& u, double& y, const FopdtModel& m) {
    y = m.k * u + (y - m.k * u) * std::exp(-kH / m.tau);
    while (!q.empty() && q.front().tick <= tick_) {
      u = q.front().u;
      q.pop_front();
    }
  }
  FopdtModel v_, w_;
  std::deque<Pending> qv_, qw_;
  double uv_ = 0, uw_ = 0, yv_ = 0, yw_ = 0;
  std::int64_t tick_ = 0;
};

// The real firmware on two ideal first-order wheels, w' = (K duty - w) / tau_m.
class WheelRigBackend : public Backend {
 public:
  explicit WheelRigBackend(const FirmwareParams& p) : fw_(p), p_(p) {}
  std::string name() const override { return "wheel-rig"; }
  RobotLimits limits() const override { return {p_.trans_vel_max, p_.rot_vel_max}; }
  double step_period() const override { return fw_.servo_period(); }
  std::string step_name() const override { return "servo periods"; }
  RobotReport read() override { return fw_.report(now()); }
  void write(const Twist2& c) override { fw_.command(now(), c); }
  void advance(double period) override {
    for (std::int64_t n = std::llround(period / fw_.servo_period()); n > 0; --n) {
      double h = fw_.servo_period();
      wl_.step(duty_.left, h);
      wr_.step(duty_.right, h);
      ++k_;
      duty_ = fw_.servo(now(),
                        {wl_.ticks(p_.encoder_ticks_per_rev), wr_.ticks(p_.encoder_ticks_per_rev)});
    }
  }
  void stop() noexcept override { fw_.enable(false); }

 private:
  double now() const { return static_cast<double>(k_) * fw_.servo_period(); }
  Firmware fw_;
  FirmwareParams p_;
  test::WheelPlant wl_, wr_;
  WheelDuty duty_;
  std::int64_t k_ = 0;
};

using tracklab::test::slurp;

fs::path scratch(const std::string& name) {
  fs::path dir = fs::path(TRACKLAB_BINARY_DIR) / "test-scratch" / "sim_fopdt_identify";
  fs::create_directories(dir);
  return dir / name;
}

}  // namespace

TEST(Identify, RecoversExactFopdtChannels) {
  // The paper's models; dead times are whole milliseconds so the backend realises them exactly.
  FopdtBackend robot({1.0, 0.5, 0.22}, {0.9, 0.15, 0.32});
  IdentifyResult r = identify(robot);
  // Exact FOPDT responses sampled at 100 ms: the fit's optimum is the truth (solver tolerance).
  EXPECT_NEAR(r.linear.fit.model.k, 1.0, 1e-6);
  EXPECT_NEAR(r.linear.fit.model.tau, 0.5, 1e-6);
  EXPECT_NEAR(r.linear.fit.model.t0, 0.22, 1e-6);
  EXPECT_NEAR(r.angular.fit.model.k, 0.9, 1e-6);
  EXPECT_NEAR(r.angular.fit.model.tau, 0.15, 1e-6);
  EXPECT_NEAR(r.angular.fit.model.t0, 0.32, 1e-6);
  // 2 s settle + 4 s record at 100 ms: 20 + 40 cycles and the closing report.
  EXPECT_EQ(r.linear.t.size(), 61u);
  EXPECT_DOUBLE_EQ(r.linear.step.step_time, 2.0);
  EXPECT_DOUBLE_EQ(r.linear.step.step_size, 0.3);
  EXPECT_DOUBLE_EQ(r.angular.step.step_size, 0.5);
  EXPECT_EQ(r.linear.command.front(), 0.0);
  EXPECT_EQ(r.linear.command.back(), 0.3);
}

TEST(Identify, FirmwareOnIdealWheelsGivesRampShapedModels) {
  FirmwareParams p =
      load_profile(fs::path(TRACKLAB_SOURCE_DIR) / "robots/pioneer3dx/profile.yaml").firmware;
  WheelRigBackend robot(p);
  IdentifyResult r = identify(robot);
  // Steady state: the PI loop has no steady error and the report rounds to 1 mm/s, 0.3 % of
  // 0.3 m/s (and 0.009 rad/s, 2 % of 0.5 rad/s, for w); the tail mean is within those.
  EXPECT_NEAR(r.linear.fit.two_point.k, 1.0, 0.005);
  EXPECT_NEAR(r.angular.fit.two_point.k, 1.0, 0.02);
  // A 1 s ramp (0.3 m/s at 0.3 m/s^2) is the response's main shape. By the two-point rule a
  // ramp of length T delayed by d reads tau = 0.5235 T, t0 = d + 0.1085 T; here d = latency
  // (0.05 s) + half the 0.1 s report window (0.05 s) + the loop's ~0.02 s lag = 0.12 s.
  EXPECT_NEAR(r.linear.fit.two_point.tau, 0.5235, 0.05);
  EXPECT_NEAR(r.linear.fit.two_point.t0, 0.12 + 0.1085, 0.05);
  // Angular: T = 0.5 / 1.745 = 0.2865 s, d = 0.23 + 0.05 + 0.02 s.
  EXPECT_NEAR(r.angular.fit.two_point.tau, 0.5235 * 0.2865, 0.05);
  EXPECT_NEAR(r.angular.fit.two_point.t0, 0.30 + 0.1085 * 0.2865, 0.05);
  // Half a 100 ms sample is the tolerance above: the crossings are interpolated between reports.
  // Least squares must fit the record better than its two-point start does.
  for (const StepRecord* c : {&r.linear, &r.angular}) {
    double ss = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < c->t.size(); ++i) {
      if (c->t[i] <= c->step.step_time) continue;
      double e = c->response[i] - fopdt_step_value(c->fit.two_point, c->step, c->t[i]);
      ss += e * e;
      ++n;
    }
    EXPECT_LT(c->fit.rms_residual, std::sqrt(ss / static_cast<double>(n))) << c->channel;
  }
}

TEST(Identify, WritesModelsYamlAndStepsCsv) {
  FopdtBackend robot({1.0, 0.5, 0.22}, {1.0, 0.15, 0.32});
  IdentifyOptions o;
  o.method = FitMethod::least_squares;  // exact on an exact FOPDT, so the file can be checked
  IdentifyResult r = identify(robot, o);
  fs::path yaml = scratch("models.yaml"), csv = scratch("models-steps.csv");
  write_models_yaml(yaml, r);
  write_steps_csv(csv, r);
  EXPECT_FALSE(fs::exists(yaml.string() + ".tmp"));
  YAML::Node n = YAML::LoadFile(yaml.string());
  EXPECT_EQ(n.size(), 2u);  // exactly linear and angular
  EXPECT_NEAR(n["linear"]["k"].as<double>(), 1.0, 1e-5);
  EXPECT_NEAR(n["linear"]["tau"].as<double>(), 0.5, 1e-5);
  EXPECT_NEAR(n["linear"]["t0"].as<double>(), 0.22, 1e-5);
  EXPECT_NEAR(n["angular"]["tau"].as<double>(), 0.15, 1e-5);
  EXPECT_NEAR(n["angular"]["t0"].as<double>(), 0.32, 1e-5);
  std::string text = slurp(csv);
  EXPECT_EQ(text.rfind("channel,t,t_from_step,command,response\n", 0), 0u);
  std::size_t lines = 0, linear = 0;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    ++lines;
    if (l.rfind("linear,", 0) == 0) ++linear;
  }
  EXPECT_EQ(lines, 1 + r.linear.t.size() + r.angular.t.size());
  EXPECT_EQ(linear, r.linear.t.size());
}

TEST(Identify, BadOptionsAndUnwritableOutputAreErrors) {
  FopdtBackend robot({1.0, 0.5, 0.22}, {1.0, 0.15, 0.32});
  IdentifyOptions o;
  o.v_step = std::nan("");
  EXPECT_THROW(identify(robot, o), std::runtime_error);
  o = {};
  o.period = -0.1;
  EXPECT_THROW(identify(robot, o), std::runtime_error);
  IdentifyResult r = identify(robot);
  EXPECT_THROW(write_models_yaml("/nonexistent-dir/models.yaml", r), std::runtime_error);
  EXPECT_FALSE(fs::exists("/nonexistent-dir/models.yaml"));
}

TEST(Identify, TwoPointMethodReportsTheReactionCurveReading) {
  FopdtBackend robot({1.0, 0.5, 0.22}, {1.0, 0.15, 0.32});
  IdentifyOptions o;
  o.method = FitMethod::two_point;
  IdentifyResult r = identify(robot, o);
  EXPECT_EQ(r.linear.model.tau, r.linear.fit.two_point.tau);
  EXPECT_EQ(r.angular.model.t0, r.angular.fit.two_point.t0);
  // At 100 ms sampling the reading differs from the truth (the refinement recovers it exactly).
  EXPECT_NE(r.linear.model.tau, r.linear.fit.model.tau);
  EXPECT_NEAR(r.linear.fit.model.tau, 0.5, 1e-6);
}
