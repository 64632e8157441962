// Server processing per motor report and per command (encode/decode + dispatch), and the cost of
// serving one simulated robot for one simulated second, each as a ratio to a memcpy of the same
// bytes timed in this run. The robots-per-core figure follows from the last one.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>

#include "bench/support/ratio_reporter.hpp"
#include "sim/hardware/arcos/packets.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "sim/robot/profile.hpp"
#include "sim/serve/served_world.hpp"

namespace {

using namespace tracklab;
using namespace tracklab::arcos;

// Does nothing: isolates the protocol work from any simulation.
struct NullRobot : ServedRobot {
  RobotCaps caps() const override {
    RobotCaps c;
    c.trans_vel_top = 1.2;
    c.rot_vel_top = 5;
    c.trans_vel_max = 1;
    c.rot_vel_max = 1.7;
    c.trans_accel = c.trans_decel = 0.3;
    c.rot_accel = c.rot_decel = 1.7;
    c.wheel_separation = 0.33;
    return c;
  }
  void command(const Twist2& c) override { benchmark::DoNotOptimize(c); }
  void keepalive() override {}
  void enable(bool) override {}
  void set_max_speeds(double, double) override {}
  void set_accelerations(double, double, double, double) override {}
  void reset_odometry() override {}
  void estop() override {}
  RobotReport report() const override {
    RobotReport r;
    r.odom = {1.234, -0.5, 0.7};
    r.twist = {0.3, 0.1};
    r.v_left = 0.28;
    r.v_right = 0.32;
    r.battery = 12.5;
    r.motors_enabled = true;
    return r;
  }
};

Session open_session(NullRobot& robot) {
  Session s(robot, Identity{}, false, nullptr);
  std::vector<std::uint8_t> out;
  for (std::uint8_t id : {0, 1, 2}) s.receive(command(id), 0, out);
  s.receive(command(cmd::kOpen), 0, out);
  return s;
}

const std::vector<std::uint8_t> kSipBytes = [] {
  NullRobot r;
  Session s = open_session(r);
  std::vector<std::uint8_t> out;
  s.tick(0.1, out);
  return out;
}();
const std::vector<std::uint8_t> kVelBytes = command(cmd::kVel, 250);

void BM_Baseline_MemcpySip(benchmark::State& st) {
  std::vector<std::uint8_t> dst(kSipBytes.size());
  for (auto _ : st) {
    std::memcpy(dst.data(), kSipBytes.data(), kSipBytes.size());
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Baseline_MemcpySip);

// Server side of one report: read the robot, convert to wire units, encode and frame.
void BM_ServerReportEncode(benchmark::State& st) {
  NullRobot r;
  Session s = open_session(r);
  std::vector<std::uint8_t> out;
  double t = 0.1;
  for (auto _ : st) {
    out.clear();
    s.tick(t, out);
    t += 0.1;
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_ServerReportEncode);

// Client side of one report: receive the bytes, check, decode.
void BM_ClientReportDecode(benchmark::State& st) {
  Receiver rx;
  for (auto _ : st) {
    rx.feed(kSipBytes);
    auto p = rx.next();
    auto m = decode_motor_report(*p);
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_ClientReportDecode);

// One command through the server: receive, checksum, parse, dispatch to the robot.
void BM_ServerCommandDispatch(benchmark::State& st) {
  NullRobot r;
  Session s = open_session(r);
  std::vector<std::uint8_t> out;
  for (auto _ : st) {
    s.receive(kVelBytes, 1.0, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_ServerCommandDispatch);

// One robot, one simulated second as served: world steps, 10 reports, 10 VEL+RVEL pairs.
void serve_sim_second(benchmark::State& st, const char* physics) {
  auto profile = load_profile(std::string(TRACKLAB_SOURCE_DIR) + "/robots/pioneer3dx/profile.yaml");
  auto world = tracklab::session::make_served_world(profile, 1, physics);
  Session s(world->robot(0), Identity{}, false, nullptr);
  std::vector<std::uint8_t> out;
  for (std::uint8_t id : {0, 1, 2}) s.receive(command(id), 0, out);
  s.receive(command(cmd::kOpen), 0, out);
  s.receive(command(cmd::kEnable, 1), 0, out);
  const int steps = static_cast<int>(1.0 / world->step_period() + 0.5);
  const auto rvel = command(cmd::kRVel, 10);
  for (auto _ : st) {
    for (int k = 0; k < steps; ++k) {
      world->advance();
      if (k % (steps / 10) == 0) {
        s.receive(kVelBytes, world->time(), out);
        s.receive(rvel, world->time(), out);
      }
      s.tick(world->time(), out);
    }
    out.clear();
  }
}
BENCHMARK_CAPTURE(serve_sim_second, bullet, "bullet")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(serve_sim_second, firmware, "firmware")->Unit(benchmark::kMicrosecond);

// Each benchmark as a ratio to the memcpy baseline, and what that makes of one core.
void summary(const tracklab::bench::Timings& s) {
  const auto base = s.find("BM_Baseline_MemcpySip");
  if (base == s.end() || base->second <= 0) return;
  std::printf("\nratio to a %zu-byte memcpy (%.2f ns) measured in this run:\n", kSipBytes.size(),
              base->second * 1e9);
  for (const auto& [name, sec] : s)
    std::printf("  %-28s %10.1f x   (%.3f us)\n", name.c_str(), sec / base->second, sec * 1e6);
  if (const auto robot = s.find("serve_sim_second/bullet"); robot != s.end())
    std::printf(
        "robots one core can serve at 10 Hz in real time: ~%.0f (%.3f ms CPU per "
        "robot per second)\n",
        1.0 / robot->second, robot->second * 1e3);
}

}  // namespace

int main(int argc, char** argv) {
  return tracklab::bench::run_with_ratios(argc, argv, summary);
}
