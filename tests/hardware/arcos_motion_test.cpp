// The server's position modes and the commands around motion, on the hand-calculable
// RampRobot: MOVE, HEAD/DHEAD with velocity commands on the other channel, SETV, SETO, E-STOP,
// the STOP/MOVING report types, stall and bumper bits, and the sonar schedule and commands.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "sim/hardware/arcos/server.hpp"
#include "sim/hardware/arcos/units.hpp"
#include "tests/hardware/arcos_test_robot.hpp"

namespace tracklab::arcos {
namespace {

using Bytes = std::vector<std::uint8_t>;

// RampRobot with a sonar ring whose disc i always reads 0.5 + 0.1 i m, settable bumpers and
// stall flags: what the session does with them is then exact.
class SensorRobot : public testing::RampRobot {
 public:
  RobotCaps caps() const override {
    RobotCaps c = RampRobot::caps();
    c.sonars = 16;
    c.sonar_max_range = 5.0;
    return c;
  }
  double sonar_range(int disc) override {
    fired.push_back(disc);
    return 0.5 + 0.1 * disc;
  }
  Bumps bumps() const override { return pressed; }
  RobotReport report() const override {
    RobotReport r = stale ? snapshot : RampRobot::report();
    r.stall_left = stall_left;
    r.stall_right = stall_right;
    return r;
  }
  // stale: report() gives the pose of the last 100 ms boundary, as a firmware's SIP does, and
  // SETO does not touch it: the session must not take a position origin from it.
  void advance() override {
    RampRobot::advance();
    if (++steps % 10 == 0) snapshot = RampRobot::report();
  }
  std::vector<int> fired;
  Bumps pressed;
  bool stall_left = false, stall_right = false;
  bool stale = false;
  RobotReport snapshot;
  int steps = 0;
};

struct Motion : ::testing::Test {
  SensorRobot robot;
  std::vector<std::string> log;
  Session s{robot, Identity{}, false, [this](const std::string& m) { log.push_back(m); }};
  Bytes out;
  std::vector<MotorReport> sips;
  double path = 0;  // m, signed path length of the robot (the integral of v)

  void send(const Bytes& b) { s.receive(b, robot.time(), out); }
  void connect() {
    for (std::uint8_t c : {cmd::kSync0, cmd::kSync1, cmd::kSync2, cmd::kOpen}) send(command(c));
    send(command(cmd::kEnable, 1));
    out.clear();
  }
  void take() {
    Receiver r;
    r.feed(out);
    out.clear();
    while (auto p = r.next())
      if (auto m = decode_motor_report(*p)) sips.push_back(*m);
  }
  // Steps the world for `seconds`, a PULSE every 0.5 s as ARIA sends when idle (pulse = false:
  // silence), and returns the largest |v| seen.
  double run(double seconds, bool pulse = true) {
    double vmax = 0;
    const int n = static_cast<int>(std::lround(seconds / testing::RampRobot::kDt));
    for (int i = 0; i < n; ++i) {
      robot.advance();
      path += robot.speed().v * testing::RampRobot::kDt;
      s.tick(robot.time(), out);
      if (pulse && i % 50 == 49) send(command(cmd::kPulse));
      vmax = std::max(vmax, std::abs(robot.speed().v));
    }
    take();
    return vmax;
  }
};

TEST_F(Motion, MoveTravelsTheDistanceAndHolds) {
  connect();
  send(command(cmd::kMove, 1000));
  // Distance law v = min(1.0, sqrt(0.3 |left|), 1.5 |left|) on a 0.3 m/s^2 ramp: the ramp
  // (v^2 = 0.6 x) meets v^2 = 0.3 (1 - x) at x = 1/3, v = sqrt(0.2) = 0.447 m/s (below SETV's
  // 1 m/s) after 1.49 s; then it brakes at 0.15 m/s^2 to 0.2 m/s (1.65 s) and ends as exp(-1.5 t)
  // from 0.133 m (3.7 s to half a mm): 6.9 s in all, 12 s is ample.
  double vmax = run(12);
  EXPECT_NEAR(robot.pose().x, 1.0, 0.002);
  EXPECT_NEAR(robot.pose().y, 0.0, 1e-9);
  EXPECT_LT(vmax, 0.4472 + 0.003);  // the 20 ms update lets the ramp run one period past
  EXPECT_GT(vmax, 0.4472 - 0.01);
  EXPECT_NEAR(robot.speed().v, 0, 1e-3);
  // Held: ARIA's isMoveDone (within 40 mm of the distance) stays true.
  run(3);
  EXPECT_NEAR(robot.pose().x, 1.0, 0.002);
}

TEST_F(Motion, MoveBackwardsAndAtTheSetvCap) {
  connect();
  send(command(cmd::kSetV, 100));
  send(command(cmd::kMove, -2000));
  // Capped at 0.1 m/s: 2 m cannot take less than 20 s; at 15 s it has gone at most 1.5 m.
  double vmax = run(15);
  EXPECT_LE(vmax, 0.1 + 1e-9);
  EXPECT_GT(robot.pose().x, -1.5 - 1e-6);
  EXPECT_LT(robot.pose().x, -1.4);  // and it did go at the cap: 1.5 m less the 1/3 s ramp
  run(15);
  EXPECT_NEAR(robot.pose().x, -2.0, 0.002);
}

TEST_F(Motion, PulsesKeepALongMoveGoingAndSilenceStopsIt) {
  connect();
  send(command(cmd::kSetV, 300));
  send(command(cmd::kMove, 3000));
  run(20);  // ARIA sends nothing but PULSE during a MOVE: the watchdog must be fed by them
  EXPECT_NEAR(robot.pose().x, 3.0, 0.002);
  send(command(cmd::kMove, 3000));
  run(2.5, false);  // silence: the watchdog holds a zero set-point after 2 s
  EXPECT_EQ(robot.target().v, 0);
  run(1.0, false);
  // 2 s of driving (1 s ramp to SETV's 0.3 m/s: 0.15 m, then 1 s at 0.3: 0.3 m) and the 1 s
  // brake at 0.3 m/s^2 (0.15 m): 0.6 m of the 3 m asked for, then at rest.
  EXPECT_NEAR(robot.pose().x, 3.0 + 0.15 + 0.3 + 0.15, 0.01);
  EXPECT_EQ(robot.speed().v, 0);
  // The goal was kept: the doc's robot "resumes when commands return". PULSEs (from 0.5 s on)
  // bring the MOVE back, and it ends at the 3 m asked for: 2.4 m left at 0.3 m/s, ~9 s.
  run(15);
  EXPECT_NEAR(robot.pose().x, 6.0, 0.002);
  EXPECT_NEAR(robot.speed().v, 0, 1e-3);
}

TEST_F(Motion, MoveCountsPathLengthWhileRvelTurns) {
  // MOVE with RVEL turning the robot at 20 deg/s on the other channel: the robot drives an arc,
  // and the MOVE ends after 1 m of path (the encoders' mean), not of progress along its first
  // heading (which a circle of radius 0.05/0.35 = 2.9 m would give only after 1.05 m of path,
  // and a longer turn never).
  connect();
  send(command(cmd::kSetV, 50));  // 0.05 m/s: 20 s of path, 400 deg of turn
  send(command(cmd::kRVel, 20));
  send(command(cmd::kMove, 1000));
  run(30);
  EXPECT_NEAR(path, 1.0, 0.002);
  EXPECT_NEAR(robot.speed().v, 0, 1e-3);
  EXPECT_NEAR(robot.speed().w, 20 * std::numbers::pi / 180, 1e-9);  // RVEL goes on
}

TEST_F(Motion, VelocityCommandsEndTheirOwnChannelsPositionModeOnly) {
  connect();
  send(command(cmd::kHead, 90));
  send(command(cmd::kVel, 200));  // translation by speed while HEAD turns: both hold
  run(4);
  EXPECT_NEAR(robot.pose().theta, std::numbers::pi / 2, 0.01);
  EXPECT_NEAR(robot.speed().v, 0.2, 1e-9);
  // MOVE takes over translation; RVEL then changes rotation only, the MOVE goes on.
  send(command(cmd::kSetO));
  run(0.2);
  const Pose2 p0 = robot.pose();
  send(command(cmd::kMove, 500));
  send(command(cmd::kRVel, 0));
  run(10);
  EXPECT_NEAR(std::hypot(robot.pose().x - p0.x, robot.pose().y - p0.y), 0.5, 0.003);
  EXPECT_NEAR(robot.speed().v, 0, 1e-3);
  // VEL ends the MOVE; VEL2 and STOP end both.
  send(command(cmd::kMove, 1000));
  run(1);
  send(command(cmd::kVel, 0));
  run(3);
  double x = robot.pose().x;
  run(2);
  EXPECT_NEAR(robot.pose().x, x, 1e-9);
  // VEL2 5, 5 (x 20 mm/s: 0.1 m/s each wheel) during a MOVE and a DHEAD: the wheel speeds
  // hold, the MOVE's braking law and the DHEAD's turn do not come back.
  send(command(cmd::kMove, 1000));
  send(command(cmd::kDHead, 90));
  run(0.5);
  send(command(cmd::kVel2, (5 << 8) | 5));
  run(3);  // w from at most 0.5 rad/s to 0 at 1 rad/s^2, v to 0.1 m/s: within 2 s
  double th = robot.pose().theta;
  run(2);
  EXPECT_NEAR(robot.speed().v, 0.1, 1e-9);
  EXPECT_NEAR(robot.speed().w, 0, 1e-9);
  EXPECT_NEAR(robot.pose().theta, th, 1e-9);
  // STOP ends a MOVE (and a DHEAD): 0.1 m/s at 0.3 m/s^2 is at rest after 1/3 s.
  send(command(cmd::kMove, 1000));
  send(command(cmd::kDHead, 90));
  run(0.5);
  send(command(cmd::kStop));
  run(2);
  const Pose2 p1 = robot.pose();
  run(2);
  EXPECT_NEAR(robot.pose().x, p1.x, 1e-9);
  EXPECT_NEAR(robot.pose().y, p1.y, 1e-9);
  EXPECT_NEAR(robot.pose().theta, p1.theta, 1e-9);
}

TEST_F(Motion, SetoThenMoveOrDheadWithinOneReportCycleStartFromTheNewOrigin) {
  // The report is up to 100 ms old and SETO does not reach it here: MOVE counts from the
  // encoders and DHEAD from heading 0, so neither takes the old frame's pose for its origin.
  robot.stale = true;
  connect();
  send(command(cmd::kMove, 500));
  run(8.05);  // done (0.5 m needs ~5 s), and 50 ms into a report cycle
  ASSERT_NEAR(robot.pose().x, 0.5, 0.003);
  ASSERT_NEAR(robot.snapshot.odom.x, 0.5, 0.003);
  send(command(cmd::kSetO));
  send(command(cmd::kMove, 500));
  run(10);
  EXPECT_NEAR(robot.pose().x, 0.5, 0.003);  // 0.5 m from the SETO, not 0.5 m from the old x
  send(command(cmd::kDHead, -45));
  run(6.05);
  ASSERT_NEAR(robot.pose().theta, -std::numbers::pi / 4, 0.02);
  send(command(cmd::kSetO));
  send(command(cmd::kDHead, 90));  // the report still says -45 deg: DHEAD counts from 0
  run(6);
  EXPECT_NEAR(robot.pose().theta, std::numbers::pi / 2, 0.02);
}

TEST_F(Motion, SetoResetsOdometryAndAMoveKeepsWhatIsLeft) {
  connect();
  send(command(cmd::kMove, 1000));
  run(2);
  const double x1 = robot.pose().x;
  ASSERT_GT(x1, 0.2);
  send(command(cmd::kSetO));
  run(0.01);
  EXPECT_NEAR(robot.pose().x, 0, 0.01);  // one step of travel at most
  run(12);
  EXPECT_NEAR(robot.pose().x, 1.0 - x1, 0.003);
}

TEST_F(Motion, DheadIsRelativeAndHeadAbsolute) {
  connect();
  send(command(cmd::kDHead, -45));
  for (int i = 0; i < 3; ++i) run(1.5);
  EXPECT_NEAR(robot.pose().theta, -std::numbers::pi / 4, 0.01);
  send(command(cmd::kDHead, 90));  // from -45: to +45
  for (int i = 0; i < 3; ++i) run(1.5);
  EXPECT_NEAR(robot.pose().theta, std::numbers::pi / 4, 0.01);
  send(command(cmd::kHead, 180));
  for (int i = 0; i < 3; ++i) run(1.5);
  EXPECT_NEAR(std::abs(robot.pose().theta), std::numbers::pi, 0.01);
}

TEST_F(Motion, EstopHaltsUntilEnableAndShowsInTheFlags) {
  connect();
  send(command(cmd::kVel, 300));
  run(2);
  ASSERT_GT(sips.back().flags & kFlagMotorsEnabled, 0);
  EXPECT_TRUE(sips.back().moving);  // 0x33 while the wheels turn
  send(command(cmd::kEStop, 1));
  run(0.2);
  EXPECT_EQ(robot.speed().v, 0);  // at once, not at TransDecel
  EXPECT_NE(sips.back().flags & kFlagEStop, 0);
  EXPECT_EQ(sips.back().flags & kFlagMotorsEnabled, 0);
  EXPECT_FALSE(sips.back().moving);  // 0x32
  send(command(cmd::kVel, 300));     // ignored while e-stopped
  run(1);
  EXPECT_EQ(robot.speed().v, 0);
  // Not even passed on: a robot whose motors stay enabled through an e-stop (the simulator's
  // firmware) would drive off at it.
  EXPECT_EQ(robot.target().v, 0);
  send(command(cmd::kEnable, 1));  // the release: the VEL sent during the e-stop is gone
  run(1);
  EXPECT_EQ(robot.target().v, 0);
  EXPECT_EQ(robot.speed().v, 0);
  send(command(cmd::kVel, 300));
  run(2);
  EXPECT_EQ(sips.back().flags & kFlagEStop, 0);
  EXPECT_NEAR(robot.speed().v, 0.3, 1e-9);
  send(command(cmd::kStop));
  run(1.2);  // 0.3 m/s at 0.3 m/s^2: 1 s
  EXPECT_FALSE(sips.back().moving);
}

TEST_F(Motion, BumpStallIsOffUntilTheClientAsks) {
  // ARIA's ArCommands.h: BUMPSTALL "Off (default) is 0": a front bump is only reported.
  connect();
  send(command(cmd::kVel, 300));
  run(1.5);
  robot.pressed = {0b00100, 0};
  run(0.2);
  EXPECT_EQ(sips.back().stall_bumpers, 0b00100 << 9);
  EXPECT_NEAR(robot.target().v, 0.3, 1e-12);
}

TEST_F(Motion, StallAndBumperBitsInTheReport) {
  connect();
  send(command(cmd::kBumpStall, 3));
  robot.stall_left = true;
  run(0.2);
  EXPECT_EQ(sips.back().stall_bumpers, kStallLeft);
  robot.stall_left = false;
  robot.stall_right = true;
  run(0.2);
  EXPECT_EQ(sips.back().stall_bumpers, kStallRight);
  robot.stall_right = false;
  // Driving forward, a rear bump changes nothing; a front one stops the robot (BUMPSTALL 3) and
  // registers a stall (ARIA): both stall bits while that bumper is pressed.
  send(command(cmd::kVel, 300));
  run(1.5);
  robot.pressed.rear = 0b00010;
  run(0.2);
  EXPECT_EQ(sips.back().stall_bumpers, 0b00010 << 1);
  EXPECT_NEAR(robot.target().v, 0.3, 1e-12);
  robot.pressed = {0b00100, 0};
  run(0.2);
  EXPECT_EQ(sips.back().stall_bumpers, (0b00100 << 9) | kStallLeft | kStallRight);
  EXPECT_EQ(robot.target().v, 0);
  // Still pressed, the client may back away.
  send(command(cmd::kVel, -100));
  run(0.5);
  EXPECT_NEAR(robot.target().v, -0.1, 1e-12);
  EXPECT_EQ(sips.back().stall_bumpers, (0b00100 << 9) | kStallLeft | kStallRight);
  robot.pressed = {};
  run(0.2);
  EXPECT_EQ(sips.back().stall_bumpers, 0);  // released: no stall
  // BUMPSTALL 0: bumps are reported only.
  robot.pressed = {};
  send(command(cmd::kBumpStall, 0));
  send(command(cmd::kVel, 300));
  run(0.1);
  robot.pressed = {1, 0};
  run(0.2);
  EXPECT_NEAR(robot.target().v, 0.3, 1e-12);
}

TEST_F(Motion, ConfigSaysWhatSonarAndBumpersTheRobotHas) {
  // SensorRobot: 16 discs (8 front in array 1, 8 rear in array 2), no bumpers in its caps.
  connect();
  send(command(cmd::kConfig, 1));
  Receiver r;
  r.feed(out);
  out.clear();
  std::optional<ConfigPacket> c;
  while (auto p = r.next())
    if (auto d = decode_config(*p)) c = d;
  ASSERT_TRUE(c);
  EXPECT_EQ(c->front_sonar, 8);
  EXPECT_EQ(c->rear_sonar, 8);
  EXPECT_EQ(c->front_bumps, 0);
  EXPECT_EQ(c->rear_bumps, 0);
  EXPECT_EQ(c->sonar_cycle, 40);  // ms, the default cycle
  send(command(cmd::kSonarCycle, 20));
  send(command(cmd::kConfig, 1));
  r.feed(out);
  out.clear();
  while (auto p = r.next())
    if (auto d = decode_config(*p)) c = d;
  EXPECT_EQ(c->sonar_cycle, 20);
}

TEST_F(Motion, SonarOneTurnsOnOnlyTheArraysTheRobotHas) {
  // FLAGS bits 1-4 say which arrays fire: SONAR 1 (all arrays) on a 2-array robot is 0x06.
  connect();
  send(command(cmd::kSonar, 0));
  send(command(cmd::kSonar, 1));
  run(0.2);
  EXPECT_EQ(sips.back().flags & 0x1E, 0x06);
}

TEST_F(Motion, MalformedPollingIsLoggedThrottled) {
  connect();
  log.clear();
  for (int i = 0; i < 50; ++i) send(command(cmd::kPolling, 7));  // not a string
  EXPECT_EQ(s.counters().malformed, 50u);
  EXPECT_EQ(log.size(), 10u);  // the first 10, then one per 1000
}

// Per array, the discs fired in order, from a run's SIPs.
std::map<int, std::vector<int>> by_array(const std::vector<MotorReport>& sips) {
  std::map<int, std::vector<int>> a;
  for (const auto& m : sips)
    for (const auto& r : m.sonar) a[r.number / 8].push_back(r.number);
  return a;
}

TEST_F(Motion, SonarFiresOneDiscPerArrayEvery40msInPollingOrder) {
  connect();
  run(3.2);  // 80 cycles of 40 ms
  ASSERT_FALSE(sips.empty());
  EXPECT_EQ(sips.back().flags & 0x1E, 0x06);  // arrays 1 and 2 on
  std::size_t total = 0;
  for (const auto& m : sips) {
    total += m.sonar.size();
    EXPECT_LE(m.sonar.size(), 6u);  // 100 ms holds at most 3 cycles of 2 discs
    for (const auto& r : m.sonar) EXPECT_EQ(r.range, 500 + 100 * r.number);  // mm
  }
  auto a = by_array(sips);
  ASSERT_EQ(a.size(), 2u);
  for (auto& [k, seq] : a) {
    for (std::size_t i = 1; i < seq.size(); ++i)
      EXPECT_EQ(seq[i], k * 8 + (seq[i - 1] - k * 8 + 1) % 8);  // 0..7, 0..7, ...
  }
  EXPECT_NEAR(static_cast<double>(total), 2 * 80, 2 * 3);  // the last SIP's window may lag
  // POLLING: array 1 fires discs 4 and 1 (numbers 5, 2 on the wire), array 2 unchanged.
  send(command(cmd::kPolling, std::string_view("\x05\x02", 2)));
  sips.clear();
  run(1.0);
  auto b = by_array(sips);
  for (int d : b[0]) EXPECT_TRUE(d == 4 || d == 1) << d;
  EXPECT_GT(std::count(b[0].begin(), b[0].end(), 4), 5);
  EXPECT_GT(std::count(b[0].begin(), b[0].end(), 1), 5);
  EXPECT_GT(b[1].size(), 20u);
  // SONAR 0 stops every array; SONAR 1 with bit 2 (array 2) alone turns that one back on.
  send(command(cmd::kSonar, 0));
  run(0.2);
  sips.clear();
  run(1.0);
  EXPECT_TRUE(by_array(sips).empty());
  EXPECT_EQ(sips.back().flags & 0x1E, 0);
  send(command(cmd::kSonar, 1 | (2 << 1)));
  run(0.2);
  sips.clear();
  run(1.0);
  auto c = by_array(sips);
  EXPECT_EQ(c.count(0), 0u);
  EXPECT_GT(c[1].size(), 20u);
  EXPECT_EQ(sips.back().flags & 0x1E, 0x04);
  // SONAR_CYCLE 20: twice the rate.
  send(command(cmd::kSonarCycle, 20));
  run(0.2);
  sips.clear();
  run(2.0);
  EXPECT_NEAR(static_cast<double>(by_array(sips)[1].size()), 100, 3);
}

TEST_F(Motion, PollingWithAnUnknownDiscIsDropped) {
  connect();
  send(command(cmd::kPolling, std::string_view("\x05\x63", 2)));  // 99: no such disc
  EXPECT_EQ(s.counters().malformed, 1u);
  send(command(cmd::kPolling, 7));  // not a string
  EXPECT_EQ(s.counters().malformed, 2u);
}

}  // namespace
}  // namespace tracklab::arcos
