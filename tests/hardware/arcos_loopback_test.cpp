// ArcosBackend against the ARCOS server over real loopback TCP and a real pty pair, with the
// hand-calculable RampRobot behind the server; faults injected by a byte-mangling TCP proxy.
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "sim/hardware/arcos/units.hpp"
#include "tests/hardware/arcos_raw_client.hpp"
#include "tests/hardware/arcos_test_robot.hpp"
#include "tests/support/wait.hpp"

namespace tracklab::arcos {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;
using tracklab::test::wait_until;

// The server on its own thread; status is read only after stop() joined it.
struct ServerThread {
  testing::RampRobot robot;
  std::vector<std::string> log;
  std::mutex log_m;
  std::unique_ptr<Server> server;
  std::atomic<bool> quit{false};
  std::thread th;
  int port = 0;

  explicit ServerThread(double speed, bool tcp = true) {
    ServerOptions o;
    o.speed = speed;
    o.log = [this](const std::string& m) {
      std::lock_guard l(log_m);
      log.push_back(m);
    };
    server = std::make_unique<Server>(robot, o);
    if (tcp) port = server->listen_tcp(0, "127.0.0.1", 0);
  }
  void start() {
    th = std::thread([this] { server->run(quit); });
  }
  void stop() {
    quit = true;
    if (th.joinable()) th.join();
  }
  ~ServerThread() { stop(); }
  bool logged(const std::string& s) {
    std::lock_guard l(log_m);
    for (auto& m : log)
      if (m.find(s) != std::string::npos) return true;
    return false;
  }
};

ArcosOptions quiet(int port) {
  ArcosOptions o;
  o.connect = "127.0.0.1:" + std::to_string(port);
  o.print = [](const std::string&) {};
  return o;
}

TEST(ArcosLoopback, HandshakeLimitsAndMotionAtTheCommandedSpeed) {
  ServerThread st(1.0);
  st.start();
  ArcosBackend b(quiet(st.port));
  b.activate();
  EXPECT_EQ(b.identity().name, "tracklab");
  EXPECT_EQ(b.identity().robot_class, "Pioneer");
  EXPECT_EQ(b.identity().subclass, "p3dx-sh");
  // CONFIG carries whole mm/s and deg/s: 1000 mm/s, 97 deg/s.
  EXPECT_DOUBLE_EQ(b.limits().v_max, 1.0);
  EXPECT_NEAR(b.limits().w_max, 97 * std::numbers::pi / 180, 1e-12);
  EXPECT_NEAR(b.read().odom.x, 0, 1e-9);  // SETO at connect
  RobotReport at1{}, at2{};
  for (int k = 1; k <= 25; ++k) {
    b.write({0.3, 0});
    b.advance(0.1);
    RobotReport r = b.read();
    EXPECT_NEAR(r.t, 0.1 * k, 1e-9);  // backend time counts report cycles
    if (k == 5) {
      EXPECT_LT(r.twist.v, 0.3 * 0.5 + 0.01);  // still on the 0.3 m/s^2 ramp
    }
    if (k == 15) at1 = r;
    if (k == 25) at2 = r;
  }
  // After the ramp (1 s), 10 report cycles of 0.1 s simulated each: 0.3 m; 2 mm of quantisation.
  EXPECT_NEAR(at2.twist.v, 0.3, 0.0011);
  EXPECT_NEAR(at2.odom.x - at1.odom.x, 0.3, 0.0021);
  EXPECT_NEAR(at2.odom.y, 0, 0.0011);
  EXPECT_TRUE(at2.motors_enabled);
  EXPECT_NEAR(at2.battery, 12.6, 1e-9);
  b.stop();
  EXPECT_TRUE(b.stopped());
  // VEL 0 + CLOSE reach the robot.
  EXPECT_TRUE(wait_until([&] { return st.robot.target().v == 0 && !st.robot.enabled(); }));
}

TEST(ArcosLoopback, CommandsAreClampedToTheLimits) {
  ServerThread st(4.0);
  st.start();
  auto o = quiet(st.port);
  o.v_max = 0.4;
  ArcosBackend b(o);
  b.activate();
  EXPECT_DOUBLE_EQ(b.limits().v_max, 0.4);
  b.write({5.0, -50.0});
  b.advance(0.1);
  EXPECT_TRUE(wait_until([&] { return st.robot.target().v == 0.4; }));
  EXPECT_DOUBLE_EQ(st.robot.target().v, 0.4);
  EXPECT_NEAR(st.robot.target().w, -97 * std::numbers::pi / 180, 1e-9);
}

TEST(ArcosLoopback, ClientsOneAfterAnotherAndASecondOneRefused) {
  ServerThread st(2.0);
  st.start();
  {
    ArcosBackend a(quiet(st.port));
    a.activate();
    auto o = quiet(st.port);
    o.handshake_timeout = 0.3;
    EXPECT_THROW(ArcosBackend second(o), ArcosError);
    a.write({0.1, 0});
    EXPECT_NO_THROW(a.advance(0.2));  // the first client is unaffected
  }
  ArcosBackend next(quiet(st.port));  // after CLOSE, a new client is served
  next.activate();
  next.advance(0.1);
  next.stop();
  st.stop();
  auto s = st.server->status(0);
  EXPECT_EQ(s.clients, 2u);
  EXPECT_GE(s.refused, 1u);
  EXPECT_TRUE(st.logged("a client is already connected"));
}

TEST(ArcosLoopback, WatchdogStopsAfterTwoSecondsOfSilenceAndResumes) {
  ServerThread st(4.0);  // 4x: 2 s of robot time in 0.5 s
  st.start();
  testing::RawClient c(st.port);
  c.handshake();
  c.send(command(cmd::kVel, 300));
  // Count reports (0.1 s of robot time each) from the command on; no further command is sent.
  int cycles = 0;
  int first_slowing = -1, stopped_at = -1;
  int last_speed = 0;
  while (cycles < 45) {
    MotorReport m = c.sip();
    ++cycles;
    if (first_slowing < 0 && last_speed >= 299 && m.vel_left < last_speed) first_slowing = cycles;
    if (first_slowing > 0 && stopped_at < 0 && m.vel_left == 0) stopped_at = cycles;
    last_speed = m.vel_left;
  }
  // Ramp 1 s up, full speed until the 2 s watchdog, then 1 s ramp down: slows in cycle 21 or 22
  // (one cycle of uncertainty in when the command landed), at rest 10 cycles later.
  EXPECT_GE(first_slowing, 20);
  EXPECT_LE(first_slowing, 23);
  EXPECT_GE(stopped_at, first_slowing + 9);
  EXPECT_LE(stopped_at, first_slowing + 11);
  c.send(command(cmd::kVel, 300));  // the next command resumes motion
  MotorReport m{};
  for (int i = 0; i < 5; ++i) m = c.sip();
  EXPECT_GT(m.vel_left, 0);
}

// The server stops the robot the moment it notices the client is gone: the set-point is zero
// when the "closing connection" line is logged, and the robot is braking long before its own 2 s
// watchdog would have done it.
TEST(ArcosLoopback, ClientVanishingStopsTheRobotAtOnce) {
  ServerThread st(4.0);
  st.start();
  double t_gone = 0;
  {
    testing::RawClient c(st.port);
    c.handshake();
    c.send(command(cmd::kVel, 300));
    for (int i = 0; i < 12; ++i) c.sip();  // 1.2 s: at speed
    EXPECT_GT(st.robot.speed().v, 0.25);
    EXPECT_DOUBLE_EQ(st.robot.target().v, 0.3);
    t_gone = st.robot.time();
  }  // socket closed without VEL 0 or CLOSE
  ASSERT_TRUE(wait_until([&] { return st.logged("closing connection"); }, 10s));
  // The drop commanded the stop itself (the robot's own watchdog never touches the set-point).
  EXPECT_TRUE(wait_until([&] { return st.robot.target().v == 0 && st.robot.target().w == 0; }, 1s))
      << "the server dropped the client but left the robot's set-point at " << st.robot.target().v
      << " m/s";
  // At rest one 0.3 m/s^2 ramp (1 s of robot time) after the stop, not 2 s after the last
  // command: the watchdog alone would need until t_gone + 2 + 1 s.
  ASSERT_TRUE(wait_until([&] { return st.robot.speed().v == 0; }, 10s));
  EXPECT_LT(st.robot.time() - t_gone, 2.0);
}

// ~Server (serve's Ctrl-C, SIGTERM, SIGHUP) stops every connected robot before it goes.
TEST(ArcosLoopback, ServerShutdownStopsTheConnectedRobot) {
  ServerThread st(4.0);
  st.start();
  testing::RawClient c(st.port);
  c.handshake();
  c.send(command(cmd::kVel, 300));
  ASSERT_TRUE(wait_until([&] { return st.robot.target().v == 0.3; }, 10s));
  st.stop();
  st.server.reset();
  EXPECT_EQ(st.robot.target().v, 0) << "the server shut down with the robot still commanded";
  EXPECT_TRUE(st.logged("commanded to stop: the server is shutting down"));
}

// HEAD keeps the server re-commanding the turn every 20 ms, which would feed the robot's own
// watchdog for ever: the session's heading mode has a watchdog of its own. VEL 300 then HEAD
// 180 and silence: from the last command, 2 s of driving, then the 1 s ramp down at 0.3 m/s^2;
// at rest by 3.3 s (33 reports), with a few reports' margin before the 45th.
TEST(ArcosLoopback, HeadingModeHasItsOwnWatchdog) {
  ServerThread st(4.0);
  st.start();
  testing::RawClient c(st.port);
  c.handshake();
  c.send(command(cmd::kVel, 300));
  c.send(command(cmd::kHead, 180));
  MotorReport m{};
  int moving_at = -1;
  for (int k = 1; k <= 45; ++k) {
    m = c.sip();
    if (m.vel_left + m.vel_right > 0) moving_at = k;
  }
  EXPECT_GT(moving_at, 15);  // it did drive, as commanded, for a while
  EXPECT_EQ(m.vel_left, 0) << "still driving 4.5 s after the last host command";
  EXPECT_EQ(m.vel_right, 0);
  EXPECT_EQ(st.robot.target().v, 0);
}

// A server that accepts and reads but whose world can be held (no steps: no reports), for the
// client's own report timeout.
struct HeldServer {
  testing::RampRobot robot;
  std::vector<std::string> log;
  std::mutex log_m;
  Server server{robot, [this] {
                  ServerOptions o;
                  o.log = [this](const std::string& m) {
                    std::lock_guard l(log_m);
                    log.push_back(m);
                  };
                  return o;
                }()};
  int port = server.listen_tcp(0, "127.0.0.1", 0);
  std::atomic<bool> hold{false}, quit{false};
  std::thread th{[this] {
    while (!quit) {
      server.poll_io(2ms);
      if (!hold) server.step();  // unpaced: about 10 ms of robot time per 2 ms
    }
  }};
  ~HeldServer() {
    quit = true;
    th.join();
  }
  bool logged(const std::string& s) {
    std::lock_guard l(log_m);
    for (auto& m : log)
      if (m.find(s) != std::string::npos) return true;
    return false;
  }
};

// The client's side of the same promise: reports stop, advance() throws after report_timeout,
// and by then the client has already sent VEL 0, RVEL 0, ENABLE 0 and CLOSE: the robot is
// stopped while the backend object still exists (its destructor would stop it too, later).
TEST(ArcosLoopback, ReportTimeoutStopsTheRobotBeforeTheErrorIsThrown) {
  HeldServer hs;
  auto o = quiet(hs.port);
  o.report_timeout = 0.3;
  ArcosBackend b(o);
  b.activate();
  b.write({0.3, 0});
  b.advance(0.1);
  ASSERT_TRUE(wait_until([&] { return hs.robot.target().v == 0.3; }, 10s));
  ASSERT_TRUE(hs.robot.enabled());
  hs.hold = true;
  EXPECT_THROW(b.advance(0.1), ArcosError);
  EXPECT_TRUE(b.stopped());
  EXPECT_TRUE(wait_until([&] { return hs.robot.target().v == 0 && !hs.robot.enabled(); }, 5s))
      << "the client gave up on the robot without stopping it";
  EXPECT_TRUE(wait_until([&] { return hs.logged("client sent CLOSE"); }, 5s));
}

TEST(ArcosLoopback, ServerSilentOrGoneMakesTheClientStopAndThrow) {
  auto st = std::make_unique<ServerThread>(1.0);
  st->start();
  auto o = quiet(st->port);
  o.report_timeout = 0.3;
  ArcosBackend b(o);
  b.activate();
  b.advance(0.1);
  st->quit = true;  // the server's loop stops: the socket stays, reports stop
  st->th.join();
  auto t0 = std::chrono::steady_clock::now();
  try {
    b.advance(0.1);
    ADD_FAILURE() << "advance returned without reports";
  } catch (const ArcosError& e) {
    EXPECT_NE(std::string(e.what()).find("no motor report"), std::string::npos) << e.what();
  }
  auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, 280ms);
  EXPECT_LT(waited, 1500ms);
  EXPECT_TRUE(b.stopped());
  EXPECT_THROW(b.advance(0.1), ArcosError);
  EXPECT_NO_THROW(b.stop());  // idempotent

  // The server vanishing: its sockets close under a running client.
  auto st2 = std::make_unique<ServerThread>(1.0);
  st2->start();
  ArcosBackend b2(quiet(st2->port));
  b2.activate();
  b2.advance(0.1);
  st2.reset();
  try {
    for (int i = 0; i < 20; ++i) b2.advance(0.1);
    ADD_FAILURE() << "no error after the server vanished";
  } catch (const ArcosError& e) {
    EXPECT_NE(std::string(e.what()).find("lost the robot"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(b2.stopped());
}

// Forwards client<->server, mangling the server-to-client stream after the handshake: flips a
// bit at one offset and drops the byte at another in every 150-byte window.
struct ManglingProxy {
  TcpListener listener{"127.0.0.1", 0};
  int upstream;
  std::atomic<bool> quit{false};
  std::atomic<std::uint64_t> flipped{0}, dropped{0};
  std::thread th;
  explicit ManglingProxy(int up) : upstream(up) {
    th = std::thread([this] { loop(); });
  }
  ~ManglingProxy() {
    quit = true;
    th.join();
  }
  void loop() {
    std::unique_ptr<TcpTransport> down;
    while (!quit && !(down = listener.accept())) std::this_thread::sleep_for(2ms);
    if (!down) return;
    auto up = TcpTransport::connect("127.0.0.1", upstream, 1000ms);
    std::uint64_t offset = 0;
    try {
      while (!quit) {
        std::uint8_t buf[512];
        if (std::size_t n = down->read(buf, 1ms)) up->write(std::span(buf, n));
        std::size_t n = up->read(buf, 1ms);
        Bytes out;
        for (std::size_t i = 0; i < n; ++i, ++offset) {
          std::uint8_t c = buf[i];
          if (offset > 600 && offset % 150 == 7) {
            c ^= 0x10;
            ++flipped;
          }
          if (offset > 600 && offset % 150 == 80) {
            ++dropped;
            continue;
          }
          out.push_back(c);
        }
        if (!out.empty()) down->write(out);
      }
    } catch (const TransportError&) {
    }
  }
};

TEST(ArcosLoopback, CorruptedAndDroppedBytesAreCountedAndTheClientKeepsGoing) {
  ServerThread st(2.0);
  st.start();
  ManglingProxy proxy(st.port);
  ArcosBackend b(quiet(proxy.listener.port()));
  b.activate();
  for (int k = 0; k < 40; ++k) {
    b.write({0.3, 0});
    b.advance(0.1);
  }
  auto s = b.stats();
  EXPECT_GT(proxy.flipped.load(), 0u);
  EXPECT_GT(s.rx.bad_checksum, 0u);
  EXPECT_GT(s.rx.dropped_bytes, 0u);
  EXPECT_GE(s.reports, 40u);
  EXPECT_NEAR(b.read().twist.v, 0.3, 0.0011);  // still driving as commanded
}

TEST(ArcosLoopback, HostileInputDropsTheConnectionNotTheServer) {
  ServerThread st(2.0);
  st.start();
  {
    testing::RawClient c(st.port);
    Bytes junk(6000);
    std::uint32_t x = 12345;
    for (auto& b : junk) {
      x = x * 1664525u + 1013904223u;
      b = static_cast<std::uint8_t>((x >> 24) == 0xFA ? 0 : x >> 24);  // no header at all
    }
    try {
      c.send(junk);
      c.next(1000ms);  // server hangs up
    } catch (const TransportError&) {
    }
  }
  {
    testing::RawClient c(st.port);  // half a packet, oversized COUNT, then vanish
    c.send(Bytes{0xfa, 0xfb, 0xff, 0xfa, 0xfb, 0x06, 0x0b, 0x3b});
  }
  ArcosBackend b(quiet(st.port));  // the server still serves
  b.activate();
  b.write({0.2, 0});
  EXPECT_NO_THROW(b.advance(0.3));
  b.stop();
  st.stop();
  EXPECT_GE(st.server->status(0).dropped, 1u);
  EXPECT_TRUE(st.logged("not an ARCOS client"));
}

TEST(ArcosSerial, BackendOverAPtyPairWithHostBaud) {
  int master = -1, slave = -1;
  char name[128];
  ASSERT_EQ(::openpty(&master, &slave, name, nullptr, nullptr), 0);
  ServerThread st(2.0, false);
  st.server->attach_serial(0, SerialTransport::adopt(master, "pty master"));
  st.start();
  auto o = quiet(0);
  o.serial = name;
  o.host_baud = 38400;
  {
    ArcosBackend b(o);
    b.activate();
    EXPECT_EQ(b.config().auto_baud, 2);  // a serial line offers HOSTBAUD
    EXPECT_EQ(b.identity().subclass, "p3dx-sh");
    for (int k = 0; k < 15; ++k) {
      b.write({0.3, 0});
      b.advance(0.1);
    }
    EXPECT_NEAR(b.read().twist.v, 0.3, 0.0011);
    EXPECT_GT(b.read().odom.x, 0.15);
  }
  // A second session on the same line after CLOSE.
  ArcosBackend again(o);
  again.activate();
  again.advance(0.1);
  again.stop();
  st.stop();
  EXPECT_TRUE(st.logged("38400 baud"));
  EXPECT_EQ(st.server->status(0).clients, 1u);
  ::close(slave);
}

TEST(ArcosDryRun, PrintsDecodedPacketsAndOpensNothing) {
  std::vector<std::string> lines;
  ArcosOptions o;
  o.connect = "127.0.0.1:1";  // nothing listens there: any connection attempt would fail
  o.dry_run = true;
  o.v_max = 0.5;
  o.print = [&](const std::string& s) { lines.push_back(s); };
  ArcosBackend b(o);
  b.activate();
  b.write({0.25, -10 * std::numbers::pi / 180});
  b.write({2.0, 0});  // clamped to 0.5 m/s
  b.advance(0.1);
  EXPECT_NEAR(b.read().t, 0.1, 1e-12);
  b.stop();
  auto has = [&](const std::string& s) {
    for (auto& l : lines)
      if (l.find(s) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(has("would send VEL 250  [fa fb 06 0b 3b fa 00 05 3b]"));
  EXPECT_TRUE(has("would send RVEL -10  [fa fb 06 15 1b 0a 00 1f 1b]"));
  EXPECT_TRUE(has("would send VEL 500"));
  EXPECT_TRUE(has("would send ENABLE 0"));
  EXPECT_TRUE(has("would send CLOSE"));
}

}  // namespace
}  // namespace tracklab::arcos
