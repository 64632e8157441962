// ArcosBackend driving `tracklab serve`'s world (two Bullet robots in one World, each with the
// profile's firmware) over loopback TCP: the ramp, latency and watchdog seen through the protocol.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "sim/robot/profile.hpp"
#include "sim/serve/served_world.hpp"
#include "tests/hardware/arcos_raw_client.hpp"

namespace tracklab::arcos {
namespace {

struct Served {
  RobotProfile profile =
      load_profile(std::string(TRACKLAB_SOURCE_DIR) + "/robots/pioneer3dx/profile.yaml");
  std::unique_ptr<ServedWorld> world = session::make_served_world(profile, 2, "bullet");
  std::unique_ptr<Server> server;
  std::atomic<bool> quit{false};
  std::thread th;
  int port0 = 0, port1 = 0;
  explicit Served(double speed) {
    ServerOptions o;
    o.speed = speed;
    o.log = [](const std::string&) {};
    server = std::make_unique<Server>(*world, o);
    port0 = server->listen_tcp(0, "127.0.0.1", 0);
    port1 = server->listen_tcp(1, "127.0.0.1", 0);
    th = std::thread([this] { server->run(quit); });
  }
  ~Served() {
    quit = true;
    th.join();
  }
};

ArcosOptions at(int port) {
  ArcosOptions o;
  o.connect = "127.0.0.1:" + std::to_string(port);
  o.print = [](const std::string&) {};
  return o;
}

TEST(ArcosSimE2E, VelMovesTheSimulatedRobotAtTheCommandedSpeed) {
  Served s(2.0);
  ArcosBackend b(at(s.port0));
  b.activate();
  const auto& f = s.profile.firmware;
  EXPECT_NEAR(b.limits().v_max, f.trans_vel_max, 0.0005);  // CONFIG: whole mm/s
  RobotReport r1{}, r2{};
  // 0.3 m/s: latency + 1 s ramp at 0.3 m/s^2, then steady. 40 cycles = 4 s of robot time.
  for (int k = 1; k <= 40; ++k) {
    b.write({0.3, 0});
    b.advance(0.1);
    if (k == 30) r1 = b.read();
    if (k == 40) r2 = b.read();
  }
  // The velocity PID holds the rim speed within a few mm/s of the set-point at steady state.
  EXPECT_NEAR(r2.twist.v, 0.3, 0.01);
  EXPECT_NEAR(r2.odom.x - r1.odom.x, 0.3, 0.01);  // 1 s of robot time at 0.3 m/s
  EXPECT_NEAR(r2.odom.theta, 0, 0.01);
  // Both robots share the world; the second one, never commanded, is still served.
  ArcosBackend other(at(s.port1));
  other.activate();
  other.advance(0.1);
  EXPECT_NEAR(other.read().odom.x, 0, 1e-9);
}

// The served firmware holds the robot to SETV as ARCOS does: a client that writes SETV 200 at
// activate and then asks for 0.5 m/s gets 0.2 m/s (after the 0.3 m/s^2 ramp, 0.67 s, the PID
// within a few mm/s of it). Its stop writes CONFIG's 1000 mm/s back: the next client is offered
// the robot's own TransVelMax and reaches 0.5 m/s.
TEST(ArcosSimE2E, TheServedFirmwareHonoursSetvAndTheNextClientFindsItsOwnLimit) {
  Served s(4.0);
  {
    ArcosOptions o = at(s.port0);
    o.firmware.v_max = 0.2;
    ArcosBackend b(o);
    b.activate();
    for (int k = 0; k < 30; ++k) {
      b.write({0.5, 0});
      b.advance(0.1);
    }
    EXPECT_NEAR(b.read().twist.v, 0.2, 0.01);
  }
  ArcosBackend next(at(s.port0));
  EXPECT_EQ(next.config().trans_vel_max, 1000);
  next.activate();
  for (int k = 0; k < 40; ++k) {
    next.write({0.5, 0});
    next.advance(0.1);
  }
  EXPECT_NEAR(next.read().twist.v, 0.5, 0.01);
}

TEST(ArcosSimE2E, PulsesKeepTheWatchdogFedWhileTheControllerIsIdle) {
  Served s(4.0);
  ArcosBackend b(at(s.port0));
  b.activate();
  for (int k = 0; k < 20; ++k) {
    b.write({0.3, 0});
    b.advance(0.1);
  }
  EXPECT_GT(b.read().twist.v, 0.25);
  // No write() for 2.5 s: advance() sends PULSE, a keep-alive that keeps the set-point.
  for (int k = 0; k < 25; ++k) b.advance(0.1);
  EXPECT_GT(b.read().twist.v, 0.25);
}

// Reports from a silent raw client's session until the robot is at rest; returns the cycle.
int cycles_until_rest(testing::RawClient& c, int limit) {
  for (int k = 1; k <= limit; ++k)
    if (c.sip().vel_left == 0 && k > 5) return k;
  return -1;
}

TEST(ArcosSimE2E, FirmwareWatchdogHaltsASilentClientAndTheNextCommandResumes) {
  Served s(4.0);
  testing::RawClient c(s.port0);
  c.handshake();
  c.send(command(cmd::kVel, 300));
  // Watchdog 2 s after VEL, then the 0.3 m/s^2 ramp down from 0.3 m/s: 1 s, so at rest after
  // about 30 report cycles (+ latency and the speed window, under 5 more).
  int rest = cycles_until_rest(c, 60);
  EXPECT_GE(rest, 29);
  EXPECT_LE(rest, 36);
  c.send(command(cmd::kVel, 300));
  MotorReport m{};
  for (int i = 0; i < 10; ++i) m = c.sip();
  EXPECT_GT(m.vel_left, 100);
}

TEST(ArcosSimE2E, ClientVanishingStopsTheRobotWithinTheWatchdogTime) {
  Served s(4.0);
  {
    testing::RawClient c(s.port0);
    c.handshake();
    c.send(command(cmd::kVel, 300));
    for (int i = 0; i < 15; ++i) c.sip();
  }                                     // gone without a word
  testing::RawClient watcher(s.port0);  // the next client sees the robot at rest already
  watcher.handshake();
  int rest = cycles_until_rest(watcher, 40);
  EXPECT_GT(rest, 0);
  EXPECT_LE(rest, 20);  // well within the 2 s watchdog's 20 cycles
}

}  // namespace
}  // namespace tracklab::arcos
