#include "sim/calibrate/log.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sim/core/csv.hpp"
#include "sim/core/format.hpp"
#include "sim/core/yaml_keys.hpp"

namespace tracklab::calibrate {
namespace {

const std::vector<std::string>& excite_columns() {
  static const std::vector<std::string> cols = split(excite_csv_header(), ',');
  return cols;
}

std::string where(const std::filesystem::path& file, int line) {
  return file.string() + ":" + std::to_string(line);
}

double parse_number(const std::string& s, const std::filesystem::path& file, int line,
                    const std::string& column) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (s.empty() || used != s.size())
    throw std::runtime_error(where(file, line) + ": " + column + ": expected a number, got '" + s +
                             "'");
  return v;
}

// The rows' clock, checked: strictly one period apart, within half a period.
void check_clock(const CommandLog& log) {
  const double T = log.period;
  for (std::size_t i = 1; i < log.rows.size(); ++i) {
    const LogRow& a = log.rows[i - 1];
    const LogRow& b = log.rows[i];
    const double dt = b.t - a.t;
    const std::string at = where(log.file, b.line);
    char buf[240];
    if (std::abs(dt) < 1e-9 * T) {
      std::snprintf(buf, sizeof buf,
                    ": report at t = %g s repeated (the row before, line %d, has the same robot "
                    "time): a duplicated report",
                    b.t, a.line);
      throw std::runtime_error(at + buf);
    }
    if (dt < 0) {
      std::snprintf(buf, sizeof buf,
                    ": the robot's clock jumps back from %g s to %g s (expected %g s, one period "
                    "on)",
                    a.t, b.t, a.t + T);
      throw std::runtime_error(at + buf);
    }
    const double periods = dt / T;
    if (std::abs(periods - 1) > 0.5) {
      const long n = std::lround(periods) - 1;
      if (periods > 1 && periods <= 20.5 && std::abs(periods - std::round(periods)) < 0.25)
        std::snprintf(buf, sizeof buf,
                      ": %ld report(s) missing between t = %g s and t = %g s (one every %g s "
                      "expected)",
                      n, a.t, b.t, T);
      else
        std::snprintf(buf, sizeof buf,
                      ": the robot's clock jumps from %g s to %g s (one period, %g s, expected)",
                      a.t, b.t, T);
      throw std::runtime_error(at + buf);
    }
  }
}

// The rows of a log with a header; a truncated last row or a row of the wrong length is named by
// its line.
CsvTable read_table(const std::filesystem::path& file) {
  CsvTable t = read_csv_table(file);
  if (t.truncated)
    throw std::runtime_error(where(file, t.lines.empty() ? 1 : static_cast<int>(t.lines.back())) +
                             ": the last row has no line end: the log is truncated");
  for (std::size_t i = 0; i < t.rows.size(); ++i)
    if (t.rows[i].size() != t.header.size())
      throw std::runtime_error(where(file, static_cast<int>(t.lines[i])) + ": " +
                               std::to_string(t.rows[i].size()) + " fields, expected " +
                               std::to_string(t.header.size()) +
                               " (the header's): a truncated or damaged row");
  return t;
}

void read_identity(const std::filesystem::path& file, CommandLog& log) {
  const std::optional<std::string> text = read_yaml_file(file);
  if (!text) throw std::runtime_error(file.string() + ": cannot open (excite.csv needs it beside)");
  YAML::Node root;
  try {
    root = load_yaml(*text, file.string());
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file.string() + ":" + std::to_string(e.mark.line + 1) +
                             ": malformed YAML: " + e.msg);
  }
  auto need = [&](const YAML::Node& n, const std::string& key) {
    if (!n.IsMap() || !n[key])
      throw std::runtime_error(file.string() + ": " + key + ": missing required key");
    return n[key];
  };
  try {
    log.period = need(root, "period").as<double>();
    const YAML::Node r = need(root, "robot");
    log.robot.backend = need(r, "backend").as<std::string>();
    log.robot.name = need(r, "name").as<std::string>();
    log.robot.type = need(r, "type").as<std::string>();
    log.robot.subtype = need(r, "subtype").as<std::string>();
    if (r["config"])
      for (auto it = r["config"].begin(); it != r["config"].end(); ++it)
        log.robot.config[it->first.as<std::string>()] = it->second.as<double>();
    if (root["plan"]) log.plan_yaml = root["plan"].as<std::string>();
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file.string() + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!(log.period > 0) || !std::isfinite(log.period))
    throw std::runtime_error(file.string() + ": period: expected a positive number (s)");
}

CommandLog read_excite(const std::filesystem::path& dir) {
  CommandLog log;
  log.file = dir / "excite.csv";
  read_identity(dir / "excite.yaml", log);
  const CsvTable t = read_table(log.file);
  if (t.header != excite_columns())
    throw std::runtime_error(where(log.file, 1) + ": expected the header " + excite_csv_header());
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const auto& f = t.rows[i];
    const int line = static_cast<int>(t.lines[i]);
    auto num = [&](int c) { return parse_number(f[c], log.file, line, t.header[c]); };
    LogRow r;
    r.line = line;
    r.t_host = num(0), r.t = num(1), r.cmd.v = num(2), r.cmd.w = num(3), r.t_send = num(4);
    r.report.t = r.t;
    r.report.odom = {num(5), num(6), num(7)};
    r.report.v_left = num(8), r.report.v_right = num(9);
    r.report.twist = {num(10), num(11)};
    r.report.stall_left = num(12) != 0, r.report.stall_right = num(13) != 0;
    r.report.motors_enabled = num(14) != 0, r.report.battery = num(15);
    r.has_truth = !f[16].empty();
    if (r.has_truth) r.true_pose = {num(16), num(17), num(18)}, r.true_twist = {num(19), num(20)};
    for (int c = 0; c < 16; ++c)
      if (!std::isfinite(num(c)))
        throw std::runtime_error(where(log.file, line) + ": " + t.header[c] +
                                 ": expected a finite number");
    log.rows.push_back(r);
  }
  return log;
}

// A run's log.csv: the report and the command of each control period (no wheel speeds).
CommandLog read_run_log(const std::filesystem::path& file) {
  CommandLog log;
  log.file = file;
  log.has_wheels = false;
  const CsvTable t = read_table(file);
  const char* need[] = {"t", "x", "y", "theta", "v", "w", "v_cmd", "w_cmd"};
  int col[8];
  for (int i = 0; i < 8; ++i) {
    col[i] = t.column(need[i]);
    if (col[i] < 0)
      throw std::runtime_error(where(file, 1) + ": no column '" + need[i] +
                               "' (a run's log.csv or a folder with excite.csv expected)");
  }
  const int xt = t.column("x_true"), yt = t.column("y_true"), tht = t.column("theta_true");
  const int vt = t.column("v_true"), wt = t.column("w_true");
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const auto& f = t.rows[i];
    const int line = static_cast<int>(t.lines[i]);
    auto num = [&](int c) { return parse_number(f[c], file, line, t.header[c]); };
    LogRow r;
    r.line = line;
    r.t = r.t_host = r.t_send = num(col[0]);
    r.report.t = r.t;
    r.report.odom = {num(col[1]), num(col[2]), num(col[3])};
    r.report.twist = {num(col[4]), num(col[5])};
    r.cmd = {num(col[6]), num(col[7])};
    r.report.motors_enabled = true;
    if (xt >= 0 && yt >= 0 && tht >= 0 && vt >= 0 && wt >= 0 && !f[xt].empty()) {
      r.has_truth = true;
      r.true_pose = {num(xt), num(yt), num(tht)};
      r.true_twist = {num(vt), num(wt)};
    }
    log.rows.push_back(r);
  }
  if (log.rows.size() >= 2) log.period = log.rows[1].t - log.rows[0].t;
  if (!(log.period > 0))
    throw std::runtime_error(where(file, log.rows.empty() ? 1 : log.rows[0].line) +
                             ": cannot tell the control period from the first two rows");
  log.robot.backend = "log";
  return log;
}

}  // namespace

const char* excite_csv_header() {
  return "t_host,t,v_cmd,w_cmd,t_send,x,y,theta,v_left,v_right,v,w,stall_left,stall_right,"
         "motors_enabled,battery,x_true,y_true,theta_true,v_true,w_true";
}

std::string excite_csv(const CommandLog& log) {
  std::string out = std::string(excite_csv_header()) + "\n";
  for (const LogRow& r : log.rows) {
    const RobotReport& p = r.report;
    std::vector<std::string> f = {
        format_number(r.t_host),  format_number(r.t),          format_number(r.cmd.v),
        format_number(r.cmd.w),   format_number(r.t_send),     format_number(p.odom.x),
        format_number(p.odom.y),  format_number(p.odom.theta), format_number(p.v_left),
        format_number(p.v_right), format_number(p.twist.v),    format_number(p.twist.w),
        p.stall_left ? "1" : "0", p.stall_right ? "1" : "0",   p.motors_enabled ? "1" : "0",
        format_number(p.battery)};
    if (r.has_truth) {
      for (double v :
           {r.true_pose.x, r.true_pose.y, r.true_pose.theta, r.true_twist.v, r.true_twist.w})
        f.push_back(format_number(v));
    } else {
      f.insert(f.end(), 5, "");
    }
    out += csv_line(f);
  }
  return out;
}

std::string excite_yaml(const CommandLog& log) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "period" << YAML::Value << format_number(log.period);
  e << YAML::Comment("s per report and command");
  e << YAML::Key << "rows" << YAML::Value << log.rows.size();
  e << YAML::Key << "robot" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "backend" << YAML::Value << log.robot.backend;
  e << YAML::Key << "name" << YAML::Value << log.robot.name;
  e << YAML::Key << "type" << YAML::Value << log.robot.type;
  e << YAML::Key << "subtype" << YAML::Value << log.robot.subtype;
  if (!log.robot.config.empty()) {
    e << YAML::Key << "config" << YAML::Value << YAML::BeginMap;
    for (const auto& [k, v] : log.robot.config)
      e << YAML::Key << k << YAML::Value << format_number(v);
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  if (!log.plan_yaml.empty())
    e << YAML::Key << "plan" << YAML::Value << YAML::Literal << log.plan_yaml;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

CommandLog read_log(const std::filesystem::path& path) {
  CommandLog log;
  if (std::filesystem::is_directory(path)) {
    if (std::filesystem::exists(path / "excite.csv"))
      log = read_excite(path);
    else if (std::filesystem::exists(path / "log.csv"))
      log = read_run_log(path / "log.csv");
    else
      throw std::runtime_error(path.string() +
                               ": no excite.csv (tracklab excite) or log.csv (a run)");
  } else if (path.filename() == "excite.csv") {
    log = read_excite(path.parent_path().empty() ? "." : path.parent_path());
  } else {
    log = read_run_log(path);
  }
  if (log.rows.size() < 3)
    throw std::runtime_error(log.file.string() + ": " + std::to_string(log.rows.size()) +
                             " rows; a log needs at least 3 reports");
  check_clock(log);
  return log;
}

void read_truth(const std::filesystem::path& file, CommandLog& log) {
  const CsvTable t = read_table(file);
  const bool by_time = t.header == std::vector<std::string>{"t", "x", "y", "theta"};
  const bool by_lap = t.header == std::vector<std::string>{"lap", "x", "y", "theta"};
  if (!by_time && !by_lap)
    throw std::runtime_error(where(file, 1) +
                             ": expected the header t,x,y,theta (measured poses over time) or "
                             "lap,x,y,theta (each UMBmark lap's end pose)");
  if (t.rows.empty()) throw std::runtime_error(file.string() + ": no measured pose");
  const double t0 = log.rows.front().t, t_end = log.rows.back().t - t0;
  // The lap ends: the row after each square segment (its rest done), or the log's last.
  std::vector<double> lap_end;
  if (by_lap) {
    if (log.plan_yaml.empty())
      throw std::runtime_error(where(file, 1) + ": laps need the plan of " + log.file.string() +
                               " (excite.yaml's plan), which this log does not hold");
    const ExcitePlan plan = parse_plan(log.plan_yaml, log.file.string() + " (its plan)");
    for (const PlanSegment& seg : plan.segments)
      if (seg.type == "square")
        lap_end.push_back(log.rows[std::min(seg.first + seg.count, log.rows.size() - 1)].t - t0);
  }
  std::vector<TruthPose> out;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const auto& f = t.rows[i];
    const int line = static_cast<int>(t.lines[i]);
    auto num = [&](int c) {
      const double v = parse_number(f[c], file, line, t.header[c]);
      if (!std::isfinite(v))
        throw std::runtime_error(where(file, line) + ": " + t.header[c] +
                                 ": expected a finite number");
      return v;
    };
    TruthPose p;
    p.line = line;
    p.pose = {num(1), num(2), num(3)};
    char buf[240];
    if (by_lap) {
      const double lap = num(0);
      if (lap != std::floor(lap) || lap < 1 || lap > static_cast<double>(lap_end.size())) {
        std::snprintf(buf, sizeof buf,
                      ": lap: expected a whole number in [1, %zu] (the plan's square segments), "
                      "got %s",
                      lap_end.size(), f[0].c_str());
        throw std::runtime_error(where(file, line) + buf);
      }
      p.t = lap_end[static_cast<std::size_t>(lap) - 1];
    } else {
      p.t = num(0);
      if (p.t < 0 || p.t > t_end + 1e-9) {
        std::snprintf(buf, sizeof buf,
                      ": t: %g s is outside the log (0 to %g s since its first report)", p.t,
                      t_end);
        throw std::runtime_error(where(file, line) + buf);
      }
    }
    if (!out.empty() && !(p.t > out.back().t)) {
      std::snprintf(buf, sizeof buf, ": %s: not after the row before (line %d)",
                    by_lap ? "lap" : "t", out.back().line);
      throw std::runtime_error(where(file, line) + buf);
    }
    out.push_back(p);
  }
  log.truth = std::move(out);
  log.truth_file = file;
}

void check_moving(const CommandLog& log) {
  // Below these the SIP cannot tell motion from rest: 1 mm/s and 0.1 deg/s are its steps.
  constexpr double kV = 0.005, kW = 0.01;  // m/s, rad/s
  double cmd = 0, moved = 0;
  for (const LogRow& r : log.rows) {
    cmd = std::max({cmd, std::abs(r.cmd.v) / kV, std::abs(r.cmd.w) / kW});
    moved = std::max({moved, std::abs(r.report.twist.v) / kV, std::abs(r.report.twist.w) / kW});
  }
  if (cmd < 1 || moved < 1)
    throw std::runtime_error(log.file.string() + ": the robot is at rest in this log (" +
                             (cmd < 1 ? "no command above 5 mm/s or 0.01 rad/s"
                                      : "no reported speed above 5 mm/s or 0.01 rad/s") +
                             "): it determines no parameter; record it with `tracklab excite`");
}

}  // namespace tracklab::calibrate
