#include "sim/batch/tune.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <nlopt.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "render/plots.hpp"
#include "sim/batch/runs_table.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/core/format.hpp"
#include "sim/core/yaml_keys.hpp"
#include "sim/experiment/controller_plugin.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::session {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void bad_objective(std::string_view text, const std::string& what) {
  throw std::invalid_argument("--objective '" + std::string(text) + "': " + what);
}

bool name_start(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}
bool name_char(char c) {
  return name_start(c) || (c >= '0' && c <= '9') || c == '.';
}

// The scenario as "key=value" overrides on top of the defaults: every scalar of to_yaml(), so
// that one batch can mix scenarios from different files (a SweepSpec has one config).
void flatten(const YAML::Node& node, const std::string& prefix,
             std::vector<std::pair<std::string, std::string>>& out) {
  if (node.IsMap()) {
    for (const auto& kv : node)
      flatten(kv.second, prefix.empty() ? kv.first.Scalar() : prefix + "." + kv.first.Scalar(),
              out);
  } else if (node.IsScalar()) {
    out.emplace_back(prefix, node.Scalar());
  } else if (!node.IsNull()) {
    throw std::logic_error("tune: scenario key " + prefix + " is not a scalar or a map");
  }
}

// The NLopt algorithms offered, by the name the CLI takes.
struct Algorithm {
  const char* name;
  nlopt::algorithm global;  // NUM_ALGORITHMS: none
  nlopt::algorithm local;   // NUM_ALGORITHMS: none
  const char* help;
};
constexpr nlopt::algorithm kNone = nlopt::NUM_ALGORITHMS;
// The default, measured on lacr (paper square, its seven gains, the sum of the four odometry
// ISE, 30 evaluations; tuned/default objective): bobyqa 0.887, sbplx 0.923, direct-l+bobyqa
// 0.940, crs2 1.000. At tens of evaluations a global method only samples the box coarsely (and
// its edges, k -> 1, barely correct anything), while the defaults already sit in a good basin
// that BOBYQA's quadratic model improves on.
constexpr Algorithm kAlgorithms[] = {
    {"bobyqa", kNone, nlopt::LN_BOBYQA,
     "local, derivative-free quadratic models (Powell), from the defaults (the default)"},
    {"sbplx", kNone, nlopt::LN_SBPLX, "local, Nelder-Mead on subspaces (Rowan), from the defaults"},
    {"direct-l", nlopt::GN_DIRECT_L, kNone,
     "global, deterministic division of the bounds (Gablonsky-Kelley)"},
    {"crs2", nlopt::GN_CRS2_LM, kNone, "global, controlled random search with local mutation"},
    {"isres", nlopt::GN_ISRES, kNone, "global, evolution strategy (Runarsson-Yao)"},
    {"direct-l+bobyqa", nlopt::GN_DIRECT_L, nlopt::LN_BOBYQA,
     "global DIRECT-L on 60 % of the budget, then BOBYQA from its best"},
    {"crs2+bobyqa", nlopt::GN_CRS2_LM, nlopt::LN_BOBYQA,
     "global CRS2 on 60 % of the budget, then BOBYQA from its best"},
};
constexpr const char* kDefaultAlgorithm = "bobyqa";

const Algorithm& find_algorithm(const std::string& name) {
  const std::string n = name == "default" ? kDefaultAlgorithm : name;
  for (const Algorithm& a : kAlgorithms)
    if (n == a.name) return a;
  std::string list;
  for (const auto& [a, _] : tune_algorithms()) list += (list.empty() ? "" : ", ") + a;
  throw std::invalid_argument("--algorithm " + name + ": unknown (expected one of " + list + ")");
}

std::string history_csv(const TuneResult& r);

// Raised inside the NLopt objective to end the search: budget spent, stop requested or error.
struct StopSearch {};

class Search {
 public:
  Search(const TuneSpec& spec, const TuneOptions& options, PointRunner& runner, TuneResult& result,
         std::vector<std::vector<std::pair<std::string, std::string>>> scenarios,
         std::vector<SweepPoint> samples)
      : spec_(spec),
        options_(options),
        runner_(runner),
        result_(result),
        scenarios_(std::move(scenarios)),
        samples_(std::move(samples)) {}

  // The objective at the real parameter values x; cached, so a point is never run twice.
  double at(const std::vector<double>& x) {
    for (const Evaluation& e : result_.history)
      if (e.values == x) return e.objective;
    if (result_.history.size() >= spec_.budget) throw StopSearch{};
    if (options_.stop.stop_requested()) {
      result_.interrupted = true;
      throw StopSearch{};
    }
    Evaluation e = run(x);
    if (e.status == "interrupted") {  // the batch was cut short: not an evaluation
      result_.interrupted = true;
      throw StopSearch{};
    }
    e.index = result_.history.size();
    result_.history.push_back(e);
    if (e.status == "complete" && (result_.history[result_.best].status != "complete" ||
                                   e.objective < result_.history[result_.best].objective))
      result_.best = e.index;
    // Rewritten after every evaluation, so a killed search still shows what it did.
    if (!options_.out_dir.empty())
      write_file_atomically(options_.out_dir / "history.csv", history_csv(result_));
    if (options_.progress) options_.progress(e, result_.history[result_.best]);
    return e.objective;
  }

  // Normalised [0, 1] coordinates to values; the start's own coordinates give it exactly.
  std::vector<double> values(const double* u) const {
    std::vector<double> x(result_.params.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      const TunedParam& p = result_.params[i];
      x[i] =
          u[i] == unit(i, p.start) ? p.start : std::clamp(p.lo + u[i] * (p.hi - p.lo), p.lo, p.hi);
    }
    return x;
  }
  double unit(std::size_t i, double value) const {
    const TunedParam& p = result_.params[i];
    return std::clamp((value - p.lo) / (p.hi - p.lo), 0.0, 1.0);
  }

  // One NLopt stage with at most `evaluations` more runs, from the best so far.
  void stage(nlopt::algorithm algorithm, std::size_t evaluations, double step) {
    const unsigned n = static_cast<unsigned>(result_.params.size());
    if (algorithm == nlopt::LN_BOBYQA && n < 2) algorithm = nlopt::LN_SBPLX;  // BOBYQA needs 2
    nlopt::opt opt(algorithm, n);
    opt.set_lower_bounds(std::vector<double>(n, 0.0));
    opt.set_upper_bounds(std::vector<double>(n, 1.0));
    std::vector<double> u(n);
    const Evaluation& from = result_.history[result_.best];
    for (unsigned i = 0; i < n; ++i) u[i] = unit(i, from.values[i]);
    if (step > 0) {
      // Per axis, no farther than the nearer bound: BOBYQA would otherwise move its first point
      // off the start (a default of 0.95 in (0, 1) would begin at 0.9). A start on a bound
      // steps inward only, so it keeps the full step.
      std::vector<double> dx(n);
      for (unsigned i = 0; i < n; ++i) {
        const double room = std::min(u[i], 1 - u[i]);
        dx[i] = room < 0.01 ? step : std::min(step, room);
      }
      opt.set_initial_step(dx);
    }
    // Cached points cost no run but count for NLopt: its own limit only guards against a loop.
    opt.set_maxeval(static_cast<int>(std::min<std::size_t>(100 * (evaluations + 1), 1 << 30)));
    opt.set_xtol_abs(1e-6);  // a millionth of each range: finer is noise in the gains
    limit_ = std::min(spec_.budget, result_.history.size() + evaluations);
    opt.set_min_objective(
        [](unsigned, const double* x, double*, void* data) {
          auto* self = static_cast<Search*>(data);
          try {
            return self->in_stage(x);
          } catch (const StopSearch&) {
            throw nlopt::forced_stop();
          } catch (...) {
            self->error_ = std::current_exception();
            throw nlopt::forced_stop();
          }
        },
        this);
    nlopt::srand(spec_.seed);  // the stochastic algorithms' draws: deterministic per seed
    double f = 0;
    try {
      opt.optimize(u, f);
    } catch (const nlopt::forced_stop&) {
    } catch (const nlopt::roundoff_limited&) {
    }
    if (error_) std::rethrow_exception(error_);
  }

  bool spent() const { return result_.interrupted || result_.history.size() >= spec_.budget; }

 private:
  double in_stage(const double* u) {
    if (result_.history.size() >= limit_) {
      // Still answer points already run (free), so NLopt can finish its bookkeeping.
      const std::vector<double> x = values(u);
      for (const Evaluation& e : result_.history)
        if (e.values == x) return e.objective;
      throw StopSearch{};
    }
    return at(values(u));
  }

  Evaluation run(const std::vector<double>& x) {
    Evaluation e;
    e.values = x;
    std::vector<SweepPoint> points;
    for (std::size_t s = 0; s < scenarios_.size(); ++s) {
      for (const SweepPoint& sample : samples_) {
        SweepPoint p = sample;
        p.index = points.size();
        p.grid_point = s;
        p.values = scenarios_[s];
        p.values.insert(p.values.end(), sample.values.begin(), sample.values.end());
        for (std::size_t i = 0; i < x.size(); ++i)
          p.values.emplace_back("controller." + result_.params[i].name, format_number(x[i]));
        points.push_back(std::move(p));
      }
    }
    std::vector<std::optional<SweepRow>> rows(points.size());
    PointOptions po;
    po.models = options_.models;
    po.stop = options_.stop;
    runner_.run(SweepSpec{}, points, po, [&](const SweepRow& row) {
      if (row.point.index < rows.size()) rows[row.point.index] = row;
    });
    const std::size_t n_terms = result_.objective.terms.size();
    e.terms.assign(n_terms, 0.0);
    double total = 0, worst = -std::numeric_limits<double>::infinity();
    bool failed = false;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (!rows[i]) {
        failed = true;
        if (e.error.empty()) e.error = "the run did not report (stopped)";
        continue;
      }
      const SweepRow& row = *rows[i];
      double v = kNaN;
      if (row.status == "complete") {
        v = evaluate(result_.objective, row.metrics);
        if (!std::isfinite(v) && e.error.empty()) e.error = "the objective is not finite";
      } else if (e.error.empty()) {
        e.error = row.error.empty() ? row.status : row.error;
      }
      if (!std::isfinite(v)) {
        failed = true;
        continue;
      }
      total += v;
      const bool is_worst = v > worst;
      worst = std::max(worst, v);
      for (std::size_t t = 0; t < n_terms; ++t) {
        const auto it = row.metrics.find(result_.objective.terms[t].metric);
        const double m = it == row.metrics.end() ? kNaN : it->second;
        if (spec_.aggregate == Aggregate::mean)
          e.terms[t] += m / static_cast<double>(rows.size());
        else if (is_worst)
          e.terms[t] = m;
      }
    }
    const bool cut_short =
        std::any_of(rows.begin(), rows.end(), [](const auto& r) { return !r.has_value(); });
    if (cut_short && options_.stop.stop_requested()) {
      e.status = "interrupted";
    } else if (failed) {
      e.status = "failed";
      e.objective = failure_penalty(result_.history);
      std::fill(e.terms.begin(), e.terms.end(), kNaN);
    } else {
      e.status = "complete";
      e.objective =
          spec_.aggregate == Aggregate::mean ? total / static_cast<double>(rows.size()) : worst;
    }
    return e;
  }

  const TuneSpec& spec_;
  const TuneOptions& options_;
  PointRunner& runner_;
  TuneResult& result_;
  std::vector<std::vector<std::pair<std::string, std::string>>> scenarios_;
  std::vector<SweepPoint> samples_;
  std::size_t limit_ = 0;
  std::exception_ptr error_;
};

std::string history_csv(const TuneResult& r) {
  std::vector<std::string> header{"index"};
  for (const TunedParam& p : r.params) header.push_back(p.name);
  header.insert(header.end(), {"objective", "status", "error"});
  for (const ObjectiveTerm& t : r.objective.terms) header.push_back(t.metric);
  std::string out = csv_line(header);
  for (const Evaluation& e : r.history) {
    std::vector<std::string> f{std::to_string(e.index)};
    for (double v : e.values) f.push_back(format_number(v));
    f.insert(f.end(), {format_number(e.objective), e.status, e.error});
    for (double v : e.terms) f.push_back(std::isfinite(v) ? format_number(v) : "");
    out += csv_line(f);
  }
  return out;
}

std::vector<fs::path> convergence_figure(const TuneResult& r, const fs::path& out_dir) {
  render::LinePlot plot;
  plot.title = "Tuning: objective per evaluation (" + r.algorithm + ")";
  plot.xlabel = "evaluation";
  plot.ylabel = "objective";
  plot.log_y = true;
  render::PlotCurve each{"each evaluation", {}, {}, true};
  render::PlotCurve best{"best so far", {}, {}, false};
  double so_far = std::numeric_limits<double>::infinity();
  for (const Evaluation& e : r.history) {
    if (e.status == "complete") {
      each.x.push_back(static_cast<double>(e.index));
      each.y.push_back(e.objective);
      so_far = std::min(so_far, e.objective);
    }
    if (std::isfinite(so_far)) {
      best.x.push_back(static_cast<double>(e.index));
      best.y.push_back(so_far);
    }
  }
  // A log axis needs positive values; a signed objective is drawn on a linear one.
  for (double v : each.y)
    if (!(v > 0)) plot.log_y = false;
  plot.curves = {each, best};
  return render::write_line_plot(plot, out_dir / "convergence");
}

}  // namespace

Objective parse_objective(std::string_view text) {
  Objective o;
  o.text = std::string(text);
  std::size_t i = 0;
  auto skip = [&] {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
  };
  skip();
  if (i == text.size())
    bad_objective(text, "empty; expected e.g. ise.truth.e_x + 0.1*ise.truth.e_w");
  bool first = true;
  while (true) {
    skip();
    double sign = 1;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) {
      sign = text[i] == '-' ? -1 : 1;
      ++i;
      skip();
    } else if (!first) {
      bad_objective(text, "expected + or - at column " + std::to_string(i + 1));
    }
    first = false;
    ObjectiveTerm term;
    term.weight = sign;
    if (i < text.size() && !name_start(text[i])) {
      double w = 0;
      const auto [end, ec] = std::from_chars(text.data() + i, text.data() + text.size(), w);
      if (ec != std::errc() || !std::isfinite(w))
        bad_objective(text,
                      "expected a number or a metric name at column " + std::to_string(i + 1));
      i = static_cast<std::size_t>(end - text.data());
      skip();
      if (i >= text.size() || text[i] != '*')
        bad_objective(text, "expected * after the weight at column " + std::to_string(i + 1));
      ++i;
      skip();
      term.weight *= w;
    }
    const std::size_t start = i;
    if (i < text.size() && name_start(text[i]))
      while (i < text.size() && name_char(text[i])) ++i;
    if (i == start)
      bad_objective(text, "expected a metric name at column " + std::to_string(i + 1));
    term.metric = std::string(text.substr(start, i - start));
    if (term.metric.back() == '.') bad_objective(text, "'" + term.metric + "': a name ends in .");
    o.terms.push_back(term);
    skip();
    if (i == text.size()) break;
  }
  return o;
}

std::vector<std::string> objective_metrics() {
  Metrics m;
  m.truth = ErrorIndices{};
  std::vector<std::string> out;
  for (const auto& [name, _] : flatten_metrics(m)) out.push_back(name);
  return out;
}

void check_objective(const Objective& objective) {
  const std::vector<std::string> valid = objective_metrics();
  for (const ObjectiveTerm& t : objective.terms) {
    if (std::find(valid.begin(), valid.end(), t.metric) != valid.end()) continue;
    std::string list;
    for (const std::string& v : valid) list += (list.empty() ? "" : ", ") + v;
    throw std::invalid_argument("--objective '" + objective.text + "': unknown metric '" +
                                t.metric + "' (metrics.json fields: " + list + ")");
  }
}

double evaluate(const Objective& objective, const std::map<std::string, double>& metrics) {
  double sum = 0;
  for (const ObjectiveTerm& t : objective.terms) {
    const auto it = metrics.find(t.metric);
    if (it == metrics.end()) return kNaN;
    sum += t.weight * it->second;
  }
  return sum;
}

std::vector<std::pair<std::string, std::string>> tune_algorithms() {
  std::vector<std::pair<std::string, std::string>> out{
      {"default", std::string("same as ") + kDefaultAlgorithm}};
  for (const Algorithm& a : kAlgorithms) out.emplace_back(a.name, a.help);
  return out;
}

double failure_penalty(const std::vector<Evaluation>& history) {
  double worst = -std::numeric_limits<double>::infinity();
  for (const Evaluation& e : history)
    if (e.status == "complete") worst = std::max(worst, e.objective);
  if (!std::isfinite(worst)) return 1e6;
  // 10x the worst, and above every complete value even when the objective is negative.
  return worst > 0 ? 10 * worst : worst + 10 * std::max(1.0, std::abs(worst));
}

TuneResult tune(const TuneSpec& spec, const TuneOptions& options, PointRunner& runner) {
  TuneResult result;
  // Everything that can be refused is, before the first run.
  if (spec.budget == 0) throw std::invalid_argument("--budget 0: expected at least 1 evaluation");
  if (spec.scenarios.empty()) throw std::invalid_argument("tune: no scenario to tune on");
  if (spec.params.empty()) throw std::invalid_argument("--params: expected p1,p2,... to tune");
  if (spec.controller.empty()) throw std::invalid_argument("--controller: required");
  const Algorithm& algorithm = find_algorithm(spec.algorithm);
  result.algorithm = algorithm.name;
  result.objective = parse_objective(spec.objective);
  check_objective(result.objective);
  SweepSpec robust;
  robust.random = spec.random;
  robust.samples = spec.samples;
  robust.seed = spec.seed;
  validate(robust);
  const std::vector<SweepPoint> samples = expand(robust);

  const Controller plugin = Controller::load(spec.controller);
  std::set<std::string> seen;
  for (const std::string& name : spec.params) {
    if (!seen.insert(name).second)
      throw std::invalid_argument("--params: " + name + " is given twice");
    const auto& declared = plugin.params();
    const auto it = std::find_if(declared.begin(), declared.end(),
                                 [&](const ControllerParam& p) { return p.name == name; });
    if (it == declared.end()) {
      std::string list;
      for (const auto& p : declared)
        if (p.choices.empty()) list += (list.empty() ? "" : ", ") + p.name;
      throw std::invalid_argument("--params: " + plugin.name() + " has no parameter '" + name +
                                  "' (numeric ones: " + list + ")");
    }
    if (!it->choices.empty())
      throw std::invalid_argument("--params: " + name + " is a choice (" + it->range() +
                                  "), not a number: it cannot be tuned; fix it with --set");
    TunedParam p;
    p.name = name;
    // An open end is nudged inward by a millionth of the range: the plugin rejects the end
    // itself, and a gain closer to it than that is no different in practice.
    const double width = it->max - it->min;
    if (!std::isfinite(width) || !(width > 0))
      throw std::invalid_argument("--params: " + name + " has no finite range " + it->range() +
                                  " to search");
    p.lo = it->min_open ? it->min + 1e-6 * width : it->min;
    p.hi = it->max_open ? it->max - 1e-6 * width : it->max;
    result.params.push_back(p);
  }

  // Each scenario, resolved and flattened into overrides over the defaults.
  std::vector<std::vector<std::pair<std::string, std::string>>> flat;
  for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
    std::vector<std::string> o = spec.set;
    o.push_back("controller.name=" + spec.controller);
    const Scenario sc = load_scenario(spec.scenarios[s], o);
    if (s == 0) {
      // The start: the first scenario's values (a --params file or --set), else the defaults.
      const std::vector<double> resolved = plugin.resolve(sc.controller.params);
      for (TunedParam& p : result.params) {
        for (std::size_t k = 0; k < plugin.params().size(); ++k)
          if (plugin.params()[k].name == p.name) p.start = std::clamp(resolved[k], p.lo, p.hi);
      }
    }
    std::vector<std::pair<std::string, std::string>> keys;
    flatten(load_yaml(to_yaml(sc), "the resolved scenario"), "", keys);
    std::vector<std::string> as_set;
    for (const auto& [k, v] : keys) as_set.push_back(k + "=" + v);
    if (!(load_scenario("", as_set) == sc))
      throw std::logic_error("tune: " + spec.scenarios[s].string() +
                             " does not survive flattening into overrides");
    flat.push_back(std::move(keys));
  }
  FolderLock lock;  // one tuner per folder, to its end
  if (!options.out_dir.empty()) lock = prepare_output_dir(options.out_dir);

  Search search(spec, options, runner, result, std::move(flat), samples);
  std::vector<double> start;
  for (const TunedParam& p : result.params) start.push_back(p.start);
  try {
    search.at(start);  // always evaluated: the result is never worse than the defaults
  } catch (const StopSearch&) {
  }
  if (!search.spent()) {
    const std::size_t left = spec.budget - result.history.size();
    if (algorithm.global != kNone && algorithm.local != kNone) {
      search.stage(algorithm.global, std::max<std::size_t>(1, left * 6 / 10), 0);
      if (!search.spent()) search.stage(algorithm.local, spec.budget, 0.05);
    } else if (algorithm.global != kNone) {
      search.stage(algorithm.global, left, 0);
    } else {
      search.stage(algorithm.local, left, 0.1);
    }
  }

  if (!options.out_dir.empty() && !result.history.empty()) {
    const fs::path tuned = options.out_dir / "tuned.yaml";
    const fs::path history = options.out_dir / "history.csv";
    write_file_atomically(history, history_csv(result));
    write_file_atomically(tuned, tuned_yaml(spec, result));
    result.files = {tuned.string(), history.string()};
    if (options.plots)
      for (const fs::path& f : convergence_figure(result, options.out_dir))
        result.files.push_back(f.string());
  }
  return result;
}

std::string tuned_yaml(const TuneSpec& spec, const TuneResult& r) {
  if (r.history.empty()) throw std::logic_error("tuned_yaml: no evaluation");
  const Evaluation& best = r.history[r.best];
  const Evaluation& start = r.history.front();
  YAML::Emitter out;
  out << YAML::Comment(std::string("tracklab tune: ") +
                       (r.interrupted ? "INTERRUPTED, best so far" : "best") + " of " +
                       std::to_string(r.history.size()) + " evaluations; use with --params");
  out << YAML::BeginMap;
  out << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << spec.controller;
  for (std::size_t i = 0; i < r.params.size(); ++i)
    out << YAML::Key << r.params[i].name << YAML::Value << format_number(best.values[i]);
  out << YAML::EndMap;
  out << YAML::Key << "tune" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "objective" << YAML::Value << YAML::DoubleQuoted << r.objective.text;
  out << YAML::Key << "aggregate" << YAML::Value
      << (spec.aggregate == Aggregate::mean ? "mean" : "max");
  out << YAML::Key << "scenarios" << YAML::Value << YAML::BeginSeq;
  for (const fs::path& s : spec.scenarios) out << (s.empty() ? "(defaults)" : s.string());
  out << YAML::EndSeq;
  out << YAML::Key << "samples" << YAML::Value << spec.samples;
  out << YAML::Key << "seed" << YAML::Value << spec.seed;
  out << YAML::Key << "algorithm" << YAML::Value << r.algorithm;
  out << YAML::Key << "budget" << YAML::Value << spec.budget;
  out << YAML::Key << "evaluations" << YAML::Value << r.history.size();
  out << YAML::Key << "best_evaluation" << YAML::Value << best.index;
  out << YAML::Key << "value" << YAML::Value << format_number(best.objective);
  out << YAML::Key << "default_value" << YAML::Value
      << (start.status == "complete" ? format_number(start.objective) : "failed");
  out << YAML::Key << "interrupted" << YAML::Value << (r.interrupted ? "true" : "false");
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string format_tune_comparison(const TuneResult& r) {
  if (r.history.empty()) return "no evaluation ran\n";
  const Evaluation& d = r.history.front();
  const Evaluation& t = r.history[r.best];
  std::ostringstream o;
  char buf[256];
  auto cell = [](const Evaluation& e, double v) {
    char b[32];
    if (e.status != "complete") return std::string("failed");
    std::snprintf(b, sizeof b, "%.6g", v);
    return std::string(b);
  };
  std::snprintf(buf, sizeof buf, "%-28s %14s %14s\n", "", "default", "tuned");
  o << buf;
  std::snprintf(buf, sizeof buf, "%-28s %14s %14s\n", "objective", cell(d, d.objective).c_str(),
                cell(t, t.objective).c_str());
  o << buf;
  for (std::size_t i = 0; i < r.objective.terms.size(); ++i) {
    const ObjectiveTerm& term = r.objective.terms[i];
    const std::string label =
        "  " + term.metric + (term.weight == 1 ? "" : " (x" + format_number(term.weight) + ")");
    std::snprintf(buf, sizeof buf, "%-28s %14s %14s\n", label.c_str(), cell(d, d.terms[i]).c_str(),
                  cell(t, t.terms[i]).c_str());
    o << buf;
  }
  for (std::size_t i = 0; i < r.params.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%-28s %14s %14s\n", ("controller." + r.params[i].name).c_str(),
                  format_number(d.values[i]).c_str(), format_number(t.values[i]).c_str());
    o << buf;
  }
  if (d.status == "complete" && t.status == "complete" && d.objective != 0) {
    std::snprintf(buf, sizeof buf, "tuned/default objective: %.3f (evaluation %zu of %zu)\n",
                  t.objective / d.objective, t.index, r.history.size());
    o << buf;
  }
  return o.str();
}

}  // namespace tracklab::session
