// What the server does that no client of the other tests shows: its pace when the world falls
// behind the wall clock (on a clock the test turns by hand: no waiting on the machine's speed),
// a client found gone by a failed write rather than a read, and a serial line that refuses
// HOSTBAUD's new rate.
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "tests/hardware/arcos_raw_client.hpp"
#include "tests/hardware/arcos_test_robot.hpp"
#include "tests/support/wait.hpp"

namespace tracklab::arcos {
namespace {

using namespace std::chrono_literals;

// The world cannot keep up (here the wall clock jumps 30 s at once, as when the process was
// suspended): the server steps at most 1000 steps (10 s of a 10 ms world) before it services the
// connections again, then says it fell behind and paces from there, rather than running the lost
// 20 s in a burst.
TEST(ArcosServerPace, FallingBehindResetsThePaceRatherThanBursting) {
  testing::RampWorld world(1);
  std::vector<std::string> log;
  ServerOptions o;
  o.log = [&](const std::string& s) { log.push_back(s); };
  // The wall clock as the server reads it: 10 ms later at each reading, 30 s later at the 20th;
  // the loop is told to end at the 120th.
  SteadyClock::time_point now{};
  int readings = 0;
  std::atomic<bool> stop{false};
  o.clock = [&] {
    ++readings;
    now += readings == 20 ? std::chrono::duration_cast<SteadyClock::duration>(30s)
                          : std::chrono::duration_cast<SteadyClock::duration>(10ms);
    if (readings >= 120) stop = true;
    return now;
  };
  Server server(world, o);
  server.run(stop);

  std::vector<std::string> behind;
  for (const auto& l : log)
    if (l.starts_with("falling behind by ")) behind.push_back(l);
  ASSERT_EQ(behind.size(), 1u) << (log.empty() ? "" : log.back());
  EXPECT_NE(behind[0].find("resetting the pace (try a lower --speed)"), std::string::npos);
  // Before the jump the world was within one step (10 ms) of the clock; the jump puts the clock
  // 30 s ahead, 1000 steps take 10 s of it: 20 s behind, to within those 10 ms and the 10 ms of
  // the reading.
  const double by = std::stod(behind[0].substr(std::string("falling behind by ").size()));
  EXPECT_NEAR(by, 20.0, 0.03);
  // From the reset on, the world follows the clock again: under 100 readings of 10 ms after the
  // 0.2 s before the jump and the 10 s stepped, so under 11.2 s (+ a step); catching up instead
  // would have taken it past 30 s.
  EXPECT_GT(world.time(), 10.0);
  EXPECT_LT(world.time(), 11.2 + 0.011);
}

// The client sends the handshake and VEL 300 and is gone before the first report: the server,
// stepped by hand with no read in between, finds out when writing that report fails. The failed
// write drops the client and stops the robot, as a failed read does.
TEST(ArcosServerSerial, AClientFoundGoneByAWriteIsDroppedAndItsRobotStopped) {
  int fds[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  testing::RampRobot robot;
  std::vector<std::string> log;
  ServerOptions o;
  o.log = [&](const std::string& s) { log.push_back(s); };
  Server server(robot, o);
  server.attach_serial(0, TcpTransport::adopt(fds[0], "line"));
  auto client = TcpTransport::adopt(fds[1], "client");
  for (std::uint8_t sync = 0; sync < 3; ++sync) client->write(command(sync));
  client->write(command(cmd::kOpen));
  client->write(command(cmd::kEnable, 1));
  client->write(command(cmd::kVel, 300));
  for (int i = 0; i < 100 && robot.target().v == 0; ++i)
    server.poll_io(std::chrono::milliseconds(10));
  ASSERT_DOUBLE_EQ(robot.target().v, 0.3);
  client.reset();  // gone, without CLOSE
  // 0.1 s of 10 ms steps brings the first report due; its write finds the line dead.
  for (int i = 0; i < 10; ++i) server.step();
  EXPECT_FALSE(server.status(0).connected);
  EXPECT_EQ(robot.target().v, 0) << "the write failed but the robot was left driving";
  bool dropped = false;
  for (const auto& l : log) dropped = dropped || l.find("closing connection") != std::string::npos;
  EXPECT_TRUE(dropped);
}

// A serial line (here a socketpair behind a line that refuses rate changes) offers HOSTBAUD; the
// client asks for 38400 baud and the line cannot: the server says so, stays at the old rate, and
// goes on serving the client, which switched nothing either (its end ignores set_baud).
TEST(ArcosServerSerial, ALineThatRefusesTheNewRateKeepsTheOldAndServesOn) {
  int fds[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  testing::RampRobot robot;
  std::mutex m;
  std::vector<std::string> log;
  ServerOptions o;
  o.speed = 4.0;
  o.log = [&](const std::string& s) {
    std::lock_guard l(m);
    log.push_back(s);
  };
  Server server(robot, o);
  server.attach_serial(0, std::make_unique<testing::BaudRefusingLine>(fds[0]));
  std::atomic<bool> quit{false};
  std::thread th([&] { server.run(quit); });
  ArcosOptions c;
  c.serial = "/dev/socketpair";  // HOSTBAUD only on serial lines
  c.host_baud = 38400;
  c.print = [](const std::string&) {};
  {
    ArcosBackend b(TcpTransport::adopt(fds[1], "socketpair"), c);
    b.activate();
    EXPECT_EQ(b.config().auto_baud, 2);  // offered on a serial line
    for (int k = 0; k < 5; ++k) {
      b.write({0.2, 0});
      b.advance(0.1);
    }
    EXPECT_NEAR(b.read().t, 0.5, 1e-12);  // five reports after the failed switch
  }
  EXPECT_TRUE(test::wait_until([&] { return robot.target().v == 0 && !robot.enabled(); }));
  quit = true;
  th.join();
  bool said = false, claimed = false;
  for (const auto& l : log) {
    said =
        said || l.find("HOSTBAUD failed: tcsetattr: 38400 baud not supported") != std::string::npos;
    claimed = claimed || l.find("line now at 38400 baud") != std::string::npos;
  }
  EXPECT_TRUE(said);
  EXPECT_FALSE(claimed);
}

}  // namespace
}  // namespace tracklab::arcos
