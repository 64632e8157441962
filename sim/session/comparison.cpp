#include "sim/session/comparison.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>

#include "sim/core/atomic_file.hpp"
#include "sim/core/format.hpp"
#include "sim/session/backends.hpp"
#include "sim/session/run_notes.hpp"

namespace tracklab::session {

namespace fs = std::filesystem;

bool Comparison::complete() const {
  for (const auto& c : columns)
    if (c.outcome.status != RunStatus::complete) return false;
  return !columns.empty();
}

const ErrorComponents& ise_of(const Metrics& m, bool truth) {
  return truth && m.truth ? m.truth->ise : m.odometry.ise;
}

namespace {

std::string number(double v) {
  return format_number(v);
}

void write_tables(const Comparison& c, const fs::path& out_dir) {
  std::ostringstream csv, json;
  csv << "component,unit,source";
  for (const auto& col : c.columns) csv << ',' << col.controller;
  csv << '\n';
  for (bool truth : {false, true}) {
    for (const IseRow& r : kIseRows) {
      csv << r.name << ',' << r.unit << ',' << (truth ? "truth" : "odometry");
      for (const auto& col : c.columns) {
        const Metrics& m = col.outcome.metrics;
        csv << ',' << ((truth && !m.truth) ? "" : number(ise_of(m, truth).*r.field));
      }
      csv << '\n';
    }
  }
  // A table of runs cut short says so: its numbers are not comparable with a whole run's.
  if (!c.complete()) {
    csv << "status,,";
    for (const auto& col : c.columns) csv << ',' << status_name(col.outcome.status);
    csv << '\n';
  }
  json << "{\n  \"title\": " << json_quoted(c.title) << ",\n  \"index\": \"ISE, paper eq. 43\",\n"
       << "  \"units\": {\"e_x\": \"m^2\", \"e_y\": \"m^2\", \"e_v\": \"m^2/s^2\", "
          "\"e_w\": \"rad^2/s^2\"},\n  \"complete\": "
       << (c.complete() ? "true" : "false") << ",\n  \"controllers\": {";
  for (std::size_t i = 0; i < c.columns.size(); ++i) {
    const Metrics& m = c.columns[i].outcome.metrics;
    json << (i ? "," : "") << "\n    " << json_quoted(c.columns[i].controller) << ": {";
    for (bool truth : {false, true}) {
      json << (truth ? ", " : "") << '"' << (truth ? "truth" : "odometry") << "\": ";
      if (truth && !m.truth) {
        json << "null";
        continue;
      }
      const ErrorComponents& e = ise_of(m, truth);
      json << "{\"e_x\": " << number(e.e_x) << ", \"e_y\": " << number(e.e_y)
           << ", \"e_v\": " << number(e.e_v) << ", \"e_w\": " << number(e.e_w) << '}';
    }
    json << '}';
  }
  json << "\n  }\n}\n";
  write_file_atomically(out_dir / "ise.csv", csv.str());
  write_file_atomically(out_dir / "ise.json", json.str());
}

}  // namespace

Comparison run_comparison(const std::string& title, const Scenario& base,
                          const std::vector<std::string>& controllers,
                          const std::optional<fs::path>& models, const fs::path& out_dir,
                          const RecordingOptions& recording_options, const RunControl& control,
                          const ControllerFactory& factory,
                          const std::map<std::string, ControllerParams>& own_params) {
  Comparison c;
  c.title = title;
  std::vector<PreparedRun> prepared;
  prepared.reserve(controllers.size());
  std::vector<fs::path> dirs;
  if (!backend_kind(base.backend).simulated)
    throw std::runtime_error(
        "backend: compare races its controllers side by side in simulation; "
        "run them one at a time on '" +
        base.backend + "'");
  std::map<std::string, bool> declared;  // controller.<param> -> some plugin takes it
  for (const auto& kv : base.controller.params) declared[kv.first] = false;
  for (const std::string& name : controllers) {
    Scenario s = base;
    s.controller.name = name;
    if (const auto own = own_params.find(name); own != own_params.end())
      for (const auto& [k, v] : own->second) s.controller.params[k] = v;
    // A --set controller.k_x=... goes to every plugin that declares k_x.
    prepared.push_back(prepare_run(s, models, {}, true, factory));
    for (const std::string& w : run_warnings(prepared.back()))
      if (std::find(c.warnings.begin(), c.warnings.end(), w) == c.warnings.end())
        c.warnings.push_back(w);
    for (const auto& p : prepared.back().controller->params())
      if (declared.count(p.name)) declared[p.name] = true;
    // A controller given by path gets its folder by file stem.
    const fs::path dir = out_dir / fs::path(name).stem();
    if (std::find(dirs.begin(), dirs.end(), dir) != dirs.end())
      throw std::runtime_error("--controllers: '" + name + "' would share the folder " +
                               dir.string() + " with another column");
    dirs.push_back(dir);
  }
  for (const auto& [param, used] : declared)
    if (!used)
      throw std::runtime_error("controller." + param +
                               ": no controller of the comparison takes it");
  std::vector<PreparedRun*> runs;
  for (auto& p : prepared) runs.push_back(&p);
  const FolderLock lock = prepare_output_dir(out_dir);  // through the tables and figures
  Recording recording(recording_options, runs);
  std::vector<RunOutcome> outcomes = execute_runs(runs, dirs, &recording, control);
  recording.finish();
  recording.plot(dirs, out_dir);
  for (std::size_t i = 0; i < runs.size(); ++i)
    c.columns.push_back({prepared[i].scenario.controller.name, std::move(outcomes[i]), dirs[i]});
  write_tables(c, out_dir);
  c.files = recording.files();
  c.figure_errors = recording.figure_errors();
  return c;
}

std::string format_ise_table(const Comparison& c, bool truth,
                             const std::vector<ErrorComponents>* paper) {
  std::ostringstream o;
  char buf[64];
  o << c.title << " - ISE (paper eq. 43), " << (truth ? "ground truth" : "odometry") << "\n";
  if (!c.complete()) {
    o << "INTERRUPTED: not every run reached its end (";
    for (std::size_t i = 0; i < c.columns.size(); ++i)
      o << (i ? ", " : "") << c.columns[i].controller << " "
        << status_name(c.columns[i].outcome.status);
    o << "); these numbers are of cut-short runs\n";
  }
  std::snprintf(buf, sizeof buf, "%-5s %-10s", "", "unit");
  o << buf;
  for (const auto& col : c.columns) {
    std::snprintf(buf, sizeof buf, " %14s", col.controller.c_str());
    o << buf;
  }
  if (paper)
    for (const auto& col : c.columns) {
      std::snprintf(buf, sizeof buf, " %14s", ("paper " + col.controller).c_str());
      o << buf;
    }
  o << '\n';
  for (const IseRow& r : kIseRows) {
    std::snprintf(buf, sizeof buf, "%-5s %-10s", r.name, r.unit);
    o << buf;
    for (const auto& col : c.columns) {
      if (truth && !col.outcome.metrics.truth)
        std::snprintf(buf, sizeof buf, " %14s", "n/a");
      else
        std::snprintf(buf, sizeof buf, " %14.4f", ise_of(col.outcome.metrics, truth).*r.field);
      o << buf;
    }
    if (paper)
      for (const auto& p : *paper) {
        std::snprintf(buf, sizeof buf, " %14.4f", p.*r.field);
        o << buf;
      }
    o << '\n';
  }
  return o.str();
}

}  // namespace tracklab::session
