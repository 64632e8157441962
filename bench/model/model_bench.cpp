// The model plant's speed: the paper's 53-s square with lacr through TrackingRun (report, the
// plugin, command, log row formatting, metrics) on ModelBackend and on SimBackend (Bullet), in
// the same run. Reports each as simulated seconds per CPU second (goal for the model: >= 10 000x
// real time) and the Bullet run's CPU time as a multiple of the model's.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

#include "bench/support/ratio_reporter.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/robot/model_backend.hpp"

namespace {

using namespace tracklab;

const Scenario& scenario() {
  static const Scenario s = load_scenario({}, {"controller.name=lacr", "trajectory.name=square"});
  return s;
}

template <class MakeBackend>
void run_square(benchmark::State& state, MakeBackend make) {
  const Scenario& s = scenario();
  const RobotProfile profile = load_profile(s.robot.profile);
  Controller ctl = Controller::load("lacr");
  auto reference = make_trajectory(s.trajectory.name, s.trajectory.params);
  RunConfig config;
  config.T = s.T;
  config.duration = s.duration;
  std::size_t bytes = 0;
  for (auto _ : state) {
    auto backend = make(profile);
    ctl.configure({}, s.T, backend->limits());
    TrackingRun run(*backend, ctl, *reference, config);
    while (!run.done()) {
      if (auto row = run.step()) bytes += format_log_row(*row).size();
      run.advance();
    }
    benchmark::DoNotOptimize(run.metrics());
  }
  benchmark::DoNotOptimize(bytes);
  state.counters["sim_s_per_s"] =
      benchmark::Counter(s.duration * state.iterations(), benchmark::Counter::kIsRate);
}

void model_plant(benchmark::State& state) {
  run_square(state, [](const RobotProfile& p) {
    return std::make_unique<ModelBackend>(p, ModelOptions{});
  });
}
void model_plant_all_switches(benchmark::State& state) {
  ModelOptions o;
  o.accel_limits = o.report = o.quantise = true;
  o.odometry_noise = 0.01;
  run_square(state, [o](const RobotProfile& p) { return std::make_unique<ModelBackend>(p, o); });
}
void bullet_plant(benchmark::State& state) {
  run_square(state, [](const RobotProfile& p) { return std::make_unique<SimBackend>(p); });
}
BENCHMARK(model_plant)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(model_plant_all_switches)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(bullet_plant)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void summary(const tracklab::bench::Timings& timings) {
  const double duration = scenario().duration;
  tracklab::bench::Timings s;  // by the benchmark's own name, without "/min_time:..."
  for (const auto& [name, sec] : timings) s[name.substr(0, name.find('/'))] = sec;
  std::printf("\n");
  for (const char* name : {"model_plant", "model_plant_all_switches", "bullet_plant"})
    if (s.count(name))
      std::printf("  %-26s %10.0f x real time (CPU)%s\n", name, duration / s.at(name),
                  std::string(name).starts_with("model") ? " (goal >= 10000)" : "");
  if (s.count("model_plant") && s.count("bullet_plant"))
    std::printf("  bullet_plant / model_plant: %.0f x the CPU time\n",
                s.at("bullet_plant") / s.at("model_plant"));
}

}  // namespace

int main(int argc, char** argv) {
  return tracklab::bench::run_with_ratios(argc, argv, summary);
}
