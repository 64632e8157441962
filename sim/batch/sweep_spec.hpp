// What `tracklab sweep` runs: a scenario, the controllers to compare, grid axes that
// multiply and random axes drawn `samples` times per grid point, as flags or a spec file.
//
// Spec file keys (defaults in brackets):
//   config [none: scenario defaults]   controllers [the config's own]   samples [1]   seed [1]
//   grid:   KEY: "LO:HI:N" | "v1,v2,..." | [v1, v2, ...]     (KEY dotted or nested maps)
//   random: KEY: "uniform(a,b)" | "normal(mu,sigma)" | "lognormal(mu,sigma)"
//   set:    ["KEY=VALUE", ...] fixed overrides            keep [failed]: all | failed | none
// Errors name the flag ("--grid K=V: what") or the file and line ("FILE:LINE: KEY: what").
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace YAML {
class Node;
}

namespace tracklab::session {

// A scenario key and the values a grid gives it, spelled as `--set KEY=VALUE` takes them:
// numbers in shortest round-trip form (so a replay is bit-identical), other text as written.
struct GridAxis {
  std::string key;
  std::vector<std::string> values;
  bool operator==(const GridAxis&) const = default;
};

// A scenario key drawn afresh for every sample.
struct RandomAxis {
  enum class Dist { uniform, normal, lognormal };
  std::string key;
  Dist dist = Dist::uniform;
  double a = 0, b = 1;  // uniform: [a, b); normal: mean, sd; lognormal: mean, sd of log(value)
  bool operator==(const RandomAxis&) const = default;
};

// The whole sweep; `to_yaml` writes it and `load_sweep_spec` reads it back equal.
struct SweepSpec {
  std::filesystem::path config;          // the scenario every run starts from; empty: defaults
  std::vector<std::string> controllers;  // compared on the same robots; empty: the config's
  std::vector<GridAxis> grid;            // the first axis varies slowest
  std::vector<RandomAxis> random;
  std::size_t samples = 1;       // random draws per grid point
  std::uint64_t seed = 1;        // the only source of every random draw
  std::vector<std::string> set;  // fixed "KEY=VALUE" overrides, applied before the varied ones
  std::string keep = "failed";   // which runs keep their folder: all | failed | none
  bool operator==(const SweepSpec&) const = default;
};

// One run of the sweep.
struct SweepPoint {
  std::size_t index = 0;       // position in expansion order; the row's key in runs.csv
  std::string controller;      // "" runs the config's own controller
  std::size_t grid_point = 0;  // which grid combination, 0-based, first axis slowest
  std::size_t sample = 0;      // 0 .. samples-1
  std::vector<std::pair<std::string, std::string>> values;  // grid then random keys, spec order
  std::uint64_t seed = 0;  // from (sweep seed, sample) only: not the grid point, not the controller
};

// "KEY=LO:HI:N" (N evenly spaced values LO + k (HI - LO) / (N - 1); N = 1 gives LO; a value
// within 4 ulps of max(|LO|, |HI|) of a decimal of <= 12 digits is written as that decimal, so
// 0.2:1:5 gives 0.6, not 0.6000000000000001) or "KEY=v1,v2,..."; throws std::invalid_argument.
GridAxis parse_grid(std::string_view text);

// "KEY=uniform(a,b)", "KEY=normal(mu,sigma)" or "KEY=lognormal(mu,sigma)"; throws
// std::invalid_argument naming the flag.
RandomAxis parse_random(std::string_view text);

// Checks what a spec built from flags could still get wrong (duplicate keys, samples = 0, keep,
// a bad --set); throws std::invalid_argument.
void validate(const SweepSpec& spec);

// Reads a spec file; a relative config resolves against the file's folder when it exists there.
// Throws std::runtime_error "FILE:LINE: KEY: what".
SweepSpec load_sweep_spec(const std::filesystem::path& file);

// The same from text; `name` stands for the file in messages, `base_dir` resolves config.
SweepSpec parse_sweep_spec(std::string_view yaml, const std::string& name,
                           const std::filesystem::path& base_dir = {});

// The same from a map inside a larger file (a benchmark suite's task), errors at its lines;
// the keys in `skip` are the caller's and left alone. Throws std::invalid_argument.
SweepSpec parse_sweep_spec_node(const YAML::Node& node, const std::string& name,
                                const std::filesystem::path& base_dir,
                                const std::set<std::string>& skip = {});

// The spec with every default written out, as load_sweep_spec reads it (sweep.yaml).
std::string to_yaml(const SweepSpec& spec);

// Number of runs: controllers x grid points x samples. Throws when it would be absurd (> 10^7).
std::size_t run_count(const SweepSpec& spec);

// Every run in order: each controller, then each grid point, then each sample. Draws use only
// (seed, sample, key), so any subset run in any order gives the same values, and every grid
// point and every controller meets the same random robots (common random numbers: gain and
// controller comparisons are paired).
std::vector<SweepPoint> expand(const SweepSpec& spec);

// The `--set` overrides for one run, for load_scenario: spec.set, controller.name, the values.
std::vector<std::string> overrides(const SweepSpec& spec, const SweepPoint& point);

// "uniform", "normal", "lognormal".
const char* to_string(RandomAxis::Dist dist);

// The axis as written: "uniform(0.5,1.5)" (numbers in shortest round-trip form).
std::string describe(const RandomAxis& axis);

}  // namespace tracklab::session
