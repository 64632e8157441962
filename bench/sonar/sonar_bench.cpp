// Cost of the sonar: one simulated second of `serve`'s Bullet world (the office map of
// worlds/aria-office.map, the profile's physics step, firmware, bumpers) with its ARCOS session,
// the robot circling at 0.2 m/s and 20 deg/s, with the 16 sonars on (one disc per array every 40
// ms, a 5-ray cone each: 250 ray tests per simulated second) against the same with SONAR 0. Printed
// at the end: the cost per simulated second of the sonar and the ratio.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/support/ratio_reporter.hpp"
#include "sim/core/obstacle.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "sim/robot/profile.hpp"
#include "sim/serve/served_world.hpp"

namespace {

using namespace tracklab;

void served_second(benchmark::State& state, bool sonar, int cycle_ms) {
  const std::string root = TRACKLAB_SOURCE_DIR;
  session::ServedWorldOptions wo;
  wo.obstacles = load_aria_map(root + "/worlds/aria-office.map");
  auto world = session::make_served_world(load_profile(root + "/robots/pioneer3dx/profile.yaml"), 1,
                                          "bullet", wo);
  arcos::Session s(world->robot(0), arcos::Identity{}, false, {});
  std::vector<std::uint8_t> out;
  auto send = [&](const std::vector<std::uint8_t>& b) { s.receive(b, world->time(), out); };
  for (std::uint8_t c :
       {arcos::cmd::kSync0, arcos::cmd::kSync1, arcos::cmd::kSync2, arcos::cmd::kOpen})
    send(arcos::command(c));
  send(arcos::command(arcos::cmd::kEnable, 1));
  send(arcos::command(arcos::cmd::kSonar, sonar ? 1 : 0));
  send(arcos::command(arcos::cmd::kSonarCycle, cycle_ms));
  send(arcos::command(arcos::cmd::kVel, 200));
  send(arcos::command(arcos::cmd::kRVel, 20));
  // One simulated second at the profile's physics step, with the host's PULSE every 0.5 s (the
  // robot's 2 s watchdog would park it otherwise).
  const long steps = std::lround(1.0 / world->step_period());
  auto second = [&] {
    for (long k = 1; k <= steps; ++k) {
      world->advance();
      s.tick(world->time(), out);
      if (k % (steps / 2) == 0) send(arcos::command(arcos::cmd::kPulse));
    }
    out.clear();
  };
  second();  // up to speed before timing
  for (auto _ : state) second();
}

void summary(const tracklab::bench::Timings& t) {
  const auto off = t.find("served_second/sonar_off");
  const auto on = t.find("served_second/sonar_on");
  const auto fast = t.find("served_second/sonar_on_2ms");
  if (off == t.end() || on == t.end()) return;
  std::printf("\none simulated second of the served robot, CPU time in this run:\n");
  std::printf("  sonar off (SONAR 0)            %8.3f ms\n", 1e3 * off->second);
  std::printf(
      "  16 sonars, 40 ms cycle         %8.3f ms  sonar cost %.3f ms per simulated s, "
      "ratio %.3f\n",
      1e3 * on->second, 1e3 * (on->second - off->second), on->second / off->second);
  if (fast != t.end())
    std::printf(
        "  16 sonars, SONAR_CYCLE 2 ms    %8.3f ms  sonar cost %.3f ms per simulated s, "
        "ratio %.3f\n",
        1e3 * fast->second, 1e3 * (fast->second - off->second), fast->second / off->second);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::RegisterBenchmark("served_second/sonar_off", [](benchmark::State& s) {
    served_second(s, false, 40);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("served_second/sonar_on", [](benchmark::State& s) {
    served_second(s, true, 40);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("served_second/sonar_on_2ms", [](benchmark::State& s) {
    served_second(s, true, 2);
  })->Unit(benchmark::kMillisecond);
  return tracklab::bench::run_with_ratios(argc, argv, summary);
}
