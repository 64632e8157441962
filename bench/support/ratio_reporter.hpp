// Google Benchmark's console output, plus every benchmark's CPU time per iteration kept by name,
// so that each bench prints its ratios to a baseline measured in the same run at the end. CPU
// time, not wall time: the machines are shared and wall time would count the others' work.
#pragma once

#include <benchmark/benchmark.h>

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace tracklab::bench {

// benchmark name -> CPU seconds per iteration.
using Timings = std::map<std::string, double>;

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  explicit RatioReporter(std::function<void(const Timings&)> summary)
      : summary_(std::move(summary)) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs)
      if (r.run_type == Run::RT_Iteration && r.iterations > 0)
        s_[r.benchmark_name()] =
            r.GetAdjustedCPUTime() / benchmark::GetTimeUnitMultiplier(r.time_unit);
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    summary_(s_);
  }

 private:
  std::function<void(const Timings&)> summary_;
  Timings s_;
};

// The whole of a bench's main() after its benchmarks are registered.
inline int run_with_ratios(int argc, char** argv, std::function<void(const Timings&)> summary) {
  benchmark::Initialize(&argc, argv);
  RatioReporter reporter(std::move(summary));
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}

}  // namespace tracklab::bench
