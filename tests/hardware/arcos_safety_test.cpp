// The first run on a real robot, through the ARCOS wire against the hand-calculable RampRobot
// served in lockstep, everything read from the robot's side of the link: no ENABLE before every
// check has passed, no VEL/RVEL above the caps, the soft start's ramp, SETV/SETRV written at
// activate and the robot's own values restored after the stop, the fence's braking distance,
// the deadline stop of a controller that sleeps, and a cap above the top speed refused.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <numbers>
#include <thread>
#include <vector>

#include "sim/hardware/arcos/server.hpp"
#include "sim/session/run_session.hpp"
#include "tests/hardware/recording_robot.hpp"
#include "tests/support/expect_error.hpp"
#include "tests/support/files.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using tracklab::test::slurp;
using tracklab::test::TempDir;

namespace tracklab::arcos {
namespace {

constexpr double kDeg = std::numbers::pi / 180;
using testing::Event;
using Served = testing::ServedRecording;

Scenario scenario(std::vector<std::string> sets) {
  sets.push_back("backend=arcos");
  return load_scenario({}, sets);
}

std::string plugin(const char* name) {
  return std::string(TRACKLAB_BINARY_DIR) + "/tests/controllers/plugins/libtracklab_" + name +
         ".so";
}

session::RunOutcome run(const Scenario& s, const session::BackendOptions& o, const fs::path& out) {
  session::PreparedRun r = session::prepare_run(s, std::nullopt, o);
  return session::execute_runs({&r}, {out}).front();
}

// The period check and the controller's configure both refuse the run with the robot connected
// (its CONFIG read) but never enabled: the motors are the last step.
TEST(MotorsLast, NoEnableWhenThePeriodCheckOrTheConfigureThrows) {
  Served served;
  // 0.15 s is not a whole number of the RampRobot's 0.1 s report cycles.
  test::expect_error(
      [&] {
        session::prepare_run(scenario({"T=0.15", "controller.name=pi"}), {}, served.options());
      },
      {"T: 0.15 s is not a whole number of the robot's motor-report cycles"});
  test::expect_error(
      [&] {
        session::prepare_run(
            scenario({"controller.name=" + plugin("faulty"), "controller.mode=configure_fail"}), {},
            served.options());
      },
      {"refusing on purpose"});
  EXPECT_FALSE(served.robot.ever_enabled());
  EXPECT_FALSE(served.robot.enabled());
  // The same run with nothing wrong is enabled, once, and disabled at its end.
  const TempDir tmp("tracklab_arcos_safety");
  const auto outcome = run(scenario({"controller.name=pi", "trajectory.name=line", "duration=0.5"}),
                           served.options(), tmp / "ok");
  EXPECT_EQ(outcome.status, RunStatus::complete) << outcome.error;
  EXPECT_TRUE(served.robot.ever_enabled());
  EXPECT_FALSE(served.robot.enabled());
}

// lacr on the square asks for up to 1 m/s at once (the reference moves at 0.3 m/s): with
// max_v 0.25 m/s, max_w 0.5 rad/s and the arcos default soft start of 1 s, no VEL or RVEL above
// the ramp reaches the robot. SETV and SETRV carry the caps from activate on; after the run the
// stop comes first, then CONFIG's own 1000 mm/s and 97 deg/s, then ENABLE 0.
TEST(Caps, NoCommandAboveTheCapsTheSoftStartRampsAndTheRobotsOwnLimitsComeBack) {
  Served served;
  const TempDir tmp("tracklab_arcos_safety");
  const auto outcome = run(scenario({"controller.name=lacr", "duration=3", "limits.max_v=0.25",
                                     "limits.max_w=0.5", "limits.max_accel=1"}),
                           served.options(), tmp / "caps");
  ASSERT_EQ(outcome.status, RunStatus::complete) << outcome.error;
  const std::vector<Event> ev = served.robot.events();

  // activate(): SETV 250 and SETRV floor(28.65) = 28 deg/s, SETA 1000 mm/s^2, before any motion.
  std::size_t first_cap = ev.size(), first_move = ev.size();
  for (std::size_t i = 0; i < ev.size(); ++i) {
    if (ev[i].kind == Event::kMaxSpeeds && first_cap == ev.size()) first_cap = i;
    if (ev[i].kind == Event::kCommand && (ev[i].a != 0 || ev[i].b != 0) && first_move == ev.size())
      first_move = i;
  }
  ASSERT_LT(first_cap, first_move);
  // SETV and SETRV each set one of the pair: the robot's limits once both have come.
  std::size_t caps_set = first_cap;
  for (std::size_t i = first_cap; i < first_move; ++i)
    if (ev[i].kind == Event::kMaxSpeeds) caps_set = i;
  EXPECT_NEAR(ev[caps_set].a, 0.25, 1e-12);
  EXPECT_NEAR(ev[caps_set].b, 28 * kDeg, 1e-12);
  bool accel_set = false;
  for (const Event& e : ev) accel_set |= e.kind == Event::kAccel && std::abs(e.a - 1.0) < 1e-12;
  EXPECT_TRUE(accel_set);

  // Every set-point within the caps as the wire carries them (whole mm/s, deg/s: half a unit),
  // and within the soft start's ramp: cap * (t - t0) / 1 s, t0 the run's first period (the
  // robot's time at ENABLE; lockstep: the periods are exactly 0.1 s of it apart).
  double t0 = -1;
  for (const Event& e : ev)
    if (e.kind == Event::kEnable && e.a == 1) t0 = e.t;
  ASSERT_GE(t0, 0);
  double peak_v = 0, v_at_half = -1;
  for (const Event& e : ev) {
    if (e.kind != Event::kCommand) continue;
    const double ramp = std::min(1.0, std::max(0.0, e.t - t0));
    EXPECT_LE(std::abs(e.a), 0.25 * ramp + 0.0005) << "t = " << e.t - t0;
    EXPECT_LE(std::abs(e.b), 0.5 * ramp + 0.5 * kDeg) << "t = " << e.t - t0;
    peak_v = std::max(peak_v, std::abs(e.a));
    if (std::abs(e.t - t0 - 0.5) < 1e-6) v_at_half = e.a;
  }
  // The ramp is what binds: lacr wants more, so at 0.5 s the command is the ramp's 0.125 m/s
  // (VEL 125 exactly) and the cap itself is reached later.
  EXPECT_NEAR(v_at_half, 0.125, 0.0005);
  EXPECT_NEAR(peak_v, 0.25, 0.0005);
  EXPECT_GT(outcome.metrics.clamped_time, 0.5);
  EXPECT_NEAR(outcome.metrics.peak_v_cmd, 0.25, 1e-12);

  // The stop, then the robot's own limits, then the motors off.
  std::size_t stop = ev.size(), restore = ev.size(), disable = ev.size();
  for (std::size_t i = first_move; i < ev.size(); ++i) {
    if (ev[i].kind == Event::kCommand && ev[i].a == 0 && ev[i].b == 0 && stop == ev.size())
      stop = i;
    if (ev[i].kind == Event::kCommand && (ev[i].a != 0 || ev[i].b != 0)) stop = ev.size();
    if (ev[i].kind == Event::kMaxSpeeds) restore = i;
    if (ev[i].kind == Event::kEnable && ev[i].a == 0) disable = i;
  }
  ASSERT_LT(stop, restore);
  ASSERT_LT(restore, disable);
  EXPECT_NEAR(ev[restore].a, 1.0, 1e-12);        // CONFIG's TransVelMax, 1000 mm/s
  EXPECT_NEAR(ev[restore].b, 97 * kDeg, 1e-12);  // CONFIG's RotVelMax, 97 deg/s
  EXPECT_NEAR(served.robot.v_max(), 1.0, 1e-12);

  // The log has both: the controller's output above the cap, what was sent at it.
  const std::string log = slurp(tmp / "caps/log.csv");
  EXPECT_NE(log.find(",v_ctl,w_ctl\n"), std::string::npos);
}

// A cap above the robot's top speed (CONFIG: 1000 mm/s) is refused naming the key and the top
// speed, before the motors are enabled.
TEST(Caps, ACapAboveTheTopSpeedIsRefusedBeforeTheMotorsAreOn) {
  Served served;
  test::expect_error(
      [&] {
        session::prepare_run(scenario({"controller.name=pi", "limits.max_v=1.5"}), {},
                             served.options());
      },
      {"limits.max_v: 1.5 m/s is above the robot's top speed 1 m/s"});
  EXPECT_FALSE(served.robot.ever_enabled());
}

// faulty in mode ok drives straight on at x = 0.3 m/s (RampRobot: 0.3 m/s^2 both ways, no
// latency). Fence at x = 1 m: the odometry shows the crossing at most one period late (0.1 s at
// 0.3 m/s: 0.03 m), and the firmware's ramp stops it in v^2 / (2 decel) = 0.09 / 0.6 = 0.15 m.
// So the robot comes to rest within 1.18 m, with the log kept and the run fenced.
TEST(Fence, LeavingItBrakesToRestWithinTheDecelerationDistance) {
  Served served;
  const TempDir tmp("tracklab_arcos_safety");
  session::BackendOptions o = served.options();
  o.safety.fence = parse_fence("-1,-1,1,1", "--fence");
  o.safety.soft_start = 0;
  const auto outcome = run(scenario({"controller.name=" + plugin("faulty"), "controller.x=0.3",
                                     "trajectory.name=line", "duration=20"}),
                           o, tmp / "fence");
  ASSERT_EQ(outcome.status, RunStatus::fenced) << outcome.error;
  EXPECT_NE(outcome.error.find("left the fence -1,-1,1,1"), std::string::npos) << outcome.error;
  const double x = served.robot.pose().x;
  EXPECT_GT(x, 1.0);
  EXPECT_LT(x, 1.0 + 0.3 * 0.1 + 0.3 * 0.3 / (2 * 0.3) + 1e-3);
  EXPECT_NEAR(served.robot.speed().v, 0, 1e-9);  // at rest before the motors went off
  EXPECT_FALSE(served.robot.enabled());
  EXPECT_LT(*outcome.metrics.fence_margin, 0);
  EXPECT_EQ(outcome.metrics.stopped_by, "fence");
  EXPECT_TRUE(fs::exists(tmp / "fence/log.csv"));
  // Braked on zero commands with the motors on: after the last non-zero set-point every one is
  // zero, and ENABLE 0 comes only after them (the robot at rest, as checked above).
  const std::vector<Event> ev = served.robot.events();
  std::size_t last_move = 0, disable = ev.size();
  for (std::size_t i = 0; i < ev.size(); ++i) {
    if (ev[i].kind == Event::kCommand && ev[i].a != 0) last_move = i;
    if (ev[i].kind == Event::kEnable && ev[i].a == 0) disable = i;
  }
  std::size_t zeros = 0;
  for (std::size_t i = last_move + 1; i < disable; ++i) zeros += ev[i].kind == Event::kCommand;
  // 1 s of braking at 0.3 m/s^2 from 0.3 m/s: about 10 periods, each a VEL 0 and an RVEL 0.
  EXPECT_GE(zeros, 2u * 9u);
}

// sleepy computes at once for 5 periods, then takes 0.25 s per compute (deadline: T = 0.1 s):
// the third late one in a row stops the robot, its command never sent.
TEST(Deadline, ASleepingControllerStopsTheRobotAfterThreeMissesInARow) {
  Served served;
  const TempDir tmp("tracklab_arcos_safety");
  const auto outcome = run(
      scenario({"controller.name=" + plugin("sleepy"), "controller.v=0.2", "controller.sleep=0.25",
                "controller.after=5", "trajectory.name=line", "duration=20"}),
      served.options(), tmp / "late");
  ASSERT_EQ(outcome.status, RunStatus::overrun) << outcome.error;
  EXPECT_NE(outcome.error.find("controller 'sleepy' took longer than its deadline of 0.1 s 3 "
                               "periods in a row"),
            std::string::npos)
      << outcome.error;
  EXPECT_EQ(outcome.metrics.deadline_misses, 3u);
  EXPECT_EQ(outcome.metrics.stopped_by, "deadline");
  // Periods 0-6 sent (5 on time, 2 late but under the limit), the 8th (n = 7) never.
  EXPECT_NEAR(outcome.last_t, 0.7, 1e-9);
  EXPECT_EQ(served.robot.target().v, 0);
  EXPECT_FALSE(served.robot.enabled());
  EXPECT_NE(slurp(tmp / "late/metrics.json").find("\"deadline_misses\": 3"), std::string::npos);
}

}  // namespace
}  // namespace tracklab::arcos
