#include "sim/batch/sweep.hpp"

#include "sim/session/backends.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "render/plots.hpp"
#include "sim/batch/point_process.hpp"
#include "sim/batch/runs_table.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/core/format.hpp"
#include "sim/experiment/controller_plugin.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::session {
namespace {

namespace fs = std::filesystem;

void add_components(std::map<std::string, double>& out, const std::string& prefix,
                    const ErrorComponents& e) {
  out[prefix + ".e_x"] = e.e_x;
  out[prefix + ".e_y"] = e.e_y;
  out[prefix + ".e_v"] = e.e_v;
  out[prefix + ".e_w"] = e.e_w;
}

void add_indices(std::map<std::string, double>& out, const std::string& source,
                 const ErrorIndices& i) {
  add_components(out, "ise." + source, i.ise);
  add_components(out, "iae." + source, i.iae);
  add_components(out, "itae." + source, i.itae);
  out["rms_position_error." + source] = i.rms_position_error;
  out["max_position_error." + source] = i.max_position_error;
  out["rms_heading_error." + source] = i.rms_heading_error;
}

// A number as runs.csv and the wire write it: shortest round-trip digits, empty when not finite.
std::string cell(double v) {
  return std::isfinite(v) ? format_number(v) : std::string();
}

double parse_double(const std::string& s, const std::string& where) {
  if (s.empty()) return std::nan("");
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size())
    throw std::runtime_error(where + ": '" + s + "' is not a number");
  return v;
}

std::string describe_point(const SweepPoint& p) {
  std::string s = "run " + std::to_string(p.index);
  std::string inner = p.controller.empty() ? "" : "controller " + p.controller;
  for (const auto& [k, v] : p.values) inner += (inner.empty() ? "" : ", ") + k + "=" + v;
  return inner.empty() ? s : s + " (" + inner + ")";
}

// The controller's name as runs.csv and the summary show it: a plugin given by path by its file.
std::string controller_label(const std::string& name) {
  if (name.find('/') == std::string::npos) return name;
  std::string stem = fs::path(name).stem().string();
  if (stem.rfind("libtracklab_", 0) == 0) stem = stem.substr(12);
  return stem;
}

// The metric columns: every field flatten_metrics() gives a simulated run (ground truth present).
std::vector<std::string> metric_columns() {
  Metrics m;
  m.truth = ErrorIndices{};
  std::vector<std::string> out;
  for (const auto& [name, _] : flatten_metrics(m)) out.push_back(name);
  return out;
}

std::vector<std::string> header_of(const SweepSpec& spec) {
  std::vector<std::string> h{"index", "seed", "controller"};
  for (const GridAxis& a : spec.grid) h.push_back(a.key);
  for (const RandomAxis& a : spec.random) h.push_back(a.key);
  h.push_back("status");
  h.push_back("error");
  for (const std::string& m : metric_columns()) h.push_back(m);
  h.push_back("fingerprint");
  return h;
}

// What a row was run from, so that a resume never mixes experiments: the first 16 hex digits of
// the SHA-256 of the resolved scenario (every key, the controller's parameters resolved), the
// plugin binary's SHA-256 and the point's seed.
// What is hashed, but the seed: one per distinct scenario of the sweep.
std::string fingerprint_text(const Scenario& s, const Controller& plugin,
                             const std::vector<double>& params) {
  std::string text = to_yaml(s) + "\nparameters:";
  for (double v : params) text += " " + format_number(v);
  return text + "\nplugin: " + plugin.sha256() + "\n";
}

std::string fingerprint(const std::string& text, std::uint64_t seed) {
  return sha256_hex(text + "seed: " + std::to_string(seed) + "\n").substr(0, 16);
}

std::vector<std::string> fields_of(const SweepRow& row, const std::string& fingerprint) {
  std::vector<std::string> f{std::to_string(row.point.index), std::to_string(row.point.seed),
                             row.point.controller};
  for (const auto& [_, v] : row.point.values) f.push_back(v);
  f.push_back(row.status);
  f.push_back(row.error);
  for (const std::string& m : metric_columns()) {
    const auto it = row.metrics.find(m);
    f.push_back(it == row.metrics.end() ? std::string() : cell(it->second));
  }
  f.push_back(fingerprint);
  return f;
}

// The rows a runs file holds, as SweepRows on the spec's points.
std::vector<SweepRow> rows_of(const fs::path& file, const std::vector<SweepPoint>& points) {
  const RunsFile runs = read_runs(file);
  const std::size_t n_values = points.empty() ? 0 : points.front().values.size();
  const std::size_t first_metric = 3 + n_values + 2;
  std::vector<SweepRow> out;
  for (const auto& [index, line] : runs.rows) {
    if (index >= points.size())
      throw std::runtime_error(file.string() + ": run " + std::to_string(index) +
                               " is not a run of this sweep");
    const auto f = csv_fields(line);
    if (f.size() != runs.header.size())
      throw std::runtime_error(file.string() + ": run " + std::to_string(index) + ": " +
                               std::to_string(f.size()) + " fields, the header has " +
                               std::to_string(runs.header.size()));
    SweepRow row;
    row.point = points[index];
    row.status = f[3 + n_values];
    row.error = f[4 + n_values];
    for (std::size_t c = first_metric; c + 1 < f.size(); ++c)  // the last: the fingerprint
      if (!f[c].empty())
        row.metrics[runs.header[c]] =
            parse_double(f[c], file.string() + ": run " + std::to_string(index));
    out.push_back(std::move(row));
  }
  return out;
}

// Refuses, before anything runs, what would fail every run or stop the sweep: a scenario that
// does not load, a controller that is not there, a parameter unknown or out of its range.
// Returns each point's fingerprint, by index.
std::map<std::size_t, std::string> check_points(const SweepSpec& spec,
                                                const std::vector<SweepPoint>& points) {
  std::map<std::string, Controller> plugins;
  std::map<std::vector<std::string>, std::string> seen;  // overrides -> fingerprint_text
  std::map<std::size_t, std::string> fingerprints;
  for (const SweepPoint& p : points) {
    const std::vector<std::string> o = overrides(spec, p);
    auto known = seen.find(o);
    if (known != seen.end()) {
      fingerprints[p.index] = fingerprint(known->second, p.seed);
      continue;
    }
    try {
      const Scenario s = load_scenario(spec.config, o);
      if (!session::backend_kind(s.backend).simulated)
        throw std::runtime_error("backend: a sweep runs in simulation (sim or model), not '" +
                                 s.backend + "'");
      auto it = plugins.find(s.controller.name);
      if (it == plugins.end())
        it = plugins.emplace(s.controller.name, Controller::load(s.controller.name)).first;
      const std::vector<double> params = it->second.resolve(s.controller.params);
      fingerprints[p.index] =
          fingerprint(seen[o] = fingerprint_text(s, it->second, params), p.seed);
    } catch (const std::exception& e) {
      throw std::invalid_argument(describe_point(p) + ": " + e.what());
    }
  }
  return fingerprints;
}

// Refuses, before anything runs, a runs file whose rows were not run from these points: an index
// the sweep does not have, or a fingerprint other than its point's (the spec, the scenario file
// or the plugin changed since, or a row came from another sweep).
void check_resumed_rows(const fs::path& file, const std::map<std::size_t, std::string>& expected) {
  const RunsFile runs = read_runs(file);
  for (const auto& [index, line] : runs.rows) {
    const auto it = expected.find(index);
    if (it == expected.end())
      throw std::invalid_argument("--resume: " + file.string() + ": run " + std::to_string(index) +
                                  " is not a run of this sweep");
    const std::vector<std::string> f = csv_fields(line);
    const std::string had = f.empty() ? std::string() : f.back();
    if (had != it->second)
      throw std::invalid_argument(
          "--resume: " + file.string() + ": run " + std::to_string(index) +
          " was run from another point (fingerprint " + (had.empty() ? "(none)" : had) +
          ", this sweep's is " + it->second +
          "): the spec, the scenario or the plugin changed since; finish it into another --out");
  }
}

}  // namespace

std::vector<std::string> headline_metrics(const std::vector<SweepSummary>& summary) {
  const std::string src = [&] {
    for (const auto& s : summary)
      if (s.metrics.count("ise.truth.e_x") && s.metrics.at("ise.truth.e_x").count > 0)
        return "truth";
    return "odometry";
  }();
  return {"ise." + src + ".e_x", "ise." + src + ".e_y", "ise." + src + ".e_v",
          "ise." + src + ".e_w", "max_position_error." + src};
}

namespace {

bool is_number(const std::string& s) {
  if (s.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(v);
}

// Heat maps of position ISE over a 2-D numeric grid, one per controller; box plots of the
// headline metrics per controller when random axes or samples spread the runs.
std::vector<fs::path> draw_figures(const SweepSpec& spec, const std::vector<SweepRow>& rows,
                                   const std::vector<SweepSummary>& summary,
                                   const fs::path& out_dir) {
  std::vector<fs::path> files;
  const auto head = headline_metrics(summary);
  const std::string src = head.front().substr(4, head.front().find('.', 4) - 4);
  if (spec.grid.size() == 2) {
    const GridAxis &ax = spec.grid[0], &ay = spec.grid[1];
    bool numeric = true;
    for (const auto* a : {&ax, &ay})
      for (const auto& v : a->values) numeric = numeric && is_number(v);
    if (numeric) {
      const std::size_t nx = ax.values.size(), ny = ay.values.size();
      for (const std::string& controller : spec.controllers) {
        // Mean over samples of ise e_x + e_y at each grid point, complete runs only.
        std::vector<double> sum(nx * ny, 0), count(nx * ny, 0), failed(nx * ny, 0);
        for (const SweepRow& r : rows) {
          if (r.point.controller != controller) continue;
          const std::size_t g = r.point.grid_point;  // = ix * ny + iy, first axis slowest
          const std::size_t cell_index = (g % ny) * nx + g / ny;
          if (r.status != "complete") {
            failed[cell_index] += 1;
            continue;
          }
          const auto ex = r.metrics.find("ise." + src + ".e_x");
          const auto ey = r.metrics.find("ise." + src + ".e_y");
          if (ex == r.metrics.end() || ey == r.metrics.end()) continue;
          sum[cell_index] += ex->second + ey->second;
          count[cell_index] += 1;
        }
        render::HeatMap map;
        for (const auto& v : ax.values) map.x.push_back(std::strtod(v.c_str(), nullptr));
        for (const auto& v : ay.values) map.y.push_back(std::strtod(v.c_str(), nullptr));
        map.values.resize(nx * ny);
        map.failed.resize(nx * ny);
        for (std::size_t i = 0; i < nx * ny; ++i) {
          map.values[i] = count[i] > 0 ? sum[i] / count[i] : std::nan("");
          map.failed[i] = failed[i] > 0;
        }
        map.x_label = ax.key;
        map.y_label = ay.key;
        map.value_label = "ISE e_x + e_y (" + src + ", m^2)";
        map.title = controller_label(controller) + ": ISE e_x + e_y (" + src +
                    (spec.samples > 1 ? ", mean over samples" : "") + ")";
        const auto written =
            render::write_heat_map(map, out_dir / ("heatmap-" + controller_label(controller)));
        files.insert(files.end(), written.begin(), written.end());
      }
    }
  }
  if (!spec.random.empty() || spec.samples > 1) {
    std::vector<render::DistributionPanel> panels;
    for (const std::string& metric : head) {
      render::DistributionPanel panel;
      panel.title = metric;
      panel.y_label = metric;
      for (const std::string& controller : spec.controllers) {
        render::Distribution d;
        d.label = controller_label(controller);
        for (const SweepRow& r : rows) {
          if (r.point.controller != controller || r.status != "complete") continue;
          const auto it = r.metrics.find(metric);
          if (it != r.metrics.end()) d.values.push_back(it->second);
        }
        panel.groups.push_back(std::move(d));
      }
      panels.push_back(std::move(panel));
    }
    const auto written = render::write_distributions(panels, out_dir / "distribution");
    files.insert(files.end(), written.begin(), written.end());
  }
  return files;
}

std::string summary_csv(const std::vector<SweepSummary>& summary) {
  std::string out = csv_line({"controller", "metric", "runs", "failures", "count", "mean", "sd",
                              "median", "p5", "p95", "worst"});
  for (const SweepSummary& s : summary)
    for (const auto& [metric, m] : s.metrics)
      out += csv_line({s.controller, metric, std::to_string(s.runs), std::to_string(m.failures),
                       std::to_string(m.count), format_number(m.mean), format_number(m.sd),
                       format_number(m.median), format_number(m.p5), format_number(m.p95),
                       format_number(m.worst)});
  return out;
}

class ThreadRunner final : public PointRunner {
 public:
  ThreadRunner(unsigned jobs, std::vector<std::string> worker)
      : jobs_(jobs), worker_(std::move(worker)) {}

  void run(const SweepSpec& spec, const std::vector<SweepPoint>& points,
           const PointOptions& options, const std::function<void(const SweepRow&)>& done) override {
    PointOptions o = options;
    if (o.worker.empty()) o.worker = worker_;
    run_on_threads(jobs_, spec, points, o, done);
  }

 private:
  unsigned jobs_;
  std::vector<std::string> worker_;
};

}  // namespace

std::map<std::string, double> flatten_metrics(const Metrics& m) {
  std::map<std::string, double> out;
  if (m.truth) add_indices(out, "truth", *m.truth);
  add_indices(out, "odometry", m.odometry);
  out["control_effort.v"] = m.effort_v;
  out["control_effort.w"] = m.effort_w;
  out["control_effort.dv"] = m.effort_dv;
  out["control_effort.dw"] = m.effort_dw;
  out["collisions"] = static_cast<double>(m.collisions);  // so a sweep or tune can count them
  out["safety.clamped_time"] = m.clamped_time;            // s of the command changed by the caps
  out["samples"] = static_cast<double>(m.samples);
  out["t_f"] = m.t_f;
  return out;
}

SweepRow run_point(const SweepSpec& spec, const SweepPoint& point, const PointOptions& options) {
  if (!options.worker.empty()) return run_point_in_process(spec, point, options);
  SweepRow row;
  row.point = point;
  fs::path dir, running;
  try {
    const Scenario scenario = load_scenario(spec.config, overrides(spec, point));
    PreparedRun run = prepare_run(scenario, options.models);
    if (!options.runs_dir.empty() && options.keep != "none") {
      dir = options.runs_dir / std::to_string(point.index);
      running = options.runs_dir / (std::to_string(point.index) + ".running");
      std::error_code ec;
      fs::remove_all(running, ec);
    }
    std::vector<fs::path> dirs;
    if (!running.empty()) dirs.push_back(running);
    const RunOutcome outcome =
        execute_runs({&run}, dirs, nullptr, RunControl{options.stop, {}, {}}).front();
    if (outcome.metrics.samples > 0) row.metrics = flatten_metrics(outcome.metrics);
    switch (outcome.status) {
      case RunStatus::complete: {
        const ErrorIndices& e =
            outcome.metrics.truth ? *outcome.metrics.truth : outcome.metrics.odometry;
        row.status = "complete";
        if (!std::isfinite(e.max_position_error) ||
            e.max_position_error > options.diverged_position_error) {
          row.status = "failed";
          row.error = "diverged: the robot went " + format_number(e.max_position_error) +
                      " m from its reference (more than " +
                      format_number(options.diverged_position_error) + " m)";
        }
        break;
      }
      case RunStatus::interrupted:
        row.status = "interrupted";
        break;
      case RunStatus::failed:
      case RunStatus::fenced:
      case RunStatus::overrun:
        row.status = "failed";
        row.error = outcome.error;
        break;
      case RunStatus::running:
        row.status = "failed";
        row.error = "the run did not end";
        break;
    }
  } catch (const IoError& e) {
    row.status = kOutputLost;
    row.error = e.what();
  } catch (const std::exception& e) {
    row.status = "failed";
    row.error = e.what();
  } catch (...) {
    row.status = "failed";
    row.error = "unknown exception";
  }
  if (!running.empty()) {
    std::error_code ec;
    const bool keep =
        row.status != "interrupted" && (options.keep == "all" || row.status == "failed");
    if (keep && fs::exists(running, ec)) {
      fs::remove_all(dir, ec);  // a resumed sweep may have left an older copy
      fs::rename(running, dir, ec);
    } else {
      fs::remove_all(running, ec);
    }
  }
  return row;
}

void run_on_threads(unsigned jobs, const SweepSpec& spec, const std::vector<SweepPoint>& points,
                    const PointOptions& options, const std::function<void(const SweepRow&)>& done) {
  if (points.empty()) return;
  unsigned n = jobs ? jobs : std::max(1u, std::thread::hardware_concurrency());
  n = static_cast<unsigned>(std::min<std::size_t>(n, points.size()));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> abort{false};  // done() threw: no new points
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<SweepRow> queue;
  unsigned running = n;
  {
    std::vector<std::jthread> workers;
    for (unsigned w = 0; w < n; ++w)
      workers.emplace_back([&] {
        for (;;) {
          if (abort || options.stop.stop_requested()) break;
          const std::size_t i = next++;
          if (i >= points.size()) break;
          SweepRow row = run_point(spec, points[i], options);  // never throws
          if (row.status == "interrupted") continue;
          const std::lock_guard lock(mutex);
          queue.push_back(std::move(row));
          ready.notify_one();
        }
        const std::lock_guard lock(mutex);
        --running;
        ready.notify_one();
      });
    std::exception_ptr error;
    for (;;) {
      std::deque<SweepRow> batch;
      {
        std::unique_lock lock(mutex);
        ready.wait(lock, [&] { return !queue.empty() || running == 0; });
        if (queue.empty() && running == 0) break;
        batch.swap(queue);
      }
      for (const SweepRow& row : batch) {
        if (error) break;
        try {
          done(row);
        } catch (...) {
          error = std::current_exception();
          abort = true;
        }
      }
    }
    workers.clear();  // joins
    if (error) std::rethrow_exception(error);
  }
}

std::unique_ptr<PointRunner> make_thread_runner(unsigned jobs, std::vector<std::string> worker) {
  return std::make_unique<ThreadRunner>(jobs, std::move(worker));
}

SweepSpec resolve_spec(const SweepSpec& spec) {
  validate(spec);
  SweepSpec r = spec;
  if (!r.config.empty()) r.config = fs::absolute(r.config).lexically_normal();
  if (r.controllers.empty())
    r.controllers.push_back(load_scenario(r.config, r.set).controller.name);
  run_count(r);  // throws when absurd
  return r;
}

std::string row_to_text(const SweepRow& row) {
  std::string out = std::to_string(row.point.index) + "\n" + row.status + "\n";
  for (char c : row.error) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '\n')
      out += "\\n";
    else
      out += c;
  }
  out += "\n";
  for (const auto& [k, v] : row.metrics) out += k + " " + format_number(v) + "\n";
  return out;
}

SweepRow row_from_text(const std::string& text, const SweepPoint& point) {
  std::istringstream in(text);
  std::string line;
  SweepRow row;
  std::getline(in, line);
  if (line != std::to_string(point.index))
    throw std::runtime_error("sweep: a row for run '" + line + "' where run " +
                             std::to_string(point.index) + " was expected");
  row.point = point;
  std::getline(in, row.status);
  std::getline(in, line);
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (line[i] == '\\' && i + 1 < line.size()) {
      row.error += line[i + 1] == 'n' ? '\n' : line[i + 1];
      ++i;
    } else {
      row.error += line[i];
    }
  }
  while (std::getline(in, line)) {
    const auto space = line.find(' ');
    if (space == std::string::npos) continue;
    row.metrics[line.substr(0, space)] = std::strtod(line.c_str() + space + 1, nullptr);
  }
  return row;
}

void check_sweep(const SweepSpec& spec) {
  const SweepSpec resolved = resolve_spec(spec);
  check_points(resolved, expand(resolved));
}

SweepResult run_sweep(const SweepSpec& input, const SweepOptions& options, PointRunner& runner) {
  const SweepSpec spec = resolve_spec(input);
  const std::vector<SweepPoint> points = expand(spec);
  const std::map<std::size_t, std::string> fingerprints = check_points(spec, points);

  const fs::path& out = options.out_dir;
  const fs::path spec_file = out / "sweep.yaml", partial = out / "runs.csv.partial",
                 final_csv = out / "runs.csv";
  std::error_code ec;
  const bool had_partial = fs::exists(partial, ec), had_final = fs::exists(final_csv, ec);
  if (options.resume) {
    if (!fs::exists(spec_file, ec))
      throw std::invalid_argument("--resume: " + spec_file.string() +
                                  " does not exist: nothing to resume");
    SweepSpec before;
    try {
      before = load_sweep_spec(spec_file);
    } catch (const std::exception& e) {
      throw std::invalid_argument(std::string("--resume: ") + e.what());
    }
    if (!(before == spec))
      throw std::invalid_argument("--resume: " + spec_file.string() +
                                  " describes another sweep than these flags; resume with "
                                  "--spec " +
                                  spec_file.string() + " --resume");
  } else if (had_partial || had_final || fs::exists(spec_file, ec)) {
    throw std::invalid_argument(out.string() +
                                " already holds a sweep; --resume finishes it, or choose another "
                                "--out");
  }
  const FolderLock lock = prepare_output_dir(out);  // one sweep per folder, to its end
  SweepResult result;
  const std::string yaml = to_yaml(spec);
  if (!options.resume) write_file_atomically(spec_file, yaml);
  result.files.push_back(spec_file.string());
  if (options.resume && !had_partial && had_final) fs::copy_file(final_csv, partial);

  std::vector<SweepPoint> todo;
  {
    RunsTable table(partial, header_of(spec));
    if (options.resume) check_resumed_rows(partial, fingerprints);
    const std::set<std::size_t> have = table.completed();
    for (const SweepPoint& p : points)
      if (!have.count(p.index)) todo.push_back(p);

    PointOptions po;
    po.models = options.models;
    po.runs_dir = out / "runs";
    po.keep = spec.keep;
    po.stop = options.stop;
    po.run_timeout = options.run_timeout;
    if (spec.keep != "none") fs::create_directories(po.runs_dir);

    SweepProgress progress;
    progress.total = points.size();
    progress.done = have.size();
    const auto start = std::chrono::steady_clock::now();
    if (options.progress) options.progress(progress);
    runner.run(spec, todo, po, [&](const SweepRow& row) {
      if (row.status == kOutputLost)
        throw IoError(
            describe_point(row.point) + ": its outputs could not be written: " + row.error +
            "; the sweep stopped (--resume retries the runs not in " + partial.string() + ")");
      table.append(fields_of(row, fingerprints.at(row.point.index)));
      ++progress.done;
      if (row.status != "complete") ++progress.failed;
      progress.elapsed_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (options.progress) options.progress(progress);
    });
    result.complete = table.completed().size() == points.size();
  }
  result.rows = rows_of(partial, points);
  if (!result.complete) {
    result.files.push_back(partial.string());
    return result;
  }
  write_sorted(partial, final_csv);
  fs::remove(partial, ec);
  result.files.push_back(final_csv.string());

  for (const std::string& controller : spec.controllers) {
    SweepSummary s;
    s.controller = controller;
    std::map<std::string, std::vector<double>> values;
    for (const std::string& m : metric_columns()) values[m];
    for (const SweepRow& r : result.rows) {
      if (r.point.controller != controller) continue;
      ++s.runs;
      if (r.status != "complete") {
        ++s.failures;
        continue;
      }
      for (const auto& [m, v] : r.metrics) values[m].push_back(v);
    }
    for (auto& [m, v] : values) s.metrics[m] = summarize(std::move(v), s.failures);
    result.summary.push_back(std::move(s));
  }
  write_file_atomically(out / "summary.csv", summary_csv(result.summary));
  result.files.push_back((out / "summary.csv").string());
  if (spec.controllers.size() > 1) {
    result.paired = paired_differences(spec, result.rows, headline_metrics(result.summary));
    std::string csv = csv_line({"controller", "baseline", "metric", "pairs", "failures",
                                "mean_difference", "ci_lo", "ci_hi", "n", "w_plus", "p", "exact"});
    for (const SweepPaired& p : result.paired)
      csv += csv_line({controller_label(p.controller), controller_label(p.baseline), p.metric,
                       std::to_string(p.pairs), std::to_string(p.failures), cell(p.mean_difference),
                       cell(p.ci.lo), cell(p.ci.hi), std::to_string(p.test.n), cell(p.test.w_plus),
                       cell(p.test.p), p.test.exact ? "true" : "false"});
    write_file_atomically(out / "paired.csv", csv);
    result.files.push_back((out / "paired.csv").string());
  }
  if (options.plots)
    for (const fs::path& f : draw_figures(spec, result.rows, result.summary, out))
      result.files.push_back(f.string());
  return result;
}

std::vector<SweepPaired> paired_differences(const SweepSpec& spec,
                                            const std::vector<SweepRow>& rows,
                                            const std::vector<std::string>& metrics) {
  std::vector<SweepPaired> out;
  if (spec.controllers.size() < 2) return out;
  const std::string& base = spec.controllers.front();
  // (grid point, sample) -> row, per controller.
  std::map<std::string, std::map<std::pair<std::size_t, std::size_t>, const SweepRow*>> by;
  for (const SweepRow& r : rows) by[r.point.controller][{r.point.grid_point, r.point.sample}] = &r;
  constexpr double inf = std::numeric_limits<double>::infinity();
  const auto value = [&](const SweepRow& r, const std::string& m) {
    if (r.status != "complete") return inf;
    const auto it = r.metrics.find(m);
    return it == r.metrics.end() ? inf : it->second;
  };
  for (std::size_t c = 1; c < spec.controllers.size(); ++c)
    for (const std::string& m : metrics) {
      SweepPaired p;
      p.controller = spec.controllers[c], p.baseline = base, p.metric = m;
      std::vector<double> d, both;
      for (const auto& [key, row] : by[p.controller]) {
        const auto other = by[base].find(key);
        if (other == by[base].end()) continue;
        const double x = value(*row, m), y = value(*other->second, m);
        ++p.pairs;
        const bool fx = !std::isfinite(x), fy = !std::isfinite(y);
        p.failures += fx || fy;
        d.push_back(fx && fy ? 0 : fx ? inf : fy ? -inf : x - y);
        if (!fx && !fy) both.push_back(x - y);
      }
      double sum = 0;
      for (double v : both) sum += v;
      p.mean_difference = both.empty() ? std::nan("") : sum / static_cast<double>(both.size());
      p.ci = bootstrap_mean(both, spec.seed + c);
      p.test = wilcoxon_signed_rank(d);
      out.push_back(std::move(p));
    }
  return out;
}

std::string format_paired(const std::vector<SweepPaired>& paired) {
  std::ostringstream out;
  char buf[320];
  std::string last;
  for (const SweepPaired& p : paired) {
    if (p.controller != last) {
      std::snprintf(buf, sizeof buf,
                    "%s - %s, paired on the same robots (%zu pairs, %zu with a failure):\n"
                    "  %-28s %11s %25s %10s\n",
                    controller_label(p.controller).c_str(), controller_label(p.baseline).c_str(),
                    p.pairs, p.failures, "metric", "mean diff", "95 % bootstrap CI", "Wilcoxon p");
      out << buf;
      last = p.controller;
    }
    std::snprintf(buf, sizeof buf, "  %-28s %11.4g   [%10.4g, %10.4g] %10.3g%s\n", p.metric.c_str(),
                  p.mean_difference, p.ci.lo, p.ci.hi, p.test.p, p.test.p < 0.05 ? " *" : "");
    out << buf;
  }
  if (!paired.empty()) out << "  (* p < 0.05, one test per metric, not corrected for several)\n";
  return out.str();
}

std::string format_summary(const std::vector<SweepSummary>& summary,
                           const std::vector<std::string>& metrics) {
  std::ostringstream out;
  char buf[256];
  for (const SweepSummary& s : summary) {
    std::snprintf(buf, sizeof buf, "%s: %zu runs, %zu failed\n",
                  controller_label(s.controller).c_str(), s.runs, s.failures);
    out << buf;
    std::snprintf(buf, sizeof buf, "  %-28s %11s %11s %11s %11s %11s %11s %8s\n", "metric", "mean",
                  "sd", "median", "p5", "p95", "worst", "failures");
    out << buf;
    for (const std::string& name : metrics) {
      const auto it = s.metrics.find(name);
      if (it == s.metrics.end()) continue;
      const Summary& m = it->second;
      std::snprintf(buf, sizeof buf, "  %-28s %11.4g %11.4g %11.4g %11.4g %11.4g %11.4g %8zu\n",
                    name.c_str(), m.mean, m.sd, m.median, m.p5, m.p95, m.worst, m.failures);
      out << buf;
    }
  }
  return out.str();
}

}  // namespace tracklab::session
