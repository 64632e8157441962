#include "sim/batch/bench.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>

#include "render/plots.hpp"
#include "sim/batch/runs_table.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/core/format.hpp"
#include "sim/core/yaml_keys.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::session {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw std::runtime_error(where + ": " + what);
}

std::string at(const std::string& name, const YAML::Node& node) {
  return name + ":" + std::to_string(node.Mark().line + 1);
}

bool folder_name(const std::string& s) {
  if (s.empty() || s == "." || s == "..") return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
           c == '@';
  });
}

// The sweep keys a task may not give: the bench gives every task the same ones.
const std::set<std::string> kBenchOwned = {"grid", "controllers", "seed", "keep"};

void refuse_owned(const YAML::Node& node, const std::string& name, const std::string& label) {
  if (!node.IsMap()) return;
  for (const auto& kv : node) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "";
    if (kBenchOwned.count(key))
      fail(at(name, kv.first) + ": " + label + key,
           "not a task key: the bench gives every task its controllers, seed and runs (a grid "
           "is several tasks)");
  }
}

// The suite part of a suite file or of bench.yaml (which also holds `seed`, `baseline`,
// `controllers`, read by the caller).
BenchSuite read_suite(const YAML::Node& root, const std::string& name, const fs::path& base_dir,
                      const std::set<std::string>& caller_keys) {
  if (!root.IsMap()) fail(name, "expected a map with suite, version and tasks");
  BenchSuite suite;
  SweepSpec defaults;
  bool has_defaults = false;
  YAML::Node tasks;
  for (const auto& kv : root) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "";
    const std::string where = at(name, kv.first) + ": " + key;
    if (key == "suite") {
      if (!kv.second.IsScalar() || kv.second.Scalar().empty()) fail(where, "expected a name");
      suite.name = kv.second.Scalar();
    } else if (key == "version") {
      const std::string v = kv.second.IsScalar() ? kv.second.Scalar() : "";
      char* end = nullptr;
      const unsigned long long n = std::strtoull(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || v[0] == '-' || n == 0)
        fail(where, "expected a whole number >= 1, got '" + v + "'");
      suite.version = n;
    } else if (key == "defaults") {
      refuse_owned(kv.second, name, "defaults.");
      defaults = parse_sweep_spec_node(kv.second, name, base_dir);
      has_defaults = true;
    } else if (key == "tasks") {
      tasks = kv.second;
    } else if (!caller_keys.count(key)) {
      fail(where, "unknown key (expected suite, version, defaults or tasks)");
    }
  }
  if (suite.name.empty()) fail(name, "suite: missing (the suite's name)");
  if (suite.version == 0) fail(name, "version: missing (the suite's version, a whole number)");
  if (!tasks || !tasks.IsSequence() || tasks.size() == 0)
    fail(name + (tasks ? ":" + std::to_string(tasks.Mark().line + 1) : std::string()),
         "tasks: expected a list of at least one task");
  std::map<std::string, std::string> seen;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const YAML::Node t = tasks[i];
    const std::string label = "tasks[" + std::to_string(i) + "]";
    if (!t.IsMap()) fail(at(name, t) + ": " + label, "expected a map with a name");
    const YAML::Node n = t["name"];
    if (!n || !n.IsScalar() || !folder_name(n.Scalar()))
      fail(at(name, t) + ": " + label + ".name",
           "expected a name of letters, digits, '_', '-', '.' (a folder name)");
    auto [it, fresh] = seen.emplace(n.Scalar(), at(name, n));
    if (!fresh)
      fail(at(name, n) + ": " + label + ".name", "duplicate task (first at " + it->second + ")");
    refuse_owned(t, name, label + ".");
    SweepSpec own;
    try {
      own = parse_sweep_spec_node(t, name, base_dir, {"name"});
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string(e.what()) + " (task " + n.Scalar() + ")");
    }
    BenchTask task;
    task.name = n.Scalar();
    task.spec = has_defaults ? defaults : SweepSpec{};
    if (t["config"]) task.spec.config = own.config;
    if (t["samples"]) task.spec.samples = own.samples;
    task.spec.set.insert(task.spec.set.end(), own.set.begin(), own.set.end());
    for (const RandomAxis& a : own.random) {
      auto same = std::find_if(task.spec.random.begin(), task.spec.random.end(),
                               [&](const RandomAxis& b) { return b.key == a.key; });
      if (same != task.spec.random.end())
        *same = a;
      else
        task.spec.random.push_back(a);
    }
    task.spec.keep = "none";
    if (!task.spec.config.empty())
      task.spec.config = fs::absolute(task.spec.config).lexically_normal();
    try {
      validate(task.spec);
    } catch (const std::invalid_argument& e) {
      fail(at(name, t) + ": " + label + " (" + task.name + ")", e.what());
    }
    suite.tasks.push_back(std::move(task));
  }
  return suite;
}

YAML::Node parse_root(std::string_view yaml, const std::string& name) {
  try {
    return load_yaml(std::string(yaml), name);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(name + ":" + std::to_string(e.mark.line + 1) +
                             ": YAML syntax error: " + e.msg);
  }
}

std::string read_text(const fs::path& file, const char* what) {
  const std::optional<std::string> text = read_yaml_file(file);
  if (!text) throw std::runtime_error(file.string() + ": cannot open " + what);
  return *text;
}

fs::path folder_of(const fs::path& file) {
  return file.parent_path().empty() ? fs::path(".") : file.parent_path();
}

// 64-bit FNV-1a: a seed per comparison from its names, the same on every platform.
std::uint64_t fnv1a(const std::string& text, std::uint64_t h = 14695981039346656037ull) {
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string number_cell(double v) {
  return std::isfinite(v) ? format_number(v)
                          : std::string(std::isnan(v) ? ""
                                        : v > 0       ? "inf"
                                                      : "-inf");
}

// The sweep of one entry on one task.
SweepSpec task_sweep(const BenchSpec& spec, const BenchTask& task, const BenchEntry& entry) {
  SweepSpec s = task.spec;
  s.controllers = {entry.controller};
  s.set.insert(s.set.end(), entry.set.begin(), entry.set.end());
  s.seed = spec.seed;
  s.keep = "none";
  return s;
}

const BenchEntry& baseline_of(const BenchSpec& spec) {
  if (spec.baseline.empty()) return spec.entries.front();
  for (const BenchEntry& e : spec.entries)
    if (e.name == spec.baseline) return e;
  throw std::invalid_argument("--baseline " + spec.baseline + ": not one of the controllers");
}

void validate_entries(const BenchSpec& spec) {
  if (spec.entries.empty()) throw std::invalid_argument("bench: give at least one controller");
  std::set<std::string> names;
  for (const BenchEntry& e : spec.entries) {
    if (!folder_name(e.name))
      throw std::invalid_argument("--controllers: '" + e.name +
                                  "': a name of letters, digits, '_', '-', '.', '@'");
    if (!names.insert(e.name).second)
      throw std::invalid_argument("--controllers: " + e.name +
                                  " is given twice (two names, NAME@a and NAME@b, compare one "
                                  "controller with itself)");
  }
  baseline_of(spec);
}

std::map<std::string, double> bench_values(const SweepRow& row) {
  std::map<std::string, double> out;
  const auto get = [&](const std::string& k) {
    const auto it = row.metrics.find(k);
    return it == row.metrics.end() ? std::nan("") : it->second;
  };
  out["rms_position_error"] = get("rms_position_error.truth");
  out["max_position_error"] = get("max_position_error.truth");
  out["rms_heading_error"] = get("rms_heading_error.truth");
  out["ise_position"] = get("ise.truth.e_x") + get("ise.truth.e_y");
  out["ise_heading_rate"] = get("ise.truth.e_w");
  out["effort_v"] = get("control_effort.v");
  out["effort_w"] = get("control_effort.w");
  // sum of squared increments over n - 1 periods of T = t_f / (n - 1): RMS increment / T.
  const double n = get("samples"), t_f = get("t_f");
  const auto rms_accel = [&](double sum_sq) {
    return n > 1 && t_f > 0 ? std::sqrt(sum_sq * (n - 1)) / t_f : std::nan("");
  };
  out["rms_accel_v"] = rms_accel(get("control_effort.dv"));
  out["rms_accel_w"] = rms_accel(get("control_effort.dw"));
  out["saturated_time"] = get("safety.clamped_time");
  return out;
}

// The runs of one entry on one task, by sample.
std::map<std::size_t, const BenchRun*> runs_of(const BenchResult& r, const std::string& task,
                                               const std::string& entry) {
  std::map<std::size_t, const BenchRun*> out;
  for (const BenchRun& run : r.runs)
    if (run.task == task && run.entry == entry) out[run.sample] = &run;
  return out;
}

double score_value(const BenchRun& run) {
  if (run.status != "complete") return std::numeric_limits<double>::infinity();
  const auto it = run.metrics.find(kScoreMetric);
  return it == run.metrics.end() || std::isnan(it->second) ? std::numeric_limits<double>::infinity()
                                                           : it->second;
}

// log(a / b) of the score metric, a failure as kFailureRatio (both failed: 0).
double log_ratio(double a, double b) {
  const bool fa = !std::isfinite(a), fb = !std::isfinite(b);
  if (fa && fb) return 0;
  if (fa) return std::log(kFailureRatio);
  if (fb) return -std::log(kFailureRatio);
  constexpr double tiny = 1e-12;  // m: two perfect runs compare equal rather than 0/0
  return std::log(std::max(a, tiny) / std::max(b, tiny));
}

double difference(double a, double b) {
  const bool fa = !std::isfinite(a), fb = !std::isfinite(b);
  if (fa && fb) return 0;
  if (fa) return std::numeric_limits<double>::infinity();
  if (fb) return -std::numeric_limits<double>::infinity();
  return a - b;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

// The log ratios of `a` against `b` on each task, paired by sample.
std::vector<std::vector<double>> task_log_ratios(const BenchSpec& spec, const BenchResult& r,
                                                 const std::string& a, const std::string& b) {
  std::vector<std::vector<double>> out;
  for (const BenchTask& task : spec.suite.tasks) {
    const auto ra = runs_of(r, task.name, a), rb = runs_of(r, task.name, b);
    std::vector<double> v;
    for (const auto& [sample, run] : ra) {
      const auto other = rb.find(sample);
      if (other != rb.end()) v.push_back(log_ratio(score_value(*run), score_value(*other->second)));
    }
    out.push_back(std::move(v));
  }
  return out;
}

std::string percent(double level) {
  return format_number(level * 100) + " %";
}

}  // namespace

const std::vector<BenchMetric>& bench_metrics() {
  static const std::vector<BenchMetric> m = {
      {"rms_position_error", "m"}, {"max_position_error", "m"},       {"rms_heading_error", "rad"},
      {"ise_position", "m^2"},     {"ise_heading_rate", "rad^2/s^2"}, {"effort_v", "m^2/s^2"},
      {"effort_w", "rad^2/s^2"},   {"rms_accel_v", "m/s^2"},          {"rms_accel_w", "rad/s^2"},
      {"saturated_time", "s"}};
  return m;
}

BenchSuite parse_bench_suite(std::string_view yaml, const std::string& name,
                             const fs::path& base_dir) {
  return read_suite(parse_root(yaml, name), name, base_dir, {});
}

BenchSuite load_bench_suite(const fs::path& file) {
  return parse_bench_suite(read_text(file, "benchmark suite"), file.string(), folder_of(file));
}

BenchEntry parse_bench_entry(const std::string& text) {
  const auto at_sign = text.find('@');
  BenchEntry e;
  e.controller = text.substr(0, at_sign);
  const std::string variant = at_sign == std::string::npos ? "" : text.substr(at_sign + 1);
  if (e.controller.empty() || (at_sign != std::string::npos && variant.empty()))
    throw std::invalid_argument("--controllers: '" + text +
                                "': expected NAME or NAME@VARIANT (lacr, lacr@tuned)");
  std::string label = e.controller;
  if (label.find('/') != std::string::npos) {  // a plugin by path: by its file's name
    label = fs::path(label).stem().string();
    if (label.rfind("libtracklab_", 0) == 0) label = label.substr(12);
  }
  e.name = variant.empty() ? label : label + "@" + variant;
  return e;
}

std::string to_yaml(const BenchSpec& spec) {
  YAML::Emitter out;
  const auto text = [&](const std::string& s) { out << YAML::DoubleQuoted << s; };
  out << YAML::BeginMap;
  out << YAML::Key << "suite" << YAML::Value;
  text(spec.suite.name);
  out << YAML::Key << "version" << YAML::Value << spec.suite.version;
  out << YAML::Key << "seed" << YAML::Value << spec.seed;
  out << YAML::Key << "baseline" << YAML::Value;
  text(baseline_of(spec).name);
  out << YAML::Key << "controllers" << YAML::Value << YAML::BeginSeq;
  for (const BenchEntry& e : spec.entries) {
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value;
    text(e.name);
    out << YAML::Key << "controller" << YAML::Value;
    text(e.controller);
    out << YAML::Key << "set" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const std::string& s : e.set) text(s);
    out << YAML::EndSeq << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "tasks" << YAML::Value << YAML::BeginSeq;
  for (const BenchTask& t : spec.suite.tasks) {
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value;
    text(t.name);
    out << YAML::Key << "config" << YAML::Value;
    text(t.spec.config.string());
    out << YAML::Key << "samples" << YAML::Value << t.spec.samples;
    out << YAML::Key << "set" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const std::string& s : t.spec.set) text(s);
    out << YAML::EndSeq;
    out << YAML::Key << "random" << YAML::Value << YAML::BeginMap;
    for (const RandomAxis& a : t.spec.random) {
      out << YAML::Key;
      text(a.key);
      out << YAML::Value;
      text(describe(a));
    }
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

BenchSpec load_bench_spec(const fs::path& file) {
  const std::string name = file.string();
  const YAML::Node root = parse_root(read_text(file, "bench spec"), name);
  BenchSpec spec;
  spec.suite = read_suite(root, name, folder_of(file), {"seed", "baseline", "controllers"});
  if (const YAML::Node s = root["seed"]) {
    char* end = nullptr;
    spec.seed = std::strtoull(s.Scalar().c_str(), &end, 10);
    if (s.Scalar().empty() || *end != '\0') fail(at(name, s) + ": seed", "expected a whole number");
  }
  if (const YAML::Node b = root["baseline"]) spec.baseline = b.Scalar();
  const YAML::Node c = root["controllers"];
  if (!c || !c.IsSequence())
    fail(name + ": controllers", "expected a list of {name, controller, set}");
  for (const auto& item : c) {
    if (!item.IsMap() || !item["name"] || !item["controller"])
      fail(at(name, item) + ": controllers", "expected {name, controller, set}");
    BenchEntry e{item["name"].Scalar(), item["controller"].Scalar(), {}};
    if (const YAML::Node set = item["set"])
      for (const auto& s : set) e.set.push_back(s.Scalar());
    spec.entries.push_back(std::move(e));
  }
  try {
    validate_entries(spec);
  } catch (const std::invalid_argument& e) {
    fail(name, e.what());
  }
  return spec;
}

void analyse_bench(const BenchSpec& spec, BenchResult& r, double level) {
  const std::string base = baseline_of(spec).name;
  r.comparisons.clear();
  r.leaderboard.clear();
  // Every ordered pair, every task: differences, CIs, Wilcoxon; then Holm per pair.
  for (const BenchEntry& a : spec.entries)
    for (const BenchEntry& b : spec.entries) {
      if (a.name == b.name) continue;
      const std::size_t first = r.comparisons.size();
      for (const BenchTask& task : spec.suite.tasks) {
        PairedComparison c;
        c.task = task.name, c.entry = a.name, c.against = b.name;
        const auto ra = runs_of(r, task.name, a.name), rb = runs_of(r, task.name, b.name);
        std::vector<double> d, both, logs;
        for (const auto& [sample, run] : ra) {
          const auto other = rb.find(sample);
          if (other == rb.end()) continue;
          const double x = score_value(*run), y = score_value(*other->second);
          ++c.pairs;
          c.failures += !std::isfinite(x);
          c.against_failures += !std::isfinite(y);
          d.push_back(difference(x, y));
          logs.push_back(log_ratio(x, y));
          if (std::isfinite(x) && std::isfinite(y)) both.push_back(x - y);
        }
        const std::uint64_t seed = fnv1a(task.name + "\n" + a.name + "\n" + b.name, spec.seed);
        c.mean_difference = mean(both);
        c.difference_ci =
            both.empty() ? Interval{std::nan(""), std::nan("")} : bootstrap_mean(both, seed);
        c.score = std::exp(mean(logs));
        const Interval li = bootstrap_mean(logs, seed ^ 1);
        c.score_ci = {std::exp(li.lo), std::exp(li.hi)};
        c.test = wilcoxon_signed_rank(d);
        r.comparisons.push_back(std::move(c));
      }
      std::vector<double> p;
      for (std::size_t i = first; i < r.comparisons.size(); ++i)
        p.push_back(r.comparisons[i].test.p);
      const std::vector<double> adjusted = holm(p);
      for (std::size_t i = first; i < r.comparisons.size(); ++i) {
        PairedComparison& c = r.comparisons[i];
        c.p_holm = adjusted[i - first];
        const double expected = static_cast<double>(c.test.n * (c.test.n + 1)) / 4;
        if (c.p_holm < level) c.verdict = c.test.w_plus > expected ? 1 : -1;
      }
    }
  // Scores against the baseline, over tasks.
  for (const BenchEntry& e : spec.entries) {
    LeaderboardRow row;
    row.entry = e.name;
    for (const BenchRun& run : r.runs)
      if (run.entry == e.name) {
        ++row.runs;
        row.failures += run.status != "complete";
      }
    if (e.name == base) {
      row.score = 1;
      row.score_ci = {1, 1};
    } else {
      const auto groups = task_log_ratios(spec, r, e.name, base);
      double total = 0;
      for (const auto& g : groups) total += mean(g);
      row.score = std::exp(total / static_cast<double>(groups.size()));
      const Interval li = bootstrap_mean_of_means(groups, fnv1a("overall\n" + e.name, spec.seed));
      row.score_ci = {std::exp(li.lo), std::exp(li.hi)};
      for (const PairedComparison& c : r.comparisons)
        if (c.entry == e.name && c.against == base) {
          row.better += c.verdict < 0;
          row.worse += c.verdict > 0;
        }
    }
    r.leaderboard.push_back(row);
  }
  std::stable_sort(
      r.leaderboard.begin(), r.leaderboard.end(),
      [](const LeaderboardRow& x, const LeaderboardRow& y) { return x.score < y.score; });
  // Ranks: an entry shares the rank of the one above unless it is significantly worse than that
  // one on at least one task (Holm-adjusted Wilcoxon) and the stratified bootstrap interval of
  // its overall log ratio to it lies wholly above zero. Both: the exact test guards against the
  // percentile bootstrap's too narrow intervals on a few samples, the interval against one bad
  // task deciding the overall order.
  for (std::size_t i = 0; i < r.leaderboard.size(); ++i) {
    if (i == 0) {
      r.leaderboard[i].rank = 1;
      continue;
    }
    const auto groups =
        task_log_ratios(spec, r, r.leaderboard[i].entry, r.leaderboard[i - 1].entry);
    const Interval li = bootstrap_mean_of_means(
        groups,
        fnv1a("rank\n" + r.leaderboard[i].entry + "\n" + r.leaderboard[i - 1].entry, spec.seed),
        2000, 1 - level);
    bool worse_somewhere = false;
    for (const PairedComparison& c : r.comparisons)
      worse_somewhere =
          worse_somewhere || (c.entry == r.leaderboard[i].entry &&
                              c.against == r.leaderboard[i - 1].entry && c.verdict > 0);
    r.leaderboard[i].rank = li.lo > 0 && worse_somewhere ? i + 1 : r.leaderboard[i - 1].rank;
  }
  // The verdict.
  const std::size_t n = spec.suite.tasks.size();
  const auto wins = [&](const std::string& a, const std::string& b, int sign) {
    std::size_t k = 0;
    for (const PairedComparison& c : r.comparisons)
      if (c.entry == a && c.against == b && c.verdict == sign) ++k;
    return k;
  };
  const std::string lvl = percent(level);
  const std::string how = " (paired Wilcoxon signed-rank tests, Holm-adjusted across the " +
                          std::to_string(n) + " tasks, " + lvl + ")";
  if (r.leaderboard.size() == 1) {
    r.verdict = r.leaderboard[0].entry + " ran alone: nothing to compare it with.";
    return;
  }
  std::vector<std::string> top;
  for (const LeaderboardRow& row : r.leaderboard)
    if (row.rank == 1) top.push_back(row.entry);
  std::size_t any = 0;
  for (const PairedComparison& c : r.comparisons) any += c.verdict != 0;
  if (any == 0 && top.size() == r.leaderboard.size()) {
    r.verdict = "No significant difference: on none of the " + std::to_string(n) +
                " tasks does any controller differ from another" + how + ", and all " +
                std::to_string(top.size()) + " share rank 1.";
    return;
  }
  const LeaderboardRow& best = r.leaderboard[0];
  std::string s = best.entry + " ranks first";
  if (top.size() > 1) {
    s += " (shared with ";
    for (std::size_t i = 1; i < top.size(); ++i) s += (i > 1 ? ", " : "") + top[i];
    s += ": not significantly different overall)";
  }
  std::vector<std::string> parts;
  for (const LeaderboardRow& row : r.leaderboard) {
    if (row.entry == best.entry) continue;
    const std::size_t k = wins(best.entry, row.entry, -1), l = wins(best.entry, row.entry, 1);
    parts.push_back("beats " + row.entry + " on " + std::to_string(k) + " of " + std::to_string(n) +
                    " tasks" + (l ? " and loses on " + std::to_string(l) : std::string()));
  }
  s += ": it";
  for (std::size_t i = 0; i < parts.size(); ++i)
    s += (i == 0 ? " " : i + 1 == parts.size() ? " and " : ", ") + parts[i];
  r.verdict = s + how + ".";
}

std::string leaderboard_markdown(const BenchSpec& spec, const BenchResult& r) {
  const std::string base = baseline_of(spec).name;
  std::string md = "Suite `" + spec.suite.name + "` version " + std::to_string(spec.suite.version) +
                   ", " + std::to_string(spec.suite.tasks.size()) + " tasks, seed " +
                   std::to_string(spec.seed) + ", baseline `" + base + "`.\n\n" + r.verdict +
                   "\n\n";
  md += "| rank | controller | score vs " + base +
        " (95 % CI) | tasks better | tasks worse | runs | failed |\n";
  md += "|---:|---|---|---:|---:|---:|---:|\n";
  char buf[128];
  for (const LeaderboardRow& row : r.leaderboard) {
    std::snprintf(buf, sizeof buf, "%.3f [%.3f, %.3f]", row.score, row.score_ci.lo,
                  row.score_ci.hi);
    md += "| " + std::to_string(row.rank) + " | " + row.entry + " | " + buf + " | " +
          std::to_string(row.better) + " | " + std::to_string(row.worse) + " | " +
          std::to_string(row.runs) + " | " + std::to_string(row.failures) + " |\n";
  }
  md +=
      "\nScore: the geometric mean over tasks of each task's geometric mean ratio of the RMS "
      "position error (ground truth) to the baseline's on the same robot and seed; below 1 is "
      "better. A failed run counts as " +
      format_number(kFailureRatio) +
      " times the baseline's error. A controller shares the rank of the one above unless it is "
      "significantly worse than it on some task and the 95 % bootstrap interval of its overall "
      "ratio to it lies above 1.\n";
  return md;
}

BenchResult run_bench(const BenchSpec& spec, const BenchOptions& options, PointRunner& runner) {
  validate_entries(spec);
  if (spec.suite.tasks.empty()) throw std::invalid_argument("bench: the suite has no tasks");
  // Everything that would fail a run for every controller or stop the bench, before any run.
  std::vector<std::vector<SweepSpec>> sweeps;
  std::size_t total = 0;
  for (const BenchTask& task : spec.suite.tasks) {
    sweeps.emplace_back();
    for (const BenchEntry& entry : spec.entries) {
      SweepSpec s = task_sweep(spec, task, entry);
      try {
        check_sweep(s);
      } catch (const std::exception& e) {
        throw std::invalid_argument("task " + task.name + ", " + entry.name + ": " + e.what());
      }
      total += run_count(s);
      sweeps.back().push_back(std::move(s));
    }
  }
  const fs::path& out = options.out_dir;
  const fs::path spec_file = out / "bench.yaml";
  std::error_code ec;
  const std::string yaml = to_yaml(spec);
  if (options.resume) {
    if (!fs::exists(spec_file, ec))
      throw std::invalid_argument("--resume: " + spec_file.string() +
                                  " does not exist: nothing to resume");
    BenchSpec before;
    try {
      before = load_bench_spec(spec_file);
    } catch (const std::exception& e) {
      throw std::invalid_argument(std::string("--resume: ") + e.what());
    }
    if (!(to_yaml(before) == yaml))
      throw std::invalid_argument("--resume: " + spec_file.string() +
                                  " describes another benchmark than these flags (suite, "
                                  "controllers, baseline, seed); choose another --out");
  } else if (fs::exists(spec_file, ec) || fs::exists(out / "runs", ec)) {
    throw std::invalid_argument(out.string() +
                                " already holds a benchmark; --resume finishes it, or choose "
                                "another --out");
  }
  const FolderLock lock = prepare_output_dir(out);
  if (!options.resume) write_file_atomically(spec_file, yaml);
  BenchResult result;
  result.files.push_back(spec_file.string());

  SweepProgress overall;
  overall.total = total;
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t t = 0; t < spec.suite.tasks.size(); ++t)
    for (std::size_t e = 0; e < spec.entries.size(); ++e) {
      const BenchTask& task = spec.suite.tasks[t];
      const BenchEntry& entry = spec.entries[e];
      SweepOptions so;
      so.out_dir = out / "runs" / task.name / entry.name;
      so.resume = options.resume && fs::exists(so.out_dir / "sweep.yaml", ec);
      so.plots = false;
      so.stop = options.stop;
      so.run_timeout = options.run_timeout;
      const std::size_t done_before = overall.done, failed_before = overall.failed;
      so.progress = [&](const SweepProgress& p) {
        SweepProgress q = overall;
        q.done = done_before + p.done;
        q.failed = failed_before + p.failed;
        q.elapsed_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (options.progress) options.progress(q);
      };
      const SweepResult sr = run_sweep(sweeps[t][e], so, runner);
      if (!sr.complete) return result;  // stopped: the sweeps keep what ran, for --resume
      for (const SweepRow& row : sr.rows) {
        BenchRun run;
        run.task = task.name;
        run.entry = entry.name;
        run.sample = row.point.sample;
        run.seed = row.point.seed;
        run.status = row.status;
        run.error = row.error;
        if (row.status == "complete") run.metrics = bench_values(row);
        ++overall.done;
        overall.failed += row.status != "complete";
        result.runs.push_back(std::move(run));
      }
    }
  result.complete = true;

  const auto stats_start = std::chrono::steady_clock::now();
  analyse_bench(spec, result, options.level);
  result.stats_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - stats_start).count();

  // runs.csv: every run, suite order (task, controller, sample).
  std::vector<std::string> header{"task", "controller", "plugin", "sample",
                                  "seed", "status",     "error"};
  for (const BenchMetric& m : bench_metrics()) header.push_back(m.name);
  std::string csv = csv_line(header);
  for (const BenchRun& run : result.runs) {
    std::string plugin;
    for (const BenchEntry& e : spec.entries)
      if (e.name == run.entry) plugin = e.controller;
    std::vector<std::string> f{
        run.task,   run.entry, plugin, std::to_string(run.sample), std::to_string(run.seed),
        run.status, run.error};
    for (const BenchMetric& m : bench_metrics()) {
      const auto it = run.metrics.find(m.name);
      f.push_back(it == run.metrics.end() ? std::string() : number_cell(it->second));
    }
    csv += csv_line(f);
  }
  write_file_atomically(out / "runs.csv", csv);
  result.files.push_back((out / "runs.csv").string());

  // paired.csv: every comparison.
  std::string paired =
      csv_line({"task", "controller", "against", "pairs", "failures", "against_failures",
                "mean_difference", "difference_lo", "difference_hi", "score", "score_lo",
                "score_hi", "n", "w_plus", "p", "exact", "p_holm", "verdict"});
  for (const PairedComparison& c : result.comparisons)
    paired +=
        csv_line({c.task, c.entry, c.against, std::to_string(c.pairs), std::to_string(c.failures),
                  std::to_string(c.against_failures), number_cell(c.mean_difference),
                  number_cell(c.difference_ci.lo), number_cell(c.difference_ci.hi),
                  number_cell(c.score), number_cell(c.score_ci.lo), number_cell(c.score_ci.hi),
                  std::to_string(c.test.n), number_cell(c.test.w_plus), number_cell(c.test.p),
                  c.test.exact ? "true" : "false", number_cell(c.p_holm),
                  c.verdict < 0   ? "better"
                  : c.verdict > 0 ? "worse"
                                  : "no significant difference"});
  write_file_atomically(out / "paired.csv", paired);
  result.files.push_back((out / "paired.csv").string());

  std::string board = csv_line({"rank", "controller", "plugin", "score", "score_lo", "score_hi",
                                "tasks_better", "tasks_worse", "runs", "failures"});
  for (const LeaderboardRow& row : result.leaderboard) {
    std::string plugin;
    for (const BenchEntry& e : spec.entries)
      if (e.name == row.entry) plugin = e.controller;
    board += csv_line({std::to_string(row.rank), row.entry, plugin, number_cell(row.score),
                       number_cell(row.score_ci.lo), number_cell(row.score_ci.hi),
                       std::to_string(row.better), std::to_string(row.worse),
                       std::to_string(row.runs), std::to_string(row.failures)});
  }
  write_file_atomically(out / "leaderboard.csv", board);
  write_file_atomically(out / "leaderboard.md", leaderboard_markdown(spec, result));
  result.files.push_back((out / "leaderboard.csv").string());
  result.files.push_back((out / "leaderboard.md").string());

  if (options.plots) {
    const std::string base = baseline_of(spec).name;
    // Per task, each controller's score against the baseline with its interval.
    render::LinePlot plot;
    plot.title = "Score per task against " + base + " (ratio of RMS position error, 95 % CI)";
    plot.xlabel = "task (number, as in the per-task table)";
    plot.ylabel = "score (1: as " + base + ", lower is better)";
    const double n_tasks = static_cast<double>(spec.suite.tasks.size());
    plot.curves.push_back({base, {0.5, n_tasks + 0.5}, {1, 1}, false});
    const double others = static_cast<double>(spec.entries.size() - 1);
    double k = 0;  // each controller's points a little to the side of the task's number
    for (const BenchEntry& e : spec.entries) {
      if (e.name == base) continue;
      const double dx = others > 1 ? 0.3 * (k / (others - 1) - 0.5) : 0;
      k += 1;
      render::PlotCurve mid{e.name, {}, {}, true}, ci{e.name + " 95 % CI", {}, {}, false};
      for (std::size_t t = 0; t < spec.suite.tasks.size(); ++t)
        for (const PairedComparison& c : result.comparisons)
          if (c.entry == e.name && c.against == base && c.task == spec.suite.tasks[t].name) {
            const double x = static_cast<double>(t + 1) + dx;
            mid.x.push_back(x), mid.y.push_back(c.score);
            // A vertical segment per task, split from the next by a NaN.
            ci.x.insert(ci.x.end(), {x, x, x});
            ci.y.insert(ci.y.end(), {c.score_ci.lo, c.score_ci.hi, std::nan("")});
          }
      plot.curves.push_back(std::move(mid));
      plot.curves.push_back(std::move(ci));
    }
    if (spec.entries.size() > 1)
      for (const fs::path& f : render::write_line_plot(plot, out / "scores"))
        result.files.push_back(f.string());
    // The distribution of the score metric per controller over every run.
    render::DistributionPanel panel;
    panel.title = std::string(kScoreMetric) + " over every run of the suite (complete runs)";
    panel.y_label = std::string(kScoreMetric) + " (m)";
    for (const BenchEntry& e : spec.entries) {
      render::Distribution d;
      d.label = e.name;
      for (const BenchRun& run : result.runs)
        if (run.entry == e.name && run.status == "complete")
          d.values.push_back(run.metrics.at(kScoreMetric));
      panel.groups.push_back(std::move(d));
    }
    for (const fs::path& f : render::write_distributions({panel}, out / "distribution"))
      result.files.push_back(f.string());
  }
  return result;
}

}  // namespace tracklab::session
