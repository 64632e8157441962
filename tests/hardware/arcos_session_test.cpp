// The server's protocol state machine without I/O: bytes in, robot calls and bytes out.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/hardware/arcos/server.hpp"
#include "sim/hardware/arcos/units.hpp"
#include "tests/hardware/arcos_test_robot.hpp"

namespace tracklab::arcos {
namespace {

using Bytes = std::vector<std::uint8_t>;

struct Fixture : ::testing::Test {
  testing::RampRobot robot;
  std::vector<std::string> log;
  Session s{robot, Identity{}, false, [this](const std::string& m) { log.push_back(m); }};
  Bytes out;

  void send(const Bytes& b) { s.receive(b, robot.time(), out); }
  std::vector<Packet> replies() {
    Receiver r;
    r.feed(out);
    out.clear();
    std::vector<Packet> ps;
    while (auto p = r.next()) ps.push_back(*p);
    return ps;
  }
  void connect() {
    send(command(cmd::kSync0));
    send(command(cmd::kSync1));
    send(command(cmd::kSync2));
    send(command(cmd::kOpen));
    out.clear();
  }
  void run(double seconds) {
    for (int i = 0; i < static_cast<int>(seconds / testing::RampRobot::kDt + 0.5); ++i) {
      robot.advance();
      s.tick(robot.time(), out);
    }
  }
};

TEST_F(Fixture, HandshakeEchoesAndIdentifies) {
  send(command(cmd::kSync0));
  EXPECT_EQ(out, (Bytes{0xfa, 0xfb, 0x03, 0x00, 0x00, 0x00}));
  out.clear();
  send(command(cmd::kSync1));
  EXPECT_EQ(out, (Bytes{0xfa, 0xfb, 0x03, 0x01, 0x00, 0x01}));
  out.clear();
  send(command(cmd::kSync2));
  auto p = replies();
  ASSERT_EQ(p.size(), 1u);
  auto id = decode_identity(p[0]);
  ASSERT_TRUE(id);
  EXPECT_EQ(id->name, "tracklab");
  EXPECT_EQ(id->robot_class, "Pioneer");
  EXPECT_EQ(id->subclass, "p3dx-sh");
  EXPECT_FALSE(s.open());
  send(command(cmd::kOpen, 1));  // ARIA's form, with an integer
  EXPECT_TRUE(s.open());
}

TEST_F(Fixture, OutOfSequenceRestartsAtSync0) {
  send(command(cmd::kSync1));  // no SYNC0 yet: no echo
  EXPECT_TRUE(out.empty());
  send(command(cmd::kSync0));
  send(command(cmd::kSync2));  // skipped SYNC1: back to the start
  out.clear();
  send(command(cmd::kSync1));
  EXPECT_TRUE(out.empty());
}

TEST_F(Fixture, ReportsEveryCycleAfterOpen) {
  connect();
  send(command(cmd::kEnable, 1));
  send(command(cmd::kVel, 300));
  run(1.0);
  auto ps = replies();
  ASSERT_EQ(ps.size(), 10u);  // 100 ms cycle over 1 s
  auto m = decode_motor_report(ps.back());
  ASSERT_TRUE(m);
  EXPECT_TRUE(m->moving);
  EXPECT_EQ(m->flags & kFlagMotorsEnabled, kFlagMotorsEnabled);
  // 0.3 m/s^2 for 1 s: v = 0.3 m/s, x = 0.15 m (ramp start is the command time, t = 0).
  EXPECT_NEAR(m->vel_left, 300, 1);
  EXPECT_NEAR(m->vel_right, 300, 1);
  EXPECT_NEAR(m->x, 150, 2);  // 1 mm quantisation + one 10 ms step of Euler at 0.3 m/s
  EXPECT_EQ(m->extras.count, SipExtras::kAll);
  EXPECT_EQ(m->extras.battery_x10, 126);
}

TEST_F(Fixture, MotionCommandsReachTheRobotInSi) {
  connect();
  send(command(cmd::kVel, -250));
  EXPECT_DOUBLE_EQ(robot.target().v, -0.25);
  send(command(cmd::kRVel, 30));
  EXPECT_NEAR(robot.target().w, 30 * std::numbers::pi / 180, 1e-12);
  send(command_vel2(10, 20));  // 0.2 and 0.4 m/s
  EXPECT_NEAR(robot.target().v, 0.3, 1e-12);
  EXPECT_NEAR(robot.target().w, 0.2 / 0.33, 1e-12);
  send(command(cmd::kStop));
  EXPECT_EQ(robot.target().v, 0);
  EXPECT_EQ(robot.target().w, 0);
  send(command(cmd::kSetV, 500));
  EXPECT_DOUBLE_EQ(robot.v_max(), 0.5);
  send(command(cmd::kSetV, 5000));  // above the 1.2 m/s top
  EXPECT_DOUBLE_EQ(robot.v_max(), 1.2);
  send(command(cmd::kEnable, 1));
  EXPECT_TRUE(robot.enabled());
  send(command(cmd::kEStop));
  EXPECT_FALSE(robot.enabled());
}

TEST_F(Fixture, HeadTurnsToTheHeading) {
  connect();
  send(command(cmd::kEnable, 1));
  send(command(cmd::kHead, 90));
  for (int i = 0; i < 3; ++i) {
    run(1.5);
    send(command(cmd::kHead, 90));  // re-sent inside the watchdog, as clients do
  }
  // Braking profile then exp(-2 t) near the target: after 4.5 s well under 0.01 rad, and it
  // never overshoots by more than a step's turn.
  EXPECT_NEAR(robot.pose().theta, std::numbers::pi / 2, 0.01);
  // Silence past the watchdog ends heading mode with a zero set-point.
  send(command(cmd::kDHead, -90));
  run(2.1);
  EXPECT_EQ(robot.target().w, 0);
}

TEST_F(Fixture, UnknownAndMalformedAreDroppedAndLogged) {
  connect();
  int before = robot.commands();
  send(frame(99, Bytes{0x3b, 1, 0}));
  EXPECT_EQ(s.counters().unknown, 1u);
  ASSERT_FALSE(log.empty());
  EXPECT_NE(log.back().find("unknown command 99"), std::string::npos);
  send(command(cmd::kVel, std::string_view("fast")));
  send(frame(cmd::kVel, Bytes{0x3b, 0x10}));  // integer cut short
  EXPECT_EQ(s.counters().malformed, 2u);
  EXPECT_EQ(robot.commands(), before);
  EXPECT_TRUE(out.empty());
}

TEST_F(Fixture, ConfigReplyCarriesTheLimits) {
  connect();
  send(command(cmd::kConfig, 1));
  auto ps = replies();
  ASSERT_EQ(ps.size(), 1u);
  auto c = decode_config(ps[0]);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->trans_vel_max, 1000);
  EXPECT_EQ(c->rot_vel_max, 97);  // 1.7 rad/s = 97.4 deg/s
  EXPECT_EQ(c->trans_vel_top, 1200);
  EXPECT_EQ(c->sip_cycle, 100);
  EXPECT_EQ(c->watchdog, 2000);
  EXPECT_EQ(c->auto_baud, 0);  // TCP: no baud to change
}

TEST_F(Fixture, EncoderPacketsOnRequest) {
  connect();
  send(command(cmd::kEncoder, 1));
  run(0.2);
  int encoders = 0;
  for (auto& p : replies()) encoders += decode_encoder(p).has_value();
  EXPECT_EQ(encoders, 1);  // "once"
}

TEST_F(Fixture, CloseStopsAndEndsTheSession) {
  connect();
  send(command(cmd::kEnable, 1));
  send(command(cmd::kVel, 300));
  send(command(cmd::kClose));
  EXPECT_TRUE(s.closed());
  EXPECT_EQ(robot.target().v, 0);
  EXPECT_FALSE(robot.enabled());
}

}  // namespace
}  // namespace tracklab::arcos

namespace tracklab::arcos {
namespace {

// The commands no other test sent (found by the coverage run): SETA / SETRA change the ramp the
// robot follows, SONAR only the flag, a bad HOSTBAUD code or a negative STEP is dropped, counted
// and logged.
TEST_F(Fixture, AccelerationSonarAndMalformedCommands) {
  connect();
  send(command(cmd::kEnable, 1));
  send(command(cmd::kSetA, 600));  // 0.6 m/s^2: 0.3 m/s reached in 0.5 s, not 1 s
  send(command(cmd::kSetA, 0));    // zero would freeze the profile: ignored
  send(command(cmd::kVel, 300));
  run(0.25);
  EXPECT_NEAR(robot.speed().v, 0.15, 0.0061);  // 0.6 m/s^2 x 0.25 s, one 10 ms step of lag
  run(0.3);
  EXPECT_NEAR(robot.speed().v, 0.3, 1e-9);
  send(command(cmd::kSetA, -150));  // negative: the deceleration, 0.15 m/s^2
  send(command(cmd::kVel, 0));
  run(1.0);
  EXPECT_NEAR(robot.speed().v, 0.15, 0.0031);  // 0.3 - 0.15 m/s^2 x 1 s
  send(command(cmd::kSonar, 1));
  out.clear();
  run(0.2);
  // FLAGS bits 1-4 say which sonar arrays fire; this robot has none (caps().sonars = 0), so
  // SONAR 1 turns none on (a P3-DX with its two arrays shows 0x06: arcos_motion_test).
  int reports = 0;
  for (const Packet& p : replies())
    if (auto m = decode_motor_report(p)) {
      ++reports;
      EXPECT_EQ(m->flags & 0x1E, 0) << m->flags;
    }
  EXPECT_GE(reports, 1);
  const auto before = s.counters().malformed;
  send(command(cmd::kHostBaud, 99));
  send(command(cmd::kStep, -1));
  EXPECT_EQ(s.counters().malformed, before + 2);
  bool logged = false;
  for (const auto& m : log) logged = logged || m.find("dropped HOSTBAUD 99") != std::string::npos;
  EXPECT_TRUE(logged);
}

// SETRV caps the turn rate (an RVEL above it is held at it, CONFIG reports it), never above
// RotVelTop; SETRVDIR and BATTERYINFO are accepted (commands, not unknown ones) and, as every
// command does, feed the watchdog: VEL 300, then one of them every 1.5 s, still at speed at
// 4.5 s, where the 2 s watchdog would have stopped the robot by 3 s.
TEST_F(Fixture, SetrvCapsTheTurnAndAcceptedCommandsFeedTheWatchdog) {
  connect();
  send(command(cmd::kEnable, 1));
  send(command(cmd::kSetRv, 30));
  send(command(cmd::kRVel, 90));
  EXPECT_NEAR(robot.target().w, 30 * std::numbers::pi / 180, 1e-12);
  auto rot_vel_max = [&] {
    out.clear();
    send(command(cmd::kConfig, 1));
    auto ps = replies();
    auto c = ps.size() == 1 ? decode_config(ps[0]) : std::nullopt;
    return c ? c->rot_vel_max : -1;
  };
  EXPECT_EQ(rot_vel_max(), 30);
  send(command(cmd::kSetRv, 1000));  // above RotVelTop, 5 rad/s = 286.5 deg/s
  EXPECT_EQ(rot_vel_max(), 286);
  send(command(cmd::kRVel, 0));
  send(command(cmd::kVel, 300));
  const auto before = s.counters();
  run(1.5);
  send(command(cmd::kSetRvDir, 1));
  run(1.5);
  send(command(cmd::kBatteryInfo, 0));
  run(1.5);
  EXPECT_EQ(s.counters().commands, before.commands + 2);
  EXPECT_EQ(s.counters().unknown, before.unknown);
  EXPECT_NEAR(robot.speed().v, 0.3, 1e-9);
}

// Server options out of range are refused when the server is made, naming the option.
TEST(ArcosServerOptions, BadOptionsAreRefused) {
  testing::RampRobot robot;
  auto refused = [&](ServerOptions o, const std::string& what) {
    try {
      Server s(robot, o);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  ServerOptions o;
  o.speed = 0;
  refused(o, "--speed");
  o = {};
  o.handshake_timeout = -1;
  refused(o, "--handshake-timeout");
  o = {};
  o.idle_timeout = std::nan("");
  refused(o, "--idle-timeout");
  o = {};
  o.max_queue = 100;
  refused(o, "at least 1024 bytes");
}

}  // namespace
}  // namespace tracklab::arcos
