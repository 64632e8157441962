// ArcosBackend against robots that misbehave where the simulator's server never does: a robot
// played by the test on the far end of a socketpair (through the constructor that takes an open
// transport), answering the handshake, CONFIG and the report stream as each test scripts it.
// Every test checks what the client sent, down to the stop (VEL 0, RVEL 0, ENABLE 0, CLOSE) that
// ends each failure, and what the error names.
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/hardware/arcos/packets.hpp"
#include "tests/hardware/arcos_raw_client.hpp"
#include "tests/support/wait.hpp"

namespace tracklab::arcos {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;
using tracklab::test::wait_until;

// What a robot answers, as a state machine the test sets up: the three SYNC replies in order
// (anything out of sequence starts again), OPEN, then CONFIG on request and one SIP for every
// packet the client sends. The knobs are the faults.
struct Firmware {
  bool left_open = false;  // a session an earlier client left open: SIPs until CLOSE
  Bytes sync2_reply = encode(Identity{});
  bool answers_sync0 = true;  // false: a silent line
  bool answers_config = true;
  ConfigPacket config;
  int sips_left = 1 << 30;     // SIPs it sends once open
  Bytes before_each_sip;       // bytes sent ahead of every SIP once open (junk, say)
  std::uint16_t step_mm = 10;  // x advances this many position units per SIP

  int sync = 0;
  bool open = false;
  MotorReport sip;

  Bytes operator()(const Packet& p) {
    const std::uint8_t id = p.id();
    if (left_open || open) {
      if (id == cmd::kClose) {
        left_open = open = false;
        sync = 0;
        return {};
      }
      Bytes out;
      if (open && id == cmd::kConfig && answers_config) out = encode(config);
      if (left_open || sips_left-- > 0) {
        if (open) out.insert(out.end(), before_each_sip.begin(), before_each_sip.end());
        sip.x = static_cast<std::uint16_t>(sip.x + step_mm);
        const Bytes s = encode(sip);
        out.insert(out.end(), s.begin(), s.end());
      }
      return out;
    }
    if (sync == 3 && id == cmd::kOpen) {
      open = true;
      return {};
    }
    if (sync < 3 && id == sync) {
      if (id == 0 && !answers_sync0) return {};
      ++sync;
      return id == cmd::kSync2 ? sync2_reply : command(id);
    }
    sync = 0;
    if (id == cmd::kSync0 && answers_sync0) {
      sync = 1;
      return command(cmd::kSync0);
    }
    return {};
  }
};

// The robot's end of a socketpair, on its own thread: records every frame the client sends (as
// bytes: the handshake's SYNC0-2 share IDs with PULSE, OPEN and CLOSE) and writes the answers.
class ScriptedRobot {
 public:
  // `client_end` makes the client's Transport from its descriptor (default: a socket's).
  explicit ScriptedRobot(Firmware fw,
                         std::function<std::unique_ptr<Transport>(int)> client_end = nullptr)
      : fw_(std::move(fw)) {
    int fds[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) != 0) throw std::runtime_error("socketpair");
    end_ = TcpTransport::adopt(fds[0], "scripted robot");
    client_ = client_end ? client_end(fds[1]) : TcpTransport::adopt(fds[1], "socketpair");
    th_ = std::thread([this] { loop(); });
  }
  ~ScriptedRobot() {
    quit_ = true;
    th_.join();
  }
  // The client's end, for the ArcosBackend; once.
  std::unique_ptr<Transport> client() { return std::move(client_); }
  // Every frame the client has sent so far, in order.
  std::vector<Bytes> heard() {
    std::lock_guard l(m_);
    return heard_;
  }
  // The robot closes its end, as a robot switched off or a cable pulled; returns once it has.
  void hang_up() {
    hang_up_ = true;
    EXPECT_TRUE(wait_until([&] { return gone_.load(); }, 10s));
  }
  // Everything the client sent, once it has closed its end (waited for under a deadline).
  std::vector<Bytes> all_heard() {
    EXPECT_TRUE(wait_until([&] { return hung_up_.load(); }, 10s)) << "the client never hung up";
    return heard();
  }

 private:
  void loop() {
    Receiver rx;
    try {
      while (!quit_) {
        if (hang_up_) {
          end_->close();
          gone_ = true;
          return;
        }
        std::uint8_t buf[512];
        rx.feed(std::span(buf, end_->read(buf, 5ms)));
        while (auto p = rx.next()) {
          {
            std::lock_guard l(m_);
            heard_.push_back(frame(*p));
          }
          const Bytes out = fw_(*p);
          try {
            if (!out.empty()) end_->write(out);
          } catch (const TransportError&) {
            // The client has gone: what it sent before is still to be read, up to its EOF.
          }
        }
      }
    } catch (const TransportError&) {
      hung_up_ = true;
    }
  }

  Firmware fw_;
  std::unique_ptr<TcpTransport> end_;
  std::unique_ptr<Transport> client_;
  std::mutex m_;
  std::vector<Bytes> heard_;
  std::atomic<bool> quit_{false}, hung_up_{false}, hang_up_{false}, gone_{false};
  std::thread th_;
};

// What the client sends on every way out: both channels to zero, motors off, CLOSE.
const std::vector<Bytes> kStop = {command(cmd::kVel, 0), command(cmd::kRVel, 0),
                                  command(cmd::kEnable, 0), command(cmd::kClose)};

// The last n frames (all of them if fewer).
std::vector<Bytes> last(const std::vector<Bytes>& v, std::size_t n) {
  return {v.end() - static_cast<std::ptrdiff_t>(std::min(n, v.size())), v.end()};
}
bool contains(const std::vector<Bytes>& v, const Bytes& f) {
  return std::find(v.begin(), v.end(), f) != v.end();
}
// The frames as describe_command names them, for failure messages.
std::string names(const std::vector<Bytes>& v) {
  std::string s;
  for (const Bytes& f : v) {
    Receiver r;
    r.feed(f);
    auto p = r.next();
    s += (p ? describe_command(*p) : std::string("?")) + "; ";
  }
  return s;
}

ArcosOptions quick(std::vector<std::string>* lines = nullptr) {
  ArcosOptions o;
  o.handshake_timeout = 0.1;
  o.handshake_attempts = 2;
  o.config_timeout = 0.3;
  o.report_timeout = 0.3;
  o.print = [lines](const std::string& s) {
    if (lines) lines->push_back(s);
  };
  return o;
}

// The error the constructor or activate() throws, "" if neither does.
std::string handshake_error(ScriptedRobot& robot, ArcosOptions o) {
  try {
    ArcosBackend b(robot.client(), std::move(o));
    b.activate();
  } catch (const ArcosError& e) {
    return e.what();
  }
  return "";
}

TEST(ArcosBackendOverATransport, HandshakesDrivesAndStopsOverAnOpenStream) {
  EXPECT_THROW(ArcosBackend(nullptr, quick()), std::invalid_argument);
  ScriptedRobot robot(Firmware{});
  {
    ArcosBackend b(robot.client(), quick());
    b.activate();
    EXPECT_EQ(b.name(), "arcos:tracklab(Pioneer/p3dx-sh)");
    // CONFIG's defaults are all zero: no maximum given, so the conservative fallback limits.
    EXPECT_DOUBLE_EQ(b.limits().v_max, 0.5);
    b.write({0.2, 0});
    const auto before = b.stats();
    b.advance(0.1);
    // One report per advance, and any this robot (one SIP for every packet) had already sent,
    // taken as newer.
    const double newer = static_cast<double>(b.stats().stale_reports - before.stale_reports);
    EXPECT_NEAR(b.read().t, 0.1 * (1 + newer), 1e-12);
  }
  const auto heard = robot.all_heard();
  ASSERT_GE(heard.size(), 8u);
  const std::vector<Bytes> opening = {command(cmd::kSync0), command(cmd::kSync1),
                                      command(cmd::kSync2), command(cmd::kOpen),
                                      command(cmd::kConfig, 1)};
  EXPECT_EQ(std::vector<Bytes>(heard.begin(), heard.begin() + 5), opening) << names(heard);
  EXPECT_TRUE(contains(heard, command(cmd::kVel, 200))) << names(heard);
  EXPECT_EQ(last(heard, 4), kStop) << names(heard);  // the destructor's stop
}

// A robot still open from an earlier client answers SYNC0 with a motor report: the client closes
// that session and starts again, and the second handshake succeeds.
TEST(ArcosBackendHandshake, ASessionLeftOpenIsClosedAndTheHandshakeStartsAgain) {
  Firmware fw;
  fw.left_open = true;
  ScriptedRobot robot(fw);
  ArcosBackend b(robot.client(), quick());
  b.activate();
  const auto heard = robot.heard();
  ASSERT_GE(heard.size(), 5u);
  EXPECT_EQ(std::vector<Bytes>(heard.begin(), heard.begin() + 5),
            (std::vector<Bytes>{command(cmd::kSync0), command(cmd::kClose), command(cmd::kSync0),
                                command(cmd::kSync1), command(cmd::kSync2)}))
      << names(heard);
  EXPECT_NO_THROW(b.advance(0.1));
}

// No robot that answers (a silent line), or one whose SYNC2 reply is not three names: the
// handshake gives up after its attempts, naming the stream, and the client sends the stop.
TEST(ArcosBackendHandshake, NoAnswerOrABadIdentityRunsOutOfAttempts) {
  struct Case {
    const char* name;
    bool answers;
    Bytes sync2;
    std::size_t syncs;  // SYNC packets sent before the stop: per attempt, those answered + 1
  };
  const Case cases[] = {
      {"silent", false, encode(Identity{}), 2},  // SYNC0 twice, never answered
      // "tracklab" with no NUL after it: not a name, a class and a subclass.
      {"identity not NUL-terminated", true, frame(cmd::kSync2, Bytes{'t', 'r', 'a', 'c', 'k'}), 6},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Firmware fw;
    fw.answers_sync0 = c.answers;
    fw.sync2_reply = c.sync2;
    ScriptedRobot robot(fw);
    const std::string e = handshake_error(robot, quick());
    EXPECT_NE(e.find("no ARCOS robot answered the handshake on tcp socketpair (2 attempts"),
              std::string::npos)
        << e;
    const auto heard = robot.all_heard();
    ASSERT_EQ(heard.size(), c.syncs + kStop.size()) << names(heard);
    for (std::size_t i = 0; i < c.syncs; ++i)
      EXPECT_EQ(heard[i], command(static_cast<std::uint8_t>(c.answers ? i % 3 : 0))) << i;
    EXPECT_EQ(last(heard, 4), kStop) << names(heard);
  }
}

// The old P3-DX subclass "p3dx" counts positions in 0.485 mm units (units.hpp), not 1 mm.
TEST(ArcosBackendHandshake, TheOldP3dxSubclassScalesPositions) {
  Firmware fw;
  fw.sync2_reply = encode(Identity{"old", "Pioneer", "p3dx"});
  ScriptedRobot robot(fw);
  ArcosBackend b(robot.client(), quick());
  b.activate();
  EXPECT_EQ(b.name(), "arcos:old(Pioneer/p3dx)");
  // Every SIP moves x by 10 units. activate() drops the SIP that came with CONFIG (motors off),
  // skips the two after ENABLE and SETO and takes the fourth as the origin's report (x = 40
  // units, counted from 0 since SETO); each advance takes one more, and any this robot (which
  // answers every packet with a SIP) had already sent is taken as newer: 90 units after five,
  // plus 10 per report taken so.
  const auto before = b.stats();
  for (int k = 0; k < 5; ++k) b.advance(0.1);
  const double newer = static_cast<double>(b.stats().stale_reports - before.stale_reports);
  EXPECT_NEAR(b.read().odom.x, (90 + 10 * newer) * 0.485e-3, 1e-12);
}

// No CONFIG reply: conservative limits (0.5 m/s, 50 deg/s), said on the log, and commands are
// clamped to them on the wire.
TEST(ArcosBackendHandshake, WithoutConfigTheLimitsAreConservative) {
  Firmware fw;
  fw.answers_config = false;
  ScriptedRobot robot(fw);
  std::vector<std::string> lines;
  ArcosBackend b(robot.client(), quick(&lines));
  b.activate();
  EXPECT_DOUBLE_EQ(b.limits().v_max, 0.5);
  EXPECT_NEAR(b.limits().w_max, 50 * std::numbers::pi / 180, 1e-9);
  bool said = false;
  for (const auto& l : lines) said = said || l.find("no CONFIG packet within") != std::string::npos;
  EXPECT_TRUE(said);
  b.write({2.0, -3.0});
  b.stop();
  const auto heard = robot.all_heard();
  // CONFIG asked for every 200 ms until config_timeout (0.3 s): once or twice, never more.
  const auto configs = std::count(heard.begin(), heard.end(), command(cmd::kConfig, 1));
  EXPECT_GE(configs, 1);
  EXPECT_LE(configs, 2);
  EXPECT_TRUE(contains(heard, command(cmd::kVel, 500))) << names(heard);
  EXPECT_TRUE(contains(heard, command(cmd::kRVel, -50))) << names(heard);
}

// The robot answers the handshake and CONFIG but sends no motor report (or only two of the
// three the client waits for): an error naming it, and the stop.
TEST(ArcosBackendHandshake, NoMotorReportAfterOpenFailsAndStops) {
  for (int sips : {0, 2}) {
    SCOPED_TRACE(sips);
    Firmware fw;
    fw.sips_left = sips;
    ScriptedRobot robot(fw);
    const std::string e = handshake_error(robot, quick());
    EXPECT_NE(e.find("no motor report within 0.3"), std::string::npos) << e;
    EXPECT_NE(e.find("after OPEN"), std::string::npos) << e;
    const auto heard = robot.all_heard();
    EXPECT_EQ(last(heard, 4), kStop) << names(heard);
  }
}

// CONFIG offers HOSTBAUD (AutoBaud 2) on a serial line: a rate it does not offer, or a line that
// refuses the switch, fails the handshake before the motors are ever enabled.
TEST(ArcosBackendHandshake, HostBaudThatCannotBeHadFailsBeforeEnable) {
  Firmware fw;
  fw.config.auto_baud = 2;
  {
    ScriptedRobot robot(fw);
    ArcosOptions o = quick();
    o.serial = "/dev/scripted";  // HOSTBAUD is for serial lines only
    o.host_baud = 12345;
    const std::string e = handshake_error(robot, o);
    EXPECT_NE(e.find("HOSTBAUD: 12345 is not an offered rate"), std::string::npos) << e;
    const auto heard = robot.all_heard();
    EXPECT_FALSE(contains(heard, command(cmd::kEnable, 1))) << names(heard);
    EXPECT_EQ(last(heard, 4), kStop) << names(heard);
  }
  {
    ScriptedRobot robot(fw, [](int fd) { return std::make_unique<testing::BaudRefusingLine>(fd); });
    ArcosOptions o = quick();
    o.serial = "/dev/scripted";
    o.host_baud = 38400;
    const std::string e = handshake_error(robot, o);
    EXPECT_NE(e.find("HOSTBAUD: tcsetattr: 38400 baud not supported"), std::string::npos) << e;
    const auto heard = robot.all_heard();
    // HOSTBAUD 2 (38400) went out at the old rate, then the stop; ENABLE 1 never.
    EXPECT_TRUE(contains(heard, command(cmd::kHostBaud, 2))) << names(heard);
    EXPECT_FALSE(contains(heard, command(cmd::kEnable, 1))) << names(heard);
    EXPECT_EQ(last(heard, 4), kStop) << names(heard);
  }
}

// Between the motor reports, the link delivers an encoder packet (valid, not a SIP), a SIP-typed
// packet too short to decode, and a SIP with one byte flipped (bad checksum): each is counted
// and none moves the robot's time or odometry.
TEST(ArcosBackendReports, JunkBetweenReportsIsCountedAndIgnored) {
  Firmware fw;
  const Bytes encoder = encode(EncoderPacket{123456, -654321});
  const Bytes short_sip = frame(type::kSipStopped, Bytes{0x10, 0x27, 0x00});
  MotorReport far_away;
  far_away.x = 20000;
  Bytes flipped = encode(far_away);
  flipped[6] ^= 0x01;  // a data byte: the checksum no longer matches
  fw.before_each_sip = encoder;
  fw.before_each_sip.insert(fw.before_each_sip.end(), short_sip.begin(), short_sip.end());
  fw.before_each_sip.insert(fw.before_each_sip.end(), flipped.begin(), flipped.end());
  ScriptedRobot robot(fw);
  ArcosBackend b(robot.client(), quick());
  b.activate();
  const auto before = b.stats();
  for (int k = 0; k < 5; ++k) b.advance(0.1);
  const auto after = b.stats();
  // One good SIP per advance, each behind one group of junk, plus any this robot (one SIP for
  // every packet) had already sent, taken as newer: as many of each kind, exactly.
  const std::uint64_t n = 5 + (after.stale_reports - before.stale_reports);
  EXPECT_EQ(after.reports - before.reports, n);
  EXPECT_EQ(after.other_packets - before.other_packets, n);
  EXPECT_EQ(after.bad_reports - before.bad_reports, n);
  EXPECT_EQ(after.rx.bad_checksum - before.rx.bad_checksum, n);
  EXPECT_NEAR(b.read().t, 0.1 * static_cast<double>(n), 1e-12);
  // 10 mm per good SIP: the origin at activate()'s fourth (40 mm: the one with CONFIG dropped,
  // two skipped), 10 mm more per SIP taken since; the flipped SIP's x of 20 m never counted.
  EXPECT_NEAR(b.read().odom.x, 0.040 + 0.010 * static_cast<double>(n), 1e-12);
}

// The robot hangs up mid-run. The next command finds the link dead: an error saying so, and
// stop() reports that its packets reached no robot rather than claiming a stopped robot. A stop
// with nothing sent in between finds it dead itself and says the same.
TEST(ArcosBackendLink, ARobotThatHangsUpFailsTheNextCommandAndTheStopSaysSo) {
  {
    ScriptedRobot robot(Firmware{});
    ArcosBackend b(robot.client(), quick());
    b.activate();
    b.advance(0.1);
    robot.hang_up();
    try {
      b.write({0.1, 0});
      ADD_FAILURE() << "a write to a robot that hung up went through";
    } catch (const ArcosError& e) {
      EXPECT_NE(std::string(e.what()).find("lost the robot while sending: "), std::string::npos)
          << e.what();
    }
    EXPECT_TRUE(b.stopped());
    EXPECT_NE(b.stop_error().find("the link to the robot is gone"), std::string::npos)
        << b.stop_error();
    EXPECT_NE(b.stop_error().find("the stop could not be sent"), std::string::npos);
  }
  {
    ScriptedRobot robot(Firmware{});
    ArcosBackend b(robot.client(), quick());
    b.activate();
    robot.hang_up();
    b.stop();
    EXPECT_NE(b.stop_error().find("the stop could not be sent: "), std::string::npos)
        << b.stop_error();
  }
}

// Nothing to connect to: a clear error naming the place, before anything is sent; a malformed
// address is the caller's mistake (std::invalid_argument), not the robot's.
TEST(ArcosBackendConnect, UnreachableOrMalformedAddressesAreRefused) {
  ArcosOptions o = quick();
  o.connect = "127.0.0.1:1";  // a privileged port nothing listens on here
  try {
    ArcosBackend b(o);
    b.activate();
    ADD_FAILURE() << "connected to nothing";
  } catch (const ArcosError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot reach the robot: "), std::string::npos)
        << e.what();
  }
  o.connect = "localhost:http";
  EXPECT_THROW(ArcosBackend{o}, std::invalid_argument);
  o.serial = "/nonexistent/ttyUSB9";
  try {
    ArcosBackend b(o);
    b.activate();
    ADD_FAILURE() << "opened a missing serial device";
  } catch (const ArcosError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ttyUSB9"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tracklab::arcos
