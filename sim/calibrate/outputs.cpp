#include "sim/calibrate/outputs.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "render/plots.hpp"
#include "sim/core/angle.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/core/format.hpp"
#include "sim/session/report.hpp"

namespace tracklab::calibrate {
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot read the nominal profile");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string fixed(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string gap_json(const Gap& g) {
  return "{\"position\": " + format_number(g.position) +
         ", \"heading\": " + format_number(g.heading) + ", \"v\": " + format_number(g.v) +
         ", \"w\": " + format_number(g.w) + "}";
}

std::vector<std::string> gap_cells(const Gap& g) {
  return {fixed(g.position * 1000, 3), fixed(g.heading * 180 / 3.14159265358979323846, 3),
          fixed(g.v * 1000, 3), fixed(g.w * 180 / 3.14159265358979323846, 3)};
}

std::string log_name(const CommandLog& log) {
  const fs::path p = log.file.filename() == "excite.csv" || log.file.filename() == "log.csv"
                         ? log.file.parent_path()
                         : log.file;
  return p.filename().string().empty() ? log.file.string() : p.filename().string();
}

}  // namespace

std::string calibrated_profile_yaml(const RobotProfile& nominal, const FitResult& result) {
  std::istringstream in(slurp(nominal.file));
  std::string out, line, section;
  std::vector<bool> done(result.params.size(), false);
  const std::regex key_line(R"(^(\s+)([A-Za-z_]+):(\s*)([^#\s]+)(\s*)(#.*)?$)");
  const std::regex top_line(R"(^([A-Za-z_]+):\s*(#.*)?$)");
  const std::regex urdf_line(R"(^urdf:\s*([^#\s]+)(\s*)(#.*)?$)");
  std::smatch m;
  out += "# Calibrated by `tracklab calibrate` from " + nominal.file.string() +
         ": each fitted number\n# says its nominal value, its fit and the fit's standard error.\n";
  while (std::getline(in, line)) {
    if (std::regex_match(line, m, top_line)) section = m[1];
    if (std::regex_match(line, m, urdf_line)) {
      line = "urdf: " + fs::absolute(nominal.urdf).lexically_normal().string() +
             "  # the nominal profile's URDF";
    } else if (std::regex_match(line, m, key_line) && m[1].length() == 2) {
      const std::string key = section + "." + m[2].str();
      for (std::size_t i = 0; i < result.params.size(); ++i) {
        const ParamResult& p = result.params[i];
        if (p.spec.key != key) continue;
        done[i] = true;
        if (!p.identifiable) {
          line += "  # calibrate: unidentifiable (" + p.why + "), kept";
        } else {
          line = m[1].str() + m[2].str() + ": " + format_number(p.fitted) +
                 "  # calibrated: nominal " + format_number(p.nominal) + ", fitted " +
                 fixed(p.fitted, 6) + ", SE " + fixed(p.se, 3) + " " + p.spec.unit;
        }
      }
    } else if (line.starts_with("package_path:")) {
      throw std::runtime_error(nominal.file.string() +
                               ": package_path: a calibrated copy cannot carry it yet; give the "
                               "profile's package folders absolute");
    }
    out += line + "\n";
  }
  // The body is the URDF's, not the profile's: its fitted numbers are recorded here for the
  // reader (and in calibration.json), and the simulated robot loading this file has the URDF's.
  std::string body;
  for (std::size_t i = 0; i < result.params.size(); ++i) {
    const ParamResult& p = result.params[i];
    if (!is_body_param(p.spec.key)) continue;
    done[i] = true;
    body += "#   " + p.spec.key + ": " +
            (p.identifiable ? format_number(p.fitted) + "  (nominal " + format_number(p.nominal) +
                                  ", SE " + fixed(p.se, 3) + " " + p.spec.unit + ")"
                            : format_number(p.nominal) + "  (unidentifiable: " + p.why + ")") +
            "\n";
  }
  if (!body.empty())
    out +=
        "\n# The robot's body as calibrated: the URDF's numbers (above, urdf:), not this "
        "profile's,\n# so a robot loaded from this file keeps the URDF's body.\n" +
        body;
  for (std::size_t i = 0; i < done.size(); ++i)
    if (!done[i])
      throw std::runtime_error(nominal.file.string() + ": " + result.params[i].spec.key +
                               ": no line of its own to write the calibrated value to");
  return out;
}

std::string calibration_json(const FitResult& r) {
  std::string j = "{\n  \"parameters\": [\n";
  for (std::size_t i = 0; i < r.params.size(); ++i) {
    const ParamResult& p = r.params[i];
    j += "    {\"key\": " + json_quoted(p.spec.key) + ", \"unit\": " + json_quoted(p.spec.unit) +
         ", \"nominal\": " + format_number(p.nominal) + ", \"fitted\": " + format_number(p.fitted) +
         ", \"se\": " + format_number(p.se) +
         ", \"identifiable\": " + (p.identifiable ? "true" : "false") +
         ", \"why\": " + json_quoted(p.why) + ", \"sensitivity\": " + format_number(p.sensitivity) +
         "}" + (i + 1 < r.params.size() ? "," : "") + "\n";
  }
  j += "  ],\n  \"correlation\": {\"keys\": [";
  for (std::size_t i = 0; i < r.correlated.size(); ++i)
    j += (i ? ", " : "") + json_quoted(r.correlated[i]);
  j += "], \"matrix\": [";
  for (Eigen::Index i = 0; i < r.correlation.rows(); ++i) {
    j += i ? ", [" : "[";
    for (Eigen::Index k = 0; k < r.correlation.cols(); ++k)
      j += (k ? ", " : "") + format_number(r.correlation(i, k));
    j += "]";
  }
  j += "]},\n  \"logs\": [\n";
  for (std::size_t i = 0; i < r.logs.size(); ++i) {
    const LogFit& l = r.logs[i];
    j += "    {\"file\": " + json_quoted(l.log->file.string()) +
         ", \"role\": " + (l.validation ? "\"validation\"" : "\"fit\"") +
         ", \"rows\": " + std::to_string(l.log->rows.size()) +
         (l.log->truth.empty() ? std::string()
                               : ", \"truth_before\": " + format_number(l.truth_before) +
                                     ", \"truth_after\": " + format_number(l.truth_after)) +
         ", \"rms_before\": " + format_number(l.rms_before) +
         ", \"rms_after\": " + format_number(l.rms_after) +
         ", \"gap_before\": " + gap_json(l.before) + ", \"gap_after\": " + gap_json(l.after) + "}" +
         (i + 1 < r.logs.size() ? "," : "") + "\n";
  }
  j += "  ],\n  \"evaluations\": {\"firmware\": " + std::to_string(r.evaluations_firmware) +
       ", \"bullet\": " + std::to_string(r.evaluations_bullet) + "}\n}\n";
  return j;
}

std::vector<fs::path> log_figures(const CommandLog& log, const std::vector<RobotReport>& before,
                                  const std::vector<RobotReport>* after, const fs::path& stem,
                                  const std::string& before_label) {
  std::vector<fs::path> files;
  std::vector<double> t;
  for (const LogRow& r : log.rows) t.push_back(r.t - log.rows.front().t);
  auto series = [&](const std::string& label, const std::vector<RobotReport>& rep,
                    double (*get)(const RobotReport&)) {
    render::PlotCurve c;
    c.label = label;
    c.x = t;
    for (const RobotReport& r : rep) c.y.push_back(get(r));
    return c;
  };
  std::vector<RobotReport> recorded;
  for (const LogRow& r : log.rows) recorded.push_back(r.report);
  auto plot = [&](const std::string& name, const std::string& title, const std::string& ylabel,
                  double (*get)(const RobotReport&)) {
    render::LinePlot p;
    p.title = title;
    p.xlabel = "t [s]";
    p.ylabel = ylabel;
    p.curves.push_back(series("recorded", recorded, get));
    p.curves.push_back(series(before_label, before, get));
    if (after) p.curves.push_back(series("calibrated", *after, get));
    for (const auto& f : render::write_line_plot(p, stem.string() + "-" + name)) files.push_back(f);
  };
  plot("v", "forward speed v", "v [m/s]", [](const RobotReport& r) { return r.twist.v; });
  plot("w", "turn rate w", "w [rad/s]", [](const RobotReport& r) { return r.twist.w; });
  if (log.has_wheels) {
    plot("left", "left wheel rim speed", "v_left [m/s]",
         [](const RobotReport& r) { return r.v_left; });
    plot("right", "right wheel rim speed", "v_right [m/s]",
         [](const RobotReport& r) { return r.v_right; });
  }
  {
    render::LinePlot p;
    p.title = "odometry path";
    p.xlabel = "x [m]";
    p.ylabel = "y [m]";
    auto path = [&](const std::string& label, const std::vector<RobotReport>& rep) {
      render::PlotCurve c;
      c.label = label;
      for (const RobotReport& r : rep) c.x.push_back(r.odom.x), c.y.push_back(r.odom.y);
      return c;
    };
    p.curves.push_back(path("recorded", recorded));
    p.curves.push_back(path(before_label, before));
    if (after) p.curves.push_back(path("calibrated", *after));
    for (const auto& f : render::write_line_plot(p, stem.string() + "-xy")) files.push_back(f);
  }
  {
    // Residuals: simulated minus recorded, v and w, for each simulation.
    render::LinePlot p;
    p.title = "residuals, simulated minus recorded";
    p.xlabel = "t [s]";
    p.ylabel = "v [m/s], w [rad/s]";
    auto res = [&](const std::string& label, const std::vector<RobotReport>& rep, bool w) {
      render::PlotCurve c;
      c.label = label + (w ? " w" : " v");
      c.x = t;
      for (std::size_t k = 0; k < rep.size(); ++k)
        c.y.push_back(w ? rep[k].twist.w - recorded[k].twist.w
                        : rep[k].twist.v - recorded[k].twist.v);
      return c;
    };
    p.curves.push_back(res(before_label, before, false));
    p.curves.push_back(res(before_label, before, true));
    if (after) {
      p.curves.push_back(res("calibrated", *after, false));
      p.curves.push_back(res("calibrated", *after, true));
    }
    for (const auto& f : render::write_line_plot(p, stem.string() + "-residuals"))
      files.push_back(f);
  }
  return files;
}

namespace {

session::ReportTable gap_table(
    const std::vector<std::pair<std::string, std::vector<std::string>>>& rows) {
  session::ReportTable t;
  t.caption =
      "The sim-to-real gap: RMS of simulated minus recorded odometry position, heading, v and w "
      "under the log's own commands";
  t.header = {"log", "position [mm]", "heading [deg]", "v [mm/s]", "w [deg/s]"};
  for (const auto& [name, cells] : rows) {
    std::vector<std::string> row{name};
    row.insert(row.end(), cells.begin(), cells.end());
    t.rows.push_back(row);
  }
  return t;
}

}  // namespace

std::vector<fs::path> write_calibration(const fs::path& out, const RobotProfile& nominal,
                                        const FitResult& r) {
  const std::string yaml = calibrated_profile_yaml(nominal, r);
  // The calibrated profile must load as robot.profile: checked from a scratch copy (removed
  // whatever the outcome) before any output is written.
  {
    const fs::path check = out / ".profile.yaml.check";
    write_file_atomically(check, yaml);
    std::string why;
    try {
      load_profile(check);
    } catch (const std::exception& e) {
      why = e.what();
    }
    std::error_code ec;
    fs::remove(check, ec);
    if (!why.empty())
      throw std::runtime_error("calibrate: the calibrated profile does not load: " + why);
  }
  std::vector<fs::path> files;
  session::Report page;
  page.title = "Calibration of " + nominal.file.filename().string();
  page.summary = "The profile " + nominal.file.string() +
                 " fitted to the logs' reports, replaying each log's own commands on the "
                 "simulated robot (firmware plant, then Bullet). profile.yaml is the calibrated "
                 "profile; calibration.json holds every number below.";
  session::ReportSection params;
  params.title = "Parameters";
  session::ReportTable pt;
  pt.caption = "Nominal, fitted and standard error; an unidentifiable parameter stays at its prior";
  pt.header = {"parameter", "unit", "nominal", "fitted", "SE", "identifiable"};
  for (const ParamResult& p : r.params)
    pt.rows.push_back({p.spec.key, p.spec.unit, fixed(p.nominal, 6), fixed(p.fitted, 6),
                       p.identifiable ? fixed(p.se, 3) : "-",
                       p.identifiable ? "yes" : "no: " + p.why});
  params.tables.push_back(pt);
  if (r.correlation.size() > 0) {
    session::ReportTable ct;
    ct.caption = "Correlation of the fitted parameters at the optimum";
    ct.header = {""};
    for (const auto& k : r.correlated) ct.header.push_back(k);
    for (Eigen::Index i = 0; i < r.correlation.rows(); ++i) {
      std::vector<std::string> row{r.correlated[static_cast<std::size_t>(i)]};
      for (Eigen::Index k = 0; k < r.correlation.cols(); ++k)
        row.push_back(fixed(r.correlation(i, k), 3));
      ct.rows.push_back(row);
    }
    params.tables.push_back(ct);
  }
  page.sections.push_back(params);
  session::ReportSection gaps;
  gaps.title = "Sim-to-real gap";
  std::vector<std::pair<std::string, std::vector<std::string>>> rows;
  for (const LogFit& l : r.logs) {
    const std::string name = log_name(*l.log) + (l.validation ? " (validation)" : " (fit)");
    rows.push_back({name + ", nominal", gap_cells(l.before)});
    rows.push_back({name + ", calibrated", gap_cells(l.after)});
  }
  gaps.tables.push_back(gap_table(rows));
  page.sections.push_back(gaps);
  for (std::size_t i = 0; i < r.logs.size(); ++i) {
    const LogFit& l = r.logs[i];
    session::ReportSection s;
    s.title = log_name(*l.log) + (l.validation ? " (validation)" : " (fit)");
    for (const fs::path& f : log_figures(*l.log, l.sim_before, &l.sim_after,
                                         out / ("log" + std::to_string(i)), "nominal")) {
      files.push_back(f);
      if (f.extension() == ".png") s.figures.push_back(f);
    }
    page.sections.push_back(s);
  }
  write_file_atomically(out / "calibration.json", calibration_json(r));
  files.push_back(out / "calibration.json");
  files.push_back(session::write_report(out, page));
  write_file_atomically(out / "profile.yaml", yaml);
  files.push_back(out / "profile.yaml");
  return files;
}

std::vector<fs::path> write_replay(const fs::path& out, const CommandLog& log,
                                   const RobotProfile& profile, const std::vector<RobotReport>& sim,
                                   const Gap& gap) {
  std::vector<fs::path> files;
  session::Report page;
  page.title = "Replay of " + log_name(log);
  page.summary = "The simulated robot of " + profile.file.string() + " under the commands of " +
                 log.file.string() + ", sent at the log's own period, against what was recorded.";
  session::ReportSection s;
  s.title = "Sim-to-real gap";
  s.tables.push_back(gap_table({{log_name(log), gap_cells(gap)}}));
  for (const fs::path& f : log_figures(log, sim, nullptr, out / "replay", "simulated")) {
    files.push_back(f);
    if (f.extension() == ".png") s.figures.push_back(f);
  }
  page.sections.push_back(s);
  write_file_atomically(out / "gap.json",
                        "{\"log\": " + json_quoted(log.file.string()) +
                            ", \"profile\": " + json_quoted(profile.file.string()) +
                            ", \"gap\": " + gap_json(gap) + "}\n");
  files.push_back(out / "gap.json");
  files.push_back(session::write_report(out, page));
  return files;
}

}  // namespace tracklab::calibrate
