// Ground truth: a served "real" robot whose tyres and track are not what its firmware believes
// (its URDF edited: the left tyre 0.8 % larger, the track 1.5 % wider), recorded through the
// ARCOS client, its measured poses taken from the simulation of that robot and reduced to what a
// user has: a motion-capture CSV at 50 Hz with noise, or each UMBmark lap's end pose by hand.
// calibrate is given the nominal profile and must find the geometry the robot really has.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "sim/calibrate/excite.hpp"
#include "sim/calibrate/fit.hpp"
#include "sim/calibrate/plan.hpp"
#include "sim/calibrate/replay.hpp"
#include "sim/core/angle.hpp"
#include "sim/physics/sim_backend.hpp"
#include "tests/calibrate/served_robot.hpp"
#include "tests/support/expect_error.hpp"
#include "tests/support/files.hpp"
#include "tests/support/profile_copy.hpp"

namespace tracklab::calibrate {
namespace {

namespace fs = std::filesystem;

// About 45 s: a line and a turn, then the UMBmark square both ways.
const char* kPlan = R"(name: umbmark
period: 0.1
segments:
  - {type: rest, duration: 0.5}
  - {type: step, v: 0.3, hold: 2, rest: 1}
  - {type: step, w: 1.0, hold: 1.5, rest: 1}
  - {type: square, side: 0.5, v: 0.3, w: 0.8, direction: ccw}
  - {type: square, side: 0.5, v: 0.3, w: 0.8, direction: cw}
)";

// The "real" robot's numbers: the URDF's left tyre and its track, against the firmware's belief
// (0.0975 m, 0.33 m), which stays the shipped profile's.
constexpr double kLeftScale = 1.008, kTrackScale = 1.015;
constexpr double kRadius = 0.0975, kTrack = 0.33;

// The shipped profile beside a URDF whose left tyre (collision and visual) and wheel hinges are
// the real robot's.
fs::path real_robot(test::ProfileCopy& copy) {
  const fs::path profile = copy.write(test::ProfileCopy::shipped());
  std::string urdf = test::slurp(copy.dir() / "pioneer3dx.urdf");
  auto replace_all = [&](std::size_t from, std::size_t to, const std::string& a,
                         const std::string& b) {
    std::size_t n = 0;
    for (std::size_t at = urdf.find(a, from); at != std::string::npos && at < to;
         at = urdf.find(a, at + b.size()), ++n) {
      urdf.replace(at, a.size(), b);
      to += b.size() - a.size();
    }
    return n;
  };
  const std::size_t left = urdf.find(R"(<joint name="left_wheel_joint")");
  const std::size_t right = urdf.find(R"(<joint name="right_wheel_joint")");
  char r[64], y[64];
  std::snprintf(r, sizeof r, R"(radius="%.17g")", kRadius * kLeftScale);
  std::snprintf(y, sizeof y, "%.17g", 0.165 * kTrackScale);
  // The left wheel's tyre: its collision and its visual of the same radius.
  EXPECT_EQ(replace_all(left, right, R"(radius="0.0975")", r), 2u);
  EXPECT_EQ(replace_all(0, urdf.size(), R"(xyz="0 0.165 0")", std::string("xyz=\"0 ") + y + " 0\""),
            1u);
  EXPECT_EQ(
      replace_all(0, urdf.size(), R"(xyz="0 -0.165 0")", std::string("xyz=\"0 -") + y + " 0\""),
      1u);
  std::ofstream(copy.dir() / "pioneer3dx.urdf") << urdf;
  return profile;
}

// The real robot's true pose every `dt` s under the log's commands: the direct simulation of the
// served robot (lockstep serving is that simulation, to the bit), each command held a period.
std::vector<TruthPose> true_poses(const RobotProfile& real, const CommandLog& log, double dt) {
  SimOptions o;
  o.world.floor.friction = Scenario::World{}.floor_friction;
  SimBackend b(real, o);
  const auto per = static_cast<int>(std::lround(log.period / dt));
  std::vector<TruthPose> out;
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    for (int i = 0; i < per; ++i) {
      if (k + 1 == log.rows.size() && i > 0) break;
      out.push_back({(static_cast<double>(k) * per + i) * dt, b.pose(), 0});
      if (i == 0) b.write(log.rows[k].cmd);
      b.advance(dt);
    }
  }
  return out;
}

struct Recorded {
  test::ProfileCopy copy{"tracklab_truth"};
  RobotProfile real = load_profile(real_robot(copy));
  CommandLog log;
  Recorded() {
    test::ServedRobot robot(real.file);
    log = robot.record(parse_plan(kPlan, "umbmark"));
  }
};

Recorded& recorded() {
  static Recorded r;
  return r;
}

const ParamResult& result(const FitResult& r, const std::string& key) {
  for (const ParamResult& p : r.params)
    if (p.spec.key == key) return p;
  throw std::runtime_error("no result for " + key);
}

FitResult fit_geometry(const CommandLog& log, const std::string& params) {
  FitOptions o;
  o.params = parse_params(params);
  o.bullet_evaluations = 15;
  return fit(load_profile(test::kShippedProfile), {log}, {}, o);
}

void expect_geometry(const FitResult& r, double track_tolerance) {
  const ParamResult& l = result(r, "body.wheel_radius_left");
  const ParamResult& b = result(r, "body.wheel_separation");
  bool right_free = false;
  for (const ParamResult& p : r.params) {
    EXPECT_TRUE(p.identifiable) << p.spec.key << ": " << p.why;
    EXPECT_GT(p.se, 0) << p.spec.key;
    right_free = right_free || p.spec.key == "body.wheel_radius_right";
  }
  // Held: the URDF's, which the real robot's right tyre has.
  const double right = right_free ? result(r, "body.wheel_radius_right").fitted : kRadius;
  const double ratio = l.fitted / right;
  std::printf(
      "left %.6f right %.6f (ratio %.5f, truth %.5f) track %.6f (truth %.6f) SE %.2g %.2g\n",
      l.fitted, right, ratio, kLeftScale, b.fitted, kTrack * kTrackScale, l.se, b.se);
  EXPECT_NEAR(ratio / kLeftScale, 1, 0.002);
  EXPECT_NEAR(b.fitted / (kTrack * kTrackScale), 1, track_tolerance);
  // The replay with the fitted body follows the measured poses: the true path's error shrinks.
  ASSERT_EQ(r.logs.size(), 1u);
  std::printf("true position RMS: nominal %.4f m, calibrated %.4f m\n", r.logs[0].truth_before,
              r.logs[0].truth_after);
  EXPECT_LE(5 * r.logs[0].truth_after, r.logs[0].truth_before);
}

TEST(CalibrateTruth, MotionCaptureAt50HzRecoversTheTyreRatioAndTheTrack) {
  CommandLog log = recorded().log;
  // The motion-capture system: 50 Hz, 1 mm and 2 mrad of noise.
  std::vector<TruthPose> mocap = true_poses(recorded().real, log, 0.02);
  std::mt19937 rng(7);
  std::normal_distribution<double> position(0, 0.001), heading(0, 0.002);
  test::TempDir tmp("tracklab_truth_csv");
  {
    std::ofstream out(tmp / "mocap.csv");
    out << "t,x,y,theta\n";
    char buf[160];
    for (const TruthPose& p : mocap) {
      std::snprintf(buf, sizeof buf, "%.3f,%.6f,%.6f,%.6f\n", p.t, p.pose.x + position(rng),
                    p.pose.y + position(rng), wrap_to_pi(p.pose.theta + heading(rng)));
      out << buf;
    }
  }
  read_truth(tmp / "mocap.csv", log);
  ASSERT_EQ(log.truth.size(), mocap.size());
  // 1 mm of noise on 2000 poses pins the track far below the tyre ratio's 0.2 %.
  expect_geometry(
      fit_geometry(log, "body.wheel_radius_left,body.wheel_radius_right,body.wheel_separation"),
      0.002);
}

TEST(CalibrateTruth, UMBmarkLapEndPosesByHandRecoverTheTyreRatioAndTheTrack) {
  CommandLog log = recorded().log;
  // Where the robot stands after each square (the row after the segment), by tape measure:
  // 2 mm and 0.2 degrees.
  const std::vector<TruthPose> truth = true_poses(recorded().real, log, log.period);
  const ExcitePlan plan = parse_plan(kPlan, "umbmark");
  test::TempDir tmp("tracklab_truth_csv");
  {
    std::ofstream out(tmp / "laps.csv");
    out << "lap,x,y,theta\n";
    std::mt19937 rng(11);
    std::normal_distribution<double> position(0, 0.002), heading(0, 0.2 * 3.14159265358979 / 180);
    int lap = 0;
    char buf[160];
    for (const PlanSegment& s : plan.segments) {
      if (s.type != "square") continue;
      const Pose2 p = truth[std::min(s.first + s.count, truth.size() - 1)].pose;
      std::snprintf(buf, sizeof buf, "%d,%.4f,%.4f,%.4f\n", ++lap, p.x + position(rng),
                    p.y + position(rng), p.theta + heading(rng));
      out << buf;
    }
    ASSERT_EQ(lap, 2);
  }
  read_truth(tmp / "laps.csv", log);
  ASSERT_EQ(log.truth.size(), 2u);
  // A closed square ends where it started at any scale: lap ends show the tyres' ratio and the
  // track against them, not their mean. UMBmark's way: the right tyre the reference.
  expect_geometry(fit_geometry(log, "body.wheel_radius_left,body.wheel_separation"), 0.005);
}

TEST(CalibrateTruth, WithoutTruthTheGeometryIsReportedAsNeedingItAndLeftAtItsPrior) {
  FitOptions o;
  o.params = parse_params("firmware.trans_latency,body.wheel_radius_left,body.wheel_separation");
  o.bullet_stage = false;
  const FitResult r = fit(load_profile(test::kShippedProfile), {recorded().log}, {}, o);
  for (const char* key : {"body.wheel_radius_left", "body.wheel_separation"}) {
    const ParamResult& p = result(r, key);
    EXPECT_FALSE(p.identifiable) << key;
    EXPECT_NE(p.why.find("needs ground truth (--truth)"), std::string::npos) << p.why;
    EXPECT_EQ(p.fitted, p.nominal);
  }
  EXPECT_EQ(result(r, "body.wheel_radius_left").nominal, kRadius);
  EXPECT_EQ(r.body, Body{});
  EXPECT_TRUE(result(r, "firmware.trans_latency").identifiable);
}

}  // namespace
}  // namespace tracklab::calibrate

namespace tracklab::calibrate {
namespace {

// A payload on the top plate: the wheel loop (PI at 200 Hz, a current limit far above what the
// plan's 0.3 m/s^2 ramps need) holds the rim speeds to the profile's ramps whatever the mass, so
// the wheel-level reports barely see it: the fit must say so, not fit it to noise.
TEST(CalibrateBody, APayloadTheWheelLoopHidesIsReportedUnidentifiable) {
  const RobotProfile nominal = load_profile(test::kShippedProfile);
  SimOptions so;
  so.world.floor.friction = Scenario::World{}.floor_friction;
  so.robot.body.payload_mass = 5;
  SimBackend real(nominal, so);
  const CommandLog log = record(real,
                                parse_plan(R"(name: short
period: 0.1
segments:
  - {type: step, v: 0.3, hold: 2, rest: 1}
  - {type: stop_and_go, v: 0.4, go: 1.0, stop: 1.0, repeat: 1}
  - {type: step, w: 1.0, hold: 1.5, rest: 1}
)",
                                           "short"),
                                identify_backend(real, "pioneer3dx"));
  FitOptions o;
  o.params = parse_params("body.payload_mass");
  o.firmware_stage = false;
  o.bullet_evaluations = 15;
  const FitResult r = fit(nominal, {log}, {}, o);
  const ParamResult& p = result(r, "body.payload_mass");
  std::printf("payload: %s\n", p.why.c_str());
  // Measured: the fit cannot find the 5 kg (it stops near 2 kg), and its standard error over a
  // 1 kg secant is about 1.4 kg: not identifiable, left at the prior.
  EXPECT_FALSE(p.identifiable);
  EXPECT_NE(p.why.find("standard error"), std::string::npos) << p.why;
  EXPECT_EQ(p.fitted, 0);
  EXPECT_EQ(r.body.payload_mass, 0);
}

}  // namespace
}  // namespace tracklab::calibrate
