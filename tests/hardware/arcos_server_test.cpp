// A served world no client can stall or hold: a client that floods requests and never reads, a
// slow reader, a silent client and one stopped mid-packet each lose their own robot, while a
// well-behaved client on another robot keeps its 100 ms report cycle. Then lockstep serving.
// Waits are on conditions under generous deadlines; times measured here are printed (and
// recorded as test properties) for the README.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "sim/hardware/arcos/units.hpp"
#include "tests/hardware/arcos_raw_client.hpp"
#include "tests/hardware/arcos_test_robot.hpp"

namespace tracklab::arcos {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using Bytes = std::vector<std::uint8_t>;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Polls `pred` every 2 ms until it holds or `limit` passes; whether it held.
template <class Pred>
bool wait_until(Pred pred, std::chrono::milliseconds limit) {
  const auto end = Clock::now() + limit;
  while (!pred()) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(2ms);
  }
  return true;
}

// A RampWorld of n robots served on its own thread, every robot on a kernel-chosen port. The log
// keeps each line's arrival time so a test can tell when the server acted.
struct Served {
  testing::RampWorld world;
  std::unique_ptr<Server> server;
  std::atomic<bool> quit{false};
  std::thread th;
  std::vector<int> ports;
  std::mutex m;
  std::vector<std::pair<Clock::time_point, std::string>> log;

  Served(int robots, ServerOptions o) : world(robots) {
    o.log = [this](const std::string& s) {
      std::lock_guard l(m);
      log.emplace_back(Clock::now(), s);
    };
    server = std::make_unique<Server>(world, o);
    for (int i = 0; i < robots; ++i) ports.push_back(server->listen_tcp(i, "127.0.0.1", 0));
    th = std::thread([this] { server->run(quit); });
  }
  ~Served() {
    stop();
    server.reset();  // ~Server logs, and the log is declared after it
  }
  void stop() {
    quit = true;
    if (th.joinable()) th.join();
  }
  // When a line containing `s` was logged, if it was.
  std::optional<Clock::time_point> logged(const std::string& s) {
    std::lock_guard l(m);
    for (auto& [t, line] : log)
      if (line.find(s) != std::string::npos) return t;
    return std::nullopt;
  }
  std::optional<Clock::time_point> wait_logged(const std::string& s, std::chrono::milliseconds d) {
    std::optional<Clock::time_point> t;
    wait_until([&] { return (t = logged(s)).has_value(); }, d);
    return t;
  }
};

ArcosOptions quiet(int port) {
  ArcosOptions o;
  o.connect = "127.0.0.1:" + std::to_string(port);
  o.print = [](const std::string&) {};
  return o;
}

// `tracklab run --backend arcos` as the issue has it: VEL and RVEL every cycle, a report every
// 100 ms, and ArcosError after 500 ms without one. Records the worst gap between reports.
struct GoodClient {
  std::atomic<bool> quit{false};
  std::atomic<int> reports{0};
  std::atomic<double> worst_gap{0};  // s of wall clock between two reports
  std::atomic<bool> failed{false};
  std::mutex m;
  std::string error;
  std::thread th;

  explicit GoodClient(int port) {
    th = std::thread([this, port] {
      try {
        ArcosBackend b(quiet(port));
        b.activate();
        auto last = Clock::now();
        while (!quit) {
          b.write({0.1, 0});
          b.advance(0.1);
          const auto now = Clock::now();
          worst_gap = std::max(worst_gap.load(), std::chrono::duration<double>(now - last).count());
          last = now;
          ++reports;
        }
      } catch (const std::exception& e) {
        std::lock_guard l(m);
        error = e.what();
        failed = true;
      }
    });
  }
  ~GoodClient() { finish(); }
  void finish() {
    quit = true;
    if (th.joinable()) th.join();
  }
  bool started() {
    return wait_until([&] { return reports >= 3; }, 10s);
  }
};

// A raw TCP client with a small receive buffer, so what it does not read backs up quickly.
std::unique_ptr<TcpTransport> connect_small(int port, int rcvbuf) {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    throw std::runtime_error("connect failed");
  }
  return TcpTransport::adopt(fd, "test client");
}

// SYNC0-2 answered, then OPEN and ENABLE: what every client does first.
void handshake(Transport& t) {
  Receiver rx;
  for (std::uint8_t s = 0; s < 3; ++s) {
    t.write(command(s));
    std::optional<Packet> p;
    const auto end = Clock::now() + 2s;
    while (!(p = rx.next()) && Clock::now() < end) {
      std::uint8_t buf[256];
      rx.feed(std::span(buf, t.read(buf, 20ms)));
    }
    ASSERT_TRUE(p) << "no reply to SYNC" << int(s);
    ASSERT_EQ(p->id(), s);
  }
  t.write(command(cmd::kOpen));
  t.write(command(cmd::kEnable, 1));
}

// Whether the server has closed this connection (EOF or reset on read), reading what it sends.
bool closed_by_server(Transport& t) {
  try {
    std::uint8_t buf[4096];
    t.read(buf, 5ms);
    return false;
  } catch (const TransportError&) {
    return true;
  }
}

void report(const char* what, double value) {
  std::printf("[ measured ] %s: %.3f\n", what, value);
  ::testing::Test::RecordProperty(what, std::to_string(value));
}

// The issue as filed: a client completes the handshake, then sends CONFIG twenty times every
// 5 ms and never reads. Before: the server's blocking write froze the world for 500 ms and the
// good client on the other robot failed with "no motor report ... for 500 ms".
TEST(ArcosServer, ClientThatNeverReadsIsDroppedAndTheOtherRobotKeepsItsCycle) {
  Served s(2, ServerOptions{});
  GoodClient good(s.ports[1]);
  ASSERT_TRUE(good.started());

  auto flood = TcpTransport::connect("127.0.0.1", s.ports[0], 1000ms);
  handshake(*flood);
  flood->write(command(cmd::kVel, 300));
  ASSERT_TRUE(wait_until([&] { return s.world.ramp(0).target().v > 0.29; }, 5s));
  const Bytes config = command(cmd::kConfig, 1);
  ASSERT_EQ(config, (Bytes{0xfa, 0xfb, 0x06, 0x12, 0x3b, 0x01, 0x00, 0x13, 0x3b}));
  Bytes burst;
  for (int i = 0; i < 20; ++i) burst.insert(burst.end(), config.begin(), config.end());
  const auto t0 = Clock::now();
  bool cut_off = false;
  while (!cut_off && seconds_since(t0) < 30) {
    try {
      flood->write(burst, 1000ms);
    } catch (const TransportError&) {
      cut_off = true;  // reset by the server
    }
    std::this_thread::sleep_for(5ms);
    if (s.logged("robot 0 (port " + std::to_string(s.ports[0]) + "): closing connection"))
      cut_off = true;
  }
  auto dropped_at = s.wait_logged("client is not reading", 5s);
  EXPECT_TRUE(dropped_at) << "the flooding client was not dropped for not reading";
  if (dropped_at)
    report("non-reading client dropped after [s]",
           std::chrono::duration<double>(*dropped_at - t0).count());
  // Its robot was stopped when it was dropped, not 2 s later by the watchdog.
  EXPECT_TRUE(wait_until([&] { return s.world.ramp(0).target().v == 0; }, 1s));

  // The good client goes on for a while after the drop too.
  const int before = good.reports;
  wait_until([&] { return good.reports >= before + 10 || good.failed; }, 10s);
  good.finish();
  s.stop();
  EXPECT_EQ(good.error, "");
  report("worst report gap of the good client while another did not read [s]", good.worst_gap);
  // 0.5 s is the client's own report timeout, the failure the issue saw.
  EXPECT_LT(good.worst_gap, 0.5);
  const auto st0 = s.server->status(0), st1 = s.server->status(1);
  EXPECT_EQ(st0.overflowed, 1u);
  EXPECT_EQ(st1.overflowed, 0u);
  EXPECT_EQ(st1.clients, 1u);
  // The bound held: the queue never grew past it by more than one read's replies (4096 bytes
  // hold at most 455 CONFIG requests of 9 bytes, each answered by a 118-byte CONFIG packet) and
  // one report (41 + 14 bytes).
  EXPECT_GT(st0.queue_peak, ServerOptions{}.max_queue);
  EXPECT_LE(st0.queue_peak, ServerOptions{}.max_queue + 455 * 118 + 55);
}

// One slow reader that reads enough stays; one that reads too little for what it asks is dropped
// when its queue is full; neither slows the good client on the third robot.
TEST(ArcosServer, SlowReadersKeepUpWithinTheirQueueOrAreDropped) {
  Served s(3, ServerOptions{});
  GoodClient good(s.ports[2]);
  ASSERT_TRUE(good.started());

  // Keeps up: the report stream is 10 SIPs of under 60 bytes a second; it takes 512 bytes every
  // 300 ms, three times that.
  auto keeps_up = connect_small(s.ports[0], 4096);
  handshake(*keeps_up);
  // Falls behind: asks for 200 CONFIG packets a second (about 20 kB/s) and takes 256 bytes
  // every 200 ms, 1.3 kB/s.
  auto behind = connect_small(s.ports[1], 4096);
  handshake(*behind);
  const Bytes config = command(cmd::kConfig, 1);
  Bytes ten;
  for (int i = 0; i < 10; ++i) ten.insert(ten.end(), config.begin(), config.end());

  const auto t0 = Clock::now();
  bool behind_gone = false, keeps_up_gone = false;
  int tick = 0;
  while (seconds_since(t0) < 30 && !(behind_gone && seconds_since(t0) > 3)) {
    std::this_thread::sleep_for(50ms);
    ++tick;
    std::uint8_t buf[512];
    try {
      if (!behind_gone) {
        behind->write(ten, 1000ms);
        if (tick % 4 == 0) behind->read(std::span(buf, 256), 0ms);
      }
    } catch (const TransportError&) {
      behind_gone = true;
    }
    behind_gone = behind_gone || s.logged("robot 1 (port " + std::to_string(s.ports[1]) +
                                          "): closing connection: client is not reading");
    try {
      if (tick % 6 == 0) {
        keeps_up->read(std::span(buf, 512), 0ms);
        keeps_up->write(command(cmd::kPulse));
      }
    } catch (const TransportError&) {
      keeps_up_gone = true;
    }
  }
  EXPECT_TRUE(behind_gone) << "the client that fell behind was never dropped";
  if (auto t = s.logged("client is not reading"))
    report("slow reader dropped after [s]", std::chrono::duration<double>(*t - t0).count());
  EXPECT_FALSE(keeps_up_gone);
  good.finish();
  s.stop();
  EXPECT_EQ(good.error, "");
  report("worst report gap of the good client beside slow readers [s]", good.worst_gap);
  EXPECT_LT(good.worst_gap, 0.5);
  EXPECT_EQ(s.server->status(0).overflowed, 0u);
  EXPECT_TRUE(s.server->status(0).connected);
  EXPECT_LE(s.server->status(0).queue_peak, ServerOptions{}.max_queue);
  EXPECT_EQ(s.server->status(1).overflowed, 1u);
}

// How long until the server closes a client that connected and then sent `first` (perhaps
// nothing, perhaps a packet cut short) and nothing more; the good client on robot 1 watches.
struct SilenceCase {
  const char* name;
  bool open_first;  // handshake and OPEN before falling silent
  Bytes last;       // sent last of all (e.g. half a packet)
};

TEST(ArcosServer, SilentOrHalfOpenClientsLoseTheRobotAfterTheirDeadline) {
  ServerOptions o;
  o.handshake_timeout = 0.5;  // short ones for the test; the defaults are 5 s and 8 s
  o.idle_timeout = 0.8;
  Served s(2, o);
  GoodClient good(s.ports[1]);
  ASSERT_TRUE(good.started());
  const SilenceCase cases[] = {
      {"silent from connect", false, {}},
      {"stopped mid-handshake", false, {0xfa, 0xfb, 0x03, 0x00, 0x00, 0x00, 0xfa, 0xfb, 0x03}},
      {"open, then silent", true, {}},
      {"open, then stopped mid-packet", true, {0xfa, 0xfb, 0x06, 0x0b, 0x3b}},
  };
  int closed = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    auto t = TcpTransport::connect("127.0.0.1", s.ports[0], 1000ms);
    auto t0 = Clock::now();
    double deadline = o.handshake_timeout;
    if (c.open_first) {
      handshake(*t);
      t->write(command(cmd::kVel, 200));
      ASSERT_TRUE(wait_until([&] { return s.world.ramp(0).target().v > 0.19; }, 5s));
      t0 = Clock::now();  // the last valid packet has arrived by now
      deadline = o.idle_timeout;
    }
    if (!c.last.empty()) t->write(c.last);
    // Meanwhile the robot is taken: a newcomer is refused.
    {
      auto other = TcpTransport::connect("127.0.0.1", s.ports[0], 1000ms);
      EXPECT_TRUE(wait_until([&] { return closed_by_server(*other); }, 5s));
    }
    ASSERT_TRUE(wait_until([&] { return closed_by_server(*t); }, 10s)) << "never closed";
    const double took = seconds_since(t0);
    ++closed;
    report((std::string(c.name) + ": closed after [s]").c_str(), took);
    // Not before its deadline; after it within the poll's 10 ms and 3 s of scheduling slack (a
    // loaded machine).
    EXPECT_GE(took, deadline - 0.02);
    EXPECT_LT(took, deadline + 3.0);
    // Closing stops the robot.
    EXPECT_TRUE(wait_until([&] { return s.world.ramp(0).target().v == 0; }, 1s));
  }
  // The robot is free for the next client.
  ArcosBackend next(quiet(s.ports[0]));
  next.activate();
  next.advance(0.1);
  next.stop();
  good.finish();
  s.stop();
  EXPECT_EQ(good.error, "");
  report("worst report gap of the good client beside silent clients [s]", good.worst_gap);
  EXPECT_LT(good.worst_gap, 0.5);
  EXPECT_EQ(s.server->status(0).timed_out, static_cast<std::uint64_t>(closed));
  EXPECT_GE(s.server->status(0).refused, static_cast<std::uint64_t>(closed));
  EXPECT_TRUE(s.logged("no handshake (SYNC0-2, OPEN) within 0.5 s"));
  EXPECT_TRUE(s.logged("no valid packet for 0.8 s"));
}

// The default deadlines, on a clock the test turns by hand: no waiting, no machine speed.
TEST(ArcosServer, DefaultDeadlinesOnAHandTurnedClock) {
  testing::RampWorld world(1);
  Clock::time_point now{};  // the fake wall clock
  ServerOptions o;
  o.clock = [&] { return now; };
  o.log = [](const std::string&) {};
  EXPECT_DOUBLE_EQ(o.handshake_timeout, 5.0);
  EXPECT_DOUBLE_EQ(o.idle_timeout, 8.0);
  Server server(world, o);
  const int port = server.listen_tcp(0, "127.0.0.1", 0);
  auto poll_until = [&](auto pred) {
    for (int i = 0; i < 500 && !pred(); ++i) server.poll_io(2ms);
    return pred();
  };
  auto c = TcpTransport::connect("127.0.0.1", port, 1000ms);
  ASSERT_TRUE(poll_until([&] { return server.status(0).connected; }));
  now += 4900ms;
  server.poll_io(0ms);
  EXPECT_TRUE(server.status(0).connected);  // 4.9 s: still may handshake
  now += 200ms;
  server.poll_io(0ms);
  EXPECT_FALSE(server.status(0).connected);  // 5.1 s: gone
  EXPECT_EQ(server.status(0).timed_out, 1u);

  // Open, then a PULSE every 7.9 s keeps it; 8 s of nothing closes it.
  auto d = TcpTransport::connect("127.0.0.1", port, 1000ms);
  ASSERT_TRUE(poll_until([&] { return server.status(0).connected; }));
  for (std::uint8_t sync = 0; sync < 3; ++sync) d->write(command(sync));
  d->write(command(cmd::kOpen));
  ASSERT_TRUE(poll_until([&] { return server.status(0).counters.commands >= 4; }));
  for (int k = 0; k < 3; ++k) {
    now += 7900ms;
    const auto n = server.status(0).counters.commands;
    d->write(command(cmd::kPulse));
    ASSERT_TRUE(poll_until([&] { return server.status(0).counters.commands > n; }));
    EXPECT_TRUE(server.status(0).connected);
  }
  now += 7999ms;
  server.poll_io(0ms);
  EXPECT_TRUE(server.status(0).connected);
  now += 2ms;
  server.poll_io(0ms);
  EXPECT_FALSE(server.status(0).connected);
  EXPECT_EQ(server.status(0).timed_out, 2u);
}

// ------------------------------------------------------------------------------------------------
// Lockstep: `serve --lockstep` and the client's STEP.

TEST(ArcosLockstep, SessionHoldsTheWorldUntilItsReportsAreAskedFor) {
  testing::RampRobot robot;
  Session s(robot, Identity{}, false, nullptr);
  Bytes out;
  for (std::uint8_t sync = 0; sync < 3; ++sync) s.receive(command(sync), 0, out);
  s.receive(command(cmd::kStep, 0), 0, out);
  EXPECT_FALSE(s.lockstep());  // not allowed: STEP ignored, the session is an ordinary one
  EXPECT_FALSE(s.holds_world());

  Session l(robot, Identity{}, false, nullptr);
  l.allow_lockstep(true);
  for (std::uint8_t sync = 0; sync < 3; ++sync) l.receive(command(sync), 0, out);
  l.receive(command(cmd::kStep, 0), 0, out);
  EXPECT_TRUE(l.lockstep());
  EXPECT_TRUE(l.holds_world());  // not open yet
  l.receive(command(cmd::kOpen), 0, out);
  EXPECT_TRUE(l.holds_world());  // open, no report asked for
  l.receive(command(cmd::kStep, 2), 0, out);
  int steps = 0;
  while (!l.holds_world() && steps < 1000) {
    robot.advance();
    l.tick(robot.time(), out);
    ++steps;
  }
  // Two reports of 0.1 s at 0.01 s a step: the world held after exactly 20 steps.
  EXPECT_EQ(steps, 20);
  EXPECT_EQ(l.counters().reports, 2u);
}

// STEP 0 in an open lockstep session: the report of this instant, at once, without a step (a
// lockstep client's t = 0 is where the robot was placed, as a direct simulation's is). It counts
// as asked for, so the world stays held and a later STEP 1 still runs one full cycle.
TEST(ArcosLockstep, StepZeroWhenOpenSendsThisInstantsReportAtOnce) {
  testing::RampRobot robot;
  Session l(robot, Identity{}, false, nullptr);
  l.allow_lockstep(true);
  Bytes out;
  for (std::uint8_t sync = 0; sync < 3; ++sync) l.receive(command(sync), 0, out);
  l.receive(command(cmd::kStep, 0), 0, out);  // before OPEN: lockstep on, nothing to report
  l.receive(command(cmd::kOpen), 0, out);
  out.clear();
  l.receive(command(cmd::kStep, 0), 0, out);
  EXPECT_EQ(l.counters().reports, 1u);
  EXPECT_TRUE(l.holds_world());
  Receiver rx;
  rx.feed(out);
  auto p = rx.next();
  ASSERT_TRUE(p);
  auto m = decode_motor_report(*p);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->x, 0);  // the robot where it started: nothing has moved
  EXPECT_EQ(m->vel_left, 0);
  EXPECT_FALSE(rx.next());  // one packet
  l.receive(command(cmd::kStep, 1), 0, out);
  int steps = 0;
  while (!l.holds_world() && steps < 1000) {
    robot.advance();
    l.tick(robot.time(), out);
    ++steps;
  }
  EXPECT_EQ(steps, 10);  // one 0.1 s report at 0.01 s a step
  EXPECT_EQ(l.counters().reports, 2u);
}

// In lockstep the report sequence is a function of the commands alone: VEL 300 at a report,
// 0.3 m/s^2 from there, so report k after it says 30 k mm/s exactly, at any pace and load. The
// VEL goes before the first STEP, or after report `vel_after` has been read.
std::vector<MotorReport> lockstep_run(double speed, int vel_after = 0) {
  testing::RampRobot robot;
  ServerOptions o;
  o.speed = speed;
  o.lockstep = true;
  o.log = [](const std::string&) {};
  Server server(robot, o);
  const int port = server.listen_tcp(0, "127.0.0.1", 0);
  std::atomic<bool> quit{false};
  std::thread th([&] { server.run(quit); });
  std::vector<MotorReport> got;
  {
    testing::RawClient c(port);
    for (std::uint8_t sync = 0; sync < 3; ++sync) {
      c.send(command(sync));
      auto p = c.next(2000ms);
      EXPECT_TRUE(p && p->id() == sync);
    }
    c.send(command(cmd::kStep, 0));
    c.send(command(cmd::kOpen));
    c.send(command(cmd::kEnable, 1));
    if (vel_after == 0) c.send(command(cmd::kVel, 300));
    for (int k = 1; k <= 15; ++k) {
      c.send(command(cmd::kStep, 1));
      got.push_back(c.sip());
      if (k == vel_after) c.send(command(cmd::kVel, 300));
    }
  }
  quit = true;
  th.join();
  return got;
}

TEST(ArcosLockstep, ReportsFollowFromTheCommandsAloneAtAnyPace) {
  const auto fast = lockstep_run(1000.0);
  const auto paced = lockstep_run(4.0);
  ASSERT_EQ(fast.size(), 15u);
  ASSERT_EQ(paced.size(), 15u);
  for (int k = 0; k < 15; ++k) {
    SCOPED_TRACE(k);
    // Ramp 0.003 m/s per 10 ms step, 0.03 m/s per report, capped at 0.3 m/s after 10 reports.
    const int expect = std::min(30 * (k + 1), 300);
    EXPECT_NEAR(fast[k].vel_left, expect, 1);  // 1 mm/s: the wire's rounding of 30 k
    EXPECT_EQ(fast[k].vel_left, paced[k].vel_left);
    EXPECT_EQ(fast[k].x, paced[k].x);
  }
}

// The world waits at each report a STEP client asked for, so a command it sends after reading
// report k acts from there, however fast the server may run: at 10^6 x, without the hold, the
// world would run up to 10 s of robot time between two reads of the socket and the command land
// reports later (above, every command precedes the first STEP: that alone shows no hold, and at
// 1000x a quick client may keep up by luck). VEL 300 after report 5: reports 1-5 at rest, then
// 30, 60, ... mm/s.
TEST(ArcosLockstep, ACommandBetweenReportsActsFromTheNextStepAtAnyPace) {
  const auto got = lockstep_run(1e6, 5);
  ASSERT_EQ(got.size(), 15u);
  for (int k = 1; k <= 15; ++k) {
    SCOPED_TRACE(k);
    EXPECT_NEAR(got[k - 1].vel_left, k <= 5 ? 0 : std::min(30 * (k - 5), 300), 1);
  }
}

TEST(ArcosLockstep, AClientThatDoesNotOptInIsServedAsUsual) {
  testing::RampRobot robot;
  ServerOptions o;
  o.speed = 4.0;
  o.lockstep = true;
  o.log = [](const std::string&) {};
  Server server(robot, o);
  EXPECT_FALSE(server.can_step());  // nobody open: the world waits
  const int port = server.listen_tcp(0, "127.0.0.1", 0);
  std::atomic<bool> quit{false};
  std::thread th([&] { server.run(quit); });
  {
    ArcosBackend b(quiet(port));  // an ARIA-like client: no STEP ever
    b.activate();
    for (int k = 0; k < 5; ++k) {
      b.write({0.2, 0});
      b.advance(0.1);
    }
    EXPECT_NEAR(b.read().t, 0.5, 1e-9);
  }
  quit = true;
  th.join();
}

// The other way round: the client asks for lockstep from a server (or robot) without it. The
// STEP commands are ignored, once logged, and the run goes on at the server's pace.
TEST(ArcosLockstep, ALockstepClientOnAnOrdinaryServerRunsAtItsPace) {
  testing::RampRobot robot;
  ServerOptions o;
  o.speed = 4.0;
  std::vector<std::string> log;
  std::mutex m;
  o.log = [&](const std::string& s) {
    std::lock_guard l(m);
    log.push_back(s);
  };
  Server server(robot, o);
  EXPECT_TRUE(server.can_step());
  const int port = server.listen_tcp(0, "127.0.0.1", 0);
  std::atomic<bool> quit{false};
  std::thread th([&] { server.run(quit); });
  {
    auto opt = quiet(port);
    opt.lockstep = true;
    ArcosBackend b(opt);
    b.activate();
    for (int k = 0; k < 5; ++k) {
      b.write({0.2, 0});
      b.advance(0.1);
    }
    EXPECT_NEAR(b.read().t, 0.5, 1e-9);
  }
  quit = true;
  th.join();
  EXPECT_EQ(std::count_if(log.begin(), log.end(),
                          [](const std::string& s) {
                            return s.find("ignored STEP: this server runs without --lockstep") !=
                                   std::string::npos;
                          }),
            1);
}

// Two lockstep clients on a hand-turned clock: robot 0's turns lockstep and opens, then only
// PULSEs (it never asks for a report), holding the world; robot 1's is open and waits, silent.
// The holder is let go once it has held the world for lockstep_hold while robot 1 waited, and
// robot 1's silence while the world was held is not counted against its idle deadline.
TEST(ArcosLockstep, AHoldIsBoundedAndTheWaitingClientKeepsItsRobot) {
  for (const double hold : {0.3, 100.0}) {
    SCOPED_TRACE(hold);
    testing::RampWorld world(2);
    Clock::time_point now{};
    ServerOptions o;
    o.clock = [&] { return now; };
    o.log = [](const std::string&) {};
    o.lockstep = true;
    o.lockstep_hold = hold;
    EXPECT_DOUBLE_EQ(ServerOptions{}.lockstep_hold, 0.3);
    Server server(world, o);
    const int p0 = server.listen_tcp(0, "127.0.0.1", 0), p1 = server.listen_tcp(1, "127.0.0.1", 0);
    auto poll_until = [&](auto pred) {
      for (int i = 0; i < 500 && !pred(); ++i) server.poll_io(2ms);
      return pred();
    };
    auto holder = TcpTransport::connect("127.0.0.1", p0, 1000ms);
    auto waiter = TcpTransport::connect("127.0.0.1", p1, 1000ms);
    ASSERT_TRUE(
        poll_until([&] { return server.status(0).connected && server.status(1).connected; }));
    for (std::uint8_t sync = 0; sync < 3; ++sync) {
      holder->write(command(sync));
      waiter->write(command(sync));
    }
    holder->write(command(cmd::kStep, 0));
    holder->write(command(cmd::kOpen));
    waiter->write(command(cmd::kOpen));
    ASSERT_TRUE(poll_until([&] {
      return server.status(0).counters.commands >= 5 && server.status(1).counters.commands >= 4;
    }));
    EXPECT_FALSE(server.can_step());  // held by robot 0's client
    // 9 s in 0.1 s steps, the holder PULSEing at each: past the waiter's 8 s idle deadline.
    bool let_go_at_limit = false;
    for (int k = 1; k <= 90 && server.status(0).connected; ++k) {
      now += 100ms;
      holder->write(command(cmd::kPulse));
      const auto n = server.status(0).counters.commands;
      poll_until(
          [&] { return !server.status(0).connected || server.status(0).counters.commands > n; });
      server.poll_io(0ms);
      if (!server.status(0).connected)
        let_go_at_limit = k * 0.1 >= hold - 1e-9 && k * 0.1 < hold + 0.1 + 1e-9;
    }
    EXPECT_TRUE(server.status(1).connected) << "the waiting client was dropped";
    if (hold < 1) {
      EXPECT_FALSE(server.status(0).connected) << "the hold was never let go";
      EXPECT_TRUE(let_go_at_limit);
      EXPECT_TRUE(server.can_step());  // the waiter's world runs again
    } else {
      EXPECT_TRUE(server.status(0).connected);
    }
  }
}

// A loop that comes back late (a slow controller) acts on the newest report, not the oldest one
// waiting: away 0.55 s at the server's 1x pace and 0.1 s report cycle, about five reports have
// come meanwhile; advance(0.1) takes them all, and the robot's clock in read() has moved on by
// them, rather than acting on one 0.4 s old.
TEST(ArcosBackendLag, ALateLoopActsOnTheNewestReportAndCountsTheSkipped) {
  testing::RampRobot robot;
  ServerOptions o;
  o.log = [](const std::string&) {};
  Server server(robot, o);
  const int port = server.listen_tcp(0, "127.0.0.1", 0);
  std::atomic<bool> quit{false};
  std::thread th([&] { server.run(quit); });
  {
    ArcosBackend b(quiet(port));
    b.activate();
    b.write({0.2, 0});
    b.advance(0.1);
    const double t1 = b.read().t;
    EXPECT_EQ(b.lag().stale_reports, 0u);
    std::this_thread::sleep_for(550ms);
    b.write({0.2, 0});
    b.advance(0.1);
    // At least 4 of the 5 cycles (one may be late on a loaded machine).
    EXPECT_GE(b.read().t - t1, 0.4 - 1e-9);
    EXPECT_GE(b.stats().stale_reports, 3u);
    EXPECT_EQ(b.lag().stale_reports, b.stats().stale_reports);
    EXPECT_NEAR(b.lag().most_behind, static_cast<double>(b.stats().most_behind) * 0.1, 1e-12);
  }
  quit = true;
  th.join();
}

}  // namespace
}  // namespace tracklab::arcos
