// The sweep engine's cost and its use of cores, as wall-time ratios measured in one run:
//   (1) the same 8 runs of 30 s with --jobs 2 against --jobs 1: goal >= 1.8 on 2 free cores;
//   (2) the sweep per run (validation, the runs table, sweep.yaml,
//       summary.csv) at --jobs 1 against a plain loop of TrackingRun over the same runs in one
//       thread: goal <= 1.05.
// Wall time, not CPU time: (1) is about spreading work over cores. On a shared machine the
// others' load shows in (1); run it on an idle one for the figure that counts.
#include <benchmark/benchmark.h>
#include <stdlib.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sim/batch/sweep.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/session/run_session.hpp"

namespace {

using namespace tracklab;
using namespace tracklab::session;
namespace fs = std::filesystem;

// 8 lacr runs of 30 s on the square (0.3-0.5 s of CPU each), k_x from 0.8 to 0.9.
SweepSpec spec() {
  SweepSpec s;
  s.controllers = {"lacr"};
  s.grid = {parse_grid("controller.k_x=0.8:0.9:8")};
  s.set = {"duration=30"};
  s.keep = "none";
  return s;
}

fs::path fresh_dir() {
  std::string pattern = (fs::temp_directory_path() / "tracklab_bench_sweep_XXXXXX").string();
  if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
  return pattern;
}

void sweep(benchmark::State& state) {
  const unsigned jobs = static_cast<unsigned>(state.range(0));
  const auto runner = make_thread_runner(jobs);
  for (auto _ : state) {
    const fs::path dir = fresh_dir();
    SweepOptions o;
    o.out_dir = dir / "out";
    o.plots = false;
    const SweepResult r = run_sweep(spec(), o, *runner);
    if (!r.complete) state.SkipWithError("the sweep did not complete");
    state.PauseTiming();
    fs::remove_all(dir);
    state.ResumeTiming();
  }
}

// The same runs as a plain loop: scenario, prepare_run, TrackingRun stepped to the end.
void plain_loop(benchmark::State& state) {
  const SweepSpec s = spec();
  const std::vector<SweepPoint> points = expand(s);
  for (auto _ : state) {
    for (const SweepPoint& p : points) {
      PreparedRun run = prepare_run(load_scenario({}, overrides(s, p)), std::nullopt);
      TrackingRun loop(*run.backend, *run.controller, *run.reference, run.config);
      while (!loop.done()) {
        benchmark::DoNotOptimize(loop.step());
        loop.advance();
      }
      benchmark::DoNotOptimize(loop.metrics());
    }
  }
}

BENCHMARK(sweep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(plain_loop)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs)
      if (r.run_type == Run::RT_Iteration && r.iterations > 0)
        wall_[r.benchmark_name()] =
            r.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r.time_unit);
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const double one = wall_["sweep/1/min_time:3.000/real_time"],
                 two = wall_["sweep/2/min_time:3.000/real_time"],
                 plain = wall_["plain_loop/min_time:3.000/real_time"];
    std::printf("\n  --jobs 2 speed-up over --jobs 1      %.3f x (goal >= 1.8)\n", one / two);
    std::printf("  sweep --jobs 1 per run / plain loop  %.3f x (goal <= 1.05)\n", one / plain);
  }

 private:
  std::map<std::string, double> wall_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
