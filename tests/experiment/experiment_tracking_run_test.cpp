// The run loop's safety promises, on a spy backend that records every call: the robot is
// stopped on a controller error, a backend error, an interrupt and at the end, before the call
// that ends the run returns, and nothing is written after the stop. And what the controller sees
// (odometry in the reference frame, or the truth on request) against what the log carries.
#include <gtest/gtest.h>

#include <sstream>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/experiment/controller_plugin.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/experiment/trajectory.hpp"

namespace tracklab {
namespace {

const std::string kFaulty =
    std::string(TRACKLAB_BINARY_DIR) + "/tests/controllers/plugins/libtracklab_faulty.so";

// Records every call in order ("write", "advance", "stop"); can fail on request.
class SpyBackend : public Backend, public GroundTruth {
 public:
  std::vector<std::string> calls;
  std::vector<Twist2> writes;
  Pose2 odom{0.1, 0.2, 0.3};     // what the encoders say, in the robot's own start frame
  Pose2 truth{5.0, -1.0, -0.5};  // where the robot really is, in the world frame
  bool with_truth = true;
  int fail_advance_at = -1;  // the advance() call (0-based) that throws
  bool fail_read = false;

  std::string name() const override { return "spy"; }
  RobotLimits limits() const override { return {1.2, 5.0}; }
  double step_period() const override { return 0.01; }
  std::string step_name() const override { return "steps"; }
  RobotReport read() override {
    if (fail_read) throw std::runtime_error("spy: no report");
    RobotReport r;
    r.odom = odom;
    r.twist = {0.25, -0.125};
    return r;
  }
  void write(const Twist2& c) override {
    calls.push_back("write");
    writes.push_back(c);
  }
  void advance(double) override {
    if (advances_++ == fail_advance_at) throw std::runtime_error("spy: link lost");
    calls.push_back("advance");
  }
  void stop() noexcept override { calls.push_back("stop"); }
  const GroundTruth* ground_truth() const override { return with_truth ? this : nullptr; }
  Pose2 pose() const override { return truth; }
  Twist2 twist() const override { return {0.5, 0.25}; }

  int stops() const {
    int n = 0;
    for (const auto& c : calls) n += c == "stop";
    return n;
  }
  // Nothing but stop() after the first stop.
  bool nothing_after_stop() const {
    bool stopped = false;
    for (const auto& c : calls) {
      if (stopped && c != "stop") return false;
      stopped = stopped || c == "stop";
    }
    return true;
  }

 private:
  int advances_ = 0;
};

Controller faulty(const std::string& mode, const std::string& x = "0.2") {
  Controller c = Controller::load(kFaulty);
  c.configure({{"mode", mode}, {"x", x}}, 0.1, {1.2, 5.0});
  return c;
}

RunConfig config(double duration = 1.0) {
  RunConfig rc;
  rc.T = 0.1;
  rc.duration = duration;
  return rc;
}

struct Fixture {
  SpyBackend robot;
  std::unique_ptr<Trajectory> line = make_trajectory("line");
};

// A controller that throws (or returns an error code, or NaN) fails the run and stops the robot
// within the same step() call, and that period's command is never written.
TEST(TrackingRunSafety, ControllerErrorStopsTheRobotAtOnce) {
  for (const char* mode : {"throw", "throw_other", "fail", "nan", "inf"}) {
    SCOPED_TRACE(mode);
    Fixture f;
    Controller c = faulty(mode);
    TrackingRun run(f.robot, c, *f.line, config());
    EXPECT_FALSE(run.step().has_value());
    EXPECT_TRUE(run.done());
    EXPECT_EQ(run.status(), RunStatus::failed);
    EXPECT_NE(run.error().find("faulty"), std::string::npos) << run.error();
    EXPECT_EQ(f.robot.calls, std::vector<std::string>{"stop"});
    // A failed run stays failed: no further command, no second stop from step or advance.
    EXPECT_FALSE(run.step().has_value());
    run.advance();
    EXPECT_EQ(f.robot.calls, std::vector<std::string>{"stop"});
  }
}

// The controller works for three periods, then fails: the commands written before are the
// controller's, and the stop follows the last of them.
TEST(TrackingRunSafety, ErrorMidRunStopsAfterTheLastGoodCommand) {
  Fixture f;
  Controller ok = faulty("ok", "0.2");
  TrackingRun run(f.robot, ok, *f.line, config());
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(run.step().has_value());
    run.advance();
  }
  ASSERT_EQ(f.robot.writes.size(), 3u);
  EXPECT_DOUBLE_EQ(f.robot.writes[2].v, 0.2);  // mode ok: v_cmd = x
  f.robot.fail_read = true;                    // the backend now fails on read
  EXPECT_FALSE(run.step().has_value());
  EXPECT_EQ(run.status(), RunStatus::failed);
  EXPECT_EQ(run.error(), "spy: no report");
  EXPECT_EQ(f.robot.stops(), 1);
  EXPECT_EQ(f.robot.calls.back(), "stop");
  EXPECT_TRUE(f.robot.nothing_after_stop());
}

// The link failing while the period passes (advance throws) stops the robot too.
TEST(TrackingRunSafety, BackendErrorInAdvanceStopsTheRobot) {
  Fixture f;
  f.robot.fail_advance_at = 1;
  Controller ok = faulty("ok");
  TrackingRun run(f.robot, ok, *f.line, config());
  ASSERT_TRUE(run.step());
  run.advance();
  ASSERT_TRUE(run.step());
  run.advance();  // throws inside: caught, robot stopped
  EXPECT_EQ(run.status(), RunStatus::failed);
  EXPECT_EQ(run.error(), "spy: link lost");
  EXPECT_EQ(f.robot.calls, (std::vector<std::string>{"write", "advance", "write", "stop"}));
  EXPECT_FALSE(run.step());
  EXPECT_EQ(f.robot.stops(), 1);
}

// interrupt() (Ctrl-C, SIGTERM, SIGHUP reach the loop as this) stops the robot before it
// returns; the metrics say so; a second interrupt or a finished run does not stop twice.
TEST(TrackingRunSafety, InterruptStopsTheRobot) {
  Fixture f;
  Controller ok = faulty("ok");
  TrackingRun run(f.robot, ok, *f.line, config());
  ASSERT_TRUE(run.step());
  run.advance();
  run.interrupt();
  EXPECT_EQ(run.status(), RunStatus::interrupted);
  EXPECT_STREQ(status_name(run.status()), "interrupted");  // as the report and Python print it
  EXPECT_EQ(f.robot.calls, (std::vector<std::string>{"write", "advance", "stop"}));
  EXPECT_TRUE(run.metrics().interrupted);
  run.interrupt();
  EXPECT_FALSE(run.step());
  EXPECT_EQ(f.robot.stops(), 1);
}

// The last period stops the robot: round(1.0 / 0.1) + 1 = 11 periods, then one stop.
TEST(TrackingRunSafety, TheLastPeriodStopsTheRobot) {
  Fixture f;
  Controller ok = faulty("ok");
  TrackingRun run(f.robot, ok, *f.line, config(1.0));
  int rows = 0;
  while (!run.done()) {
    if (run.step()) ++rows;
    run.advance();
  }
  EXPECT_EQ(rows, 11);
  EXPECT_EQ(run.status(), RunStatus::complete);
  EXPECT_STREQ(status_name(run.status()), "complete");
  EXPECT_EQ(f.robot.stops(), 1);
  EXPECT_EQ(f.robot.calls.back(), "stop");
  EXPECT_EQ(f.robot.writes.size(), 11u);
  EXPECT_TRUE(f.robot.nothing_after_stop());
  EXPECT_FALSE(run.metrics().interrupted);
}

// pose_source odometry: the controller sees the encoders' pose composed with the start pose
// (the reference frame), while the log's *_true columns carry the truth. pose_source truth:
// the controller sees the truth itself.
TEST(TrackingRunPose, ControllerSeesOdometryAndTheLogCarriesTheTruth) {
  Fixture f;
  Controller ok = faulty("ok");
  RunConfig rc = config();
  rc.start_pose = {1.0, 2.0, std::numbers::pi / 2};
  TrackingRun run(f.robot, ok, *f.line, rc);
  const auto row = run.step();
  ASSERT_TRUE(row);
  // compose((1, 2, pi/2), (0.1, 0.2, 0.3)): x = 1 + cos(pi/2) 0.1 - sin(pi/2) 0.2 = 0.8,
  // y = 2 + sin(pi/2) 0.1 + cos(pi/2) 0.2 = 2.1, theta = pi/2 + 0.3.
  EXPECT_NEAR(row->x, 0.8, 1e-12);
  EXPECT_NEAR(row->y, 2.1, 1e-12);
  EXPECT_NEAR(row->theta, std::numbers::pi / 2 + 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(row->v, 0.25);  // the encoders' speeds
  EXPECT_DOUBLE_EQ(row->w, -0.125);
  EXPECT_DOUBLE_EQ(row->x_true, 5.0);
  EXPECT_DOUBLE_EQ(row->y_true, -1.0);
  EXPECT_DOUBLE_EQ(row->theta_true, -0.5);
  EXPECT_DOUBLE_EQ(row->v_true, 0.5);
  EXPECT_DOUBLE_EQ(row->w_true, 0.25);

  Fixture g;
  rc.pose_source = PoseSource::truth;
  TrackingRun by_truth(g.robot, ok, *g.line, rc);
  const auto t = by_truth.step();
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(t->x, 5.0);
  EXPECT_DOUBLE_EQ(t->y, -1.0);
  EXPECT_DOUBLE_EQ(t->theta, -0.5);
  EXPECT_DOUBLE_EQ(t->v, 0.5);
  EXPECT_DOUBLE_EQ(t->w, 0.25);
}

TEST(TrackingRunPose, TruthWithoutGroundTruthIsRefused) {
  Fixture f;
  f.robot.with_truth = false;
  Controller ok = faulty("ok");
  RunConfig rc = config();
  rc.pose_source = PoseSource::truth;
  try {
    TrackingRun run(f.robot, ok, *f.line, rc);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'spy' has no ground truth"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(f.robot.calls.empty());  // refused before anything was sent
  // Without truth the log's *_true fields are NaN (empty in log.csv).
  rc.pose_source = PoseSource::odometry;
  TrackingRun run(f.robot, ok, *f.line, rc);
  const auto row = run.step();
  ASSERT_TRUE(row);
  EXPECT_TRUE(std::isnan(row->x_true));
  // Columns 13-18 (x_true .. contact) empty; v_ctl, w_ctl after them are the controller's.
  std::vector<std::string> fields;
  std::stringstream line(format_log_row(*row));
  for (std::string f; std::getline(line, f, ',');) fields.push_back(f);
  ASSERT_EQ(fields.size(), 20u);
  for (std::size_t i = 12; i < 18; ++i) EXPECT_EQ(fields[i], "") << i;
  EXPECT_NE(fields[18], "");
}

TEST(TrackingRunConfig, BadPeriodOrDurationIsRefused) {
  Fixture f;
  Controller ok = faulty("ok");
  RunConfig rc = config();
  rc.T = 0;
  EXPECT_THROW(TrackingRun(f.robot, ok, *f.line, rc), std::runtime_error);
  rc = config(std::nan(""));
  EXPECT_THROW(TrackingRun(f.robot, ok, *f.line, rc), std::runtime_error);
  EXPECT_STREQ(status_name(RunStatus::failed), "failed");
  EXPECT_STREQ(status_name(RunStatus::running), "running");
}

}  // namespace
}  // namespace tracklab

namespace tracklab {
namespace {

const std::string kSleepy =
    std::string(TRACKLAB_BINARY_DIR) + "/tests/controllers/plugins/libtracklab_sleepy.so";

// What is written is the controller's output clamped to the caps; the log keeps both.
TEST(TrackingRunGuard, TheCapsClampWhatIsWrittenAndTheLogKeepsBoth) {
  Fixture f;
  Controller c = faulty("ok", "0.2");
  RunConfig rc = config(0.3);
  rc.limits.v_max = 0.15;
  TrackingRun run(f.robot, c, *f.line, rc);
  const auto row = run.step();
  ASSERT_TRUE(row);
  EXPECT_EQ(row->v_ctl, 0.2);
  EXPECT_EQ(row->v_cmd, 0.15);
  ASSERT_EQ(f.robot.writes.size(), 1u);
  EXPECT_EQ(f.robot.writes[0].v, 0.15);
}

// sleepy takes 30 ms per compute from period 2 on, against a 10 ms deadline. Acted on (a real
// robot), the third late compute in a row stops the robot within its step() and its command is
// never written: periods 0-3 written, period 4 not. Counted only (a simulation), the run goes on
// to its end with every miss counted.
TEST(TrackingRunGuard, TheDeadlineStopsTheRobotBeforeTheLateCommandOrIsOnlyCounted) {
  for (bool acts : {true, false}) {
    SCOPED_TRACE(acts);
    Fixture f;
    Controller c = Controller::load(kSleepy);
    c.configure({{"v", "0.1"}, {"sleep", "0.03"}, {"after", "2"}}, 0.1, {1.2, 5.0});
    RunConfig rc = config(0.6);  // 7 periods
    rc.deadline = 0.01;
    rc.deadline_misses = 3;
    rc.deadline_stops = acts;
    TrackingRun run(f.robot, c, *f.line, rc);
    while (!run.done()) {
      run.step();
      run.advance();
    }
    if (acts) {
      EXPECT_EQ(run.status(), RunStatus::overrun);
      EXPECT_EQ(f.robot.writes.size(), 4u);
      EXPECT_EQ(f.robot.calls.back(), "stop");
      EXPECT_TRUE(f.robot.nothing_after_stop());
      EXPECT_EQ(run.metrics().deadline_misses, 3u);
      EXPECT_EQ(run.metrics().stopped_by, "deadline");
    } else {
      EXPECT_EQ(run.status(), RunStatus::complete);
      EXPECT_EQ(f.robot.writes.size(), 7u);
      EXPECT_EQ(run.metrics().deadline_misses, 5u);  // periods 2-6
    }
  }
}

// The spy's odometry (0.1, 0.2) is outside a fence from (1, 1) to (2, 2): the first step writes
// zero at once (the controller's 0.2 m/s never goes out), the following periods keep writing
// zero while the robot reports it is moving (0.25 m/s), and after brake_timeout the robot is
// stopped: fenced, with every row logged.
TEST(TrackingRunGuard, LeavingTheFenceWritesZeroAtOnceAndStopsAfterTheBraking) {
  Fixture f;
  Controller c = faulty("ok", "0.2");
  RunConfig rc = config(2.0);
  rc.fence = Fence{1, 1, 2, 2};
  rc.brake_timeout = 0.3;
  TrackingRun run(f.robot, c, *f.line, rc);
  std::size_t rows = 0;
  while (!run.done()) {
    if (auto row = run.step()) {
      ++rows;
      EXPECT_EQ(row->v_cmd, 0);
      EXPECT_TRUE(std::isnan(row->v_ctl));
    }
    run.advance();
  }
  EXPECT_EQ(run.status(), RunStatus::fenced);
  ASSERT_FALSE(f.robot.writes.empty());
  EXPECT_EQ(f.robot.calls.front(), "write");
  for (const Twist2& w : f.robot.writes) EXPECT_EQ(w.v, 0);
  // t = 0 (the crossing), 0.1, 0.2 written; at t = 0.3 the braking has lasted brake_timeout.
  EXPECT_EQ(rows, 4u);
  EXPECT_EQ(f.robot.writes.size(), 3u);
  EXPECT_EQ(f.robot.calls.back(), "stop");
  EXPECT_TRUE(f.robot.nothing_after_stop());
  EXPECT_NEAR(*run.metrics().fence_margin, 0.1 - 1, 1e-12);
}

}  // namespace
}  // namespace tracklab
