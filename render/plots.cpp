#include "render/plots.hpp"

#include <plplot.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "render/renderer.hpp"

namespace tracklab::render {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

// One curve of a panel.
struct Series {
  const std::vector<double>* x;
  std::vector<double> y;
  int color;  // cmap0 index
  int style;  // PLplot line style: 1 solid, 2 dashed...
  std::string label;
};

// cmap0: 0 white background, 1 black (axes, references), 2.. one colour per run.
constexpr std::array<std::array<int, 3>, 8> kPalette{{{255, 255, 255},
                                                      {0, 0, 0},
                                                      {31, 119, 180},
                                                      {214, 39, 40},
                                                      {44, 160, 44},
                                                      {148, 103, 189},
                                                      {255, 127, 14},
                                                      {23, 190, 207}}};
int run_color(std::size_t i) {
  return 2 + int(i % (kPalette.size() - 2));
}

// PLplot keeps global state (the current stream): one figure at a time, process-wide.
std::mutex plplot_mutex;

// Opens a PLplot stream on file with the given device, draws, closes it.
template <class Draw>
void figure(const std::filesystem::path& file, const char* device, const PlotOptions& o, int panels,
            Draw draw) {
  check_writable(file);  // PLplot would exit() the process on an unwritable file
  PLINT stream = 0;
  plmkstrm(&stream);
  plsdev(device);
  plsfnam(file.c_str());
  plspage(0, 0, o.width, o.height, 0, 0);
  for (std::size_t i = 0; i < kPalette.size(); ++i) {
    plscol0(PLINT(i), kPalette[i][0], kPalette[i][1], kPalette[i][2]);
  }
  plssub(1, panels);
  plinit();
  plfontld(1);
  plschr(0, 0.9);
  draw();
  plend1();
}

void range(const std::vector<Series>& series, const std::vector<double>* extra, double& lo,
           double& hi, const std::vector<double>& (*pick)(const Series&)) {
  lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& s : series) {
    for (double v : pick(s)) {
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
  }
  if (extra) {
    for (double v : *extra) {
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
  }
  if (!(lo <= hi)) lo = -1, hi = 1;
  const double pad = std::max(0.05 * (hi - lo), 1e-3);
  lo -= pad, hi += pad;
}

// Draws the finite stretches of a series (NaN splits the line).
void plot_line(const std::vector<double>& x, const std::vector<double>& y, int color, int style) {
  plcol0(color);
  pllsty(style);
  plwidth(2.0);
  std::vector<double> xs, ys;
  auto flush = [&] {
    if (xs.size() > 1) plline(PLINT(xs.size()), xs.data(), ys.data());
    xs.clear(), ys.clear();
  };
  for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      xs.push_back(x[i]), ys.push_back(y[i]);
    } else {
      flush();
    }
  }
  flush();
  pllsty(1);
  plwidth(1.0);
}

void legend(const std::vector<Series>& series) {
  const int n = int(series.size());
  std::vector<PLINT> opts(n, PL_LEGEND_LINE), colors(n), styles(n), text_colors(n, 1);
  std::vector<PLFLT> widths(n, 2.0);
  std::vector<const char*> texts(n);
  for (int i = 0; i < n; ++i) {
    colors[i] = series[i].color, styles[i] = series[i].style, texts[i] = series[i].label.c_str();
  }
  PLFLT w = 0, h = 0;
  pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
           PL_POSITION_TOP | PL_POSITION_RIGHT | PL_POSITION_INSIDE, 0.01, 0.01, 0.08, 0, 1, 1, 0,
           0, n, opts.data(), 1.0, 0.8, 1.8, 0.0, text_colors.data(), texts.data(), nullptr,
           nullptr, nullptr, nullptr, colors.data(), styles.data(), widths.data(), nullptr, nullptr,
           nullptr, nullptr);
}

// A panel of series against time, with one label per axis and a legend.
void time_panel(const std::vector<Series>& series, const char* ylabel, const char* title) {
  double x0, x1, y0, y1;
  range(series, nullptr, x0, x1,
        [](const Series& s) -> const std::vector<double>& { return *s.x; });
  range(series, nullptr, y0, y1, [](const Series& s) -> const std::vector<double>& { return s.y; });
  plcol0(1);
  plenv(x0, x1, y0, y1, 0, 2);  // 2: axes box plus a grid
  pllab("t (s)", ylabel, title);
  for (const auto& s : series) plot_line(*s.x, s.y, s.color, s.style);
  legend(series);
}

std::string label_of(const RunLog& r, std::size_t i) {
  return r.label.empty() ? "run " + std::to_string(i + 1) : r.label;
}

}  // namespace

RunLog read_log_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open: " + std::strerror(errno));
  const std::string where = file.string() + ":";
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(where + "1: empty file, no header");
  const auto header = split(line);
  std::map<std::string, std::size_t> column;
  for (std::size_t i = 0; i < header.size(); ++i) column[trim(header[i])] = i;

  RunLog log;
  const std::vector<std::pair<const char*, std::vector<double>*>> required{
      {"t", &log.t},         {"x_ref", &log.x_ref}, {"y_ref", &log.y_ref}, {"x", &log.x},
      {"y", &log.y},         {"theta", &log.theta}, {"v", &log.v},         {"w", &log.w},
      {"v_ref", &log.v_ref}, {"w_ref", &log.w_ref}, {"v_cmd", &log.v_cmd}, {"w_cmd", &log.w_cmd}};
  const std::vector<std::pair<const char*, std::vector<double>*>> optional{
      {"x_true", &log.x_true},
      {"y_true", &log.y_true},
      {"theta_true", &log.theta_true},
      {"v_true", &log.v_true},
      {"w_true", &log.w_true}};
  for (const auto& [name, _] : required) {
    if (!column.count(name)) {
      throw std::runtime_error(where + "1: header lacks column '" + name + "'");
    }
  }
  std::size_t number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (trim(line).empty()) continue;
    const auto cells = split(line);
    if (cells.size() != header.size()) {
      throw std::runtime_error(where + std::to_string(number) + ": " +
                               std::to_string(cells.size()) + " fields, the header has " +
                               std::to_string(header.size()));
    }
    auto value = [&](const char* name, bool may_be_empty) {
      const std::string cell = trim(cells[column.at(name)]);
      if (cell.empty() && may_be_empty) return kNaN;
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || *end != '\0') {
        throw std::runtime_error(where + std::to_string(number) + ": column '" + name + "': '" +
                                 cell + "' is not a number");
      }
      return v;
    };
    for (const auto& [name, values] : required) values->push_back(value(name, false));
    for (const auto& [name, values] : optional) {
      const double v = column.count(name) ? value(name, true) : kNaN;
      values->push_back(v);
      if (std::isfinite(v)) log.has_truth = true;
    }
  }
  if (log.t.empty()) throw std::runtime_error(where + std::to_string(number) + ": no data rows");
  return log;
}

std::string run_label(const std::filesystem::path& dir) {
  const auto yaml = dir / "run.yaml";
  std::error_code ec;
  if (std::filesystem::exists(yaml, ec)) {
    try {
      const YAML::Node root = YAML::LoadFile(yaml.string());
      if (root["controller"] && root["controller"]["name"]) {
        return root["controller"]["name"].as<std::string>();
      }
    } catch (const YAML::Exception& e) {
      throw std::runtime_error(yaml.string() + ": " + e.what());
    }
  }
  const auto name = std::filesystem::weakly_canonical(dir, ec).filename().string();
  return name.empty() ? dir.string() : name;
}

std::vector<std::filesystem::path> write_figures(const std::vector<RunLog>& runs,
                                                 const std::filesystem::path& out_dir,
                                                 const PlotOptions& options) {
  if (runs.empty()) throw std::runtime_error("plots: no runs to draw");
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec)
    throw std::runtime_error("plots: cannot create '" + out_dir.string() + "': " + ec.message());

  // Position errors, from ground truth when the run has it (what the robot really did).
  struct Errors {
    std::vector<double> ex, ey, norm;
  };
  std::vector<Errors> errors(runs.size());
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunLog& r = runs[i];
    const auto& x = r.has_truth ? r.x_true : r.x;
    const auto& y = r.has_truth ? r.y_true : r.y;
    for (std::size_t k = 0; k < r.t.size(); ++k) {
      errors[i].ex.push_back(r.x_ref[k] - x[k]);
      errors[i].ey.push_back(r.y_ref[k] - y[k]);
      errors[i].norm.push_back(std::hypot(errors[i].ex.back(), errors[i].ey.back()));
    }
  }
  const bool single = runs.size() == 1;
  std::vector<std::filesystem::path> written;
  std::lock_guard lock(plplot_mutex);
  for (const char* ext : {"png", "svg"}) {
    const char* device = std::string(ext) == "png" ? "pngcairo" : "svg";

    const auto xy = out_dir / (std::string("xy.") + ext);
    figure(xy, device, options, 1, [&] {
      std::vector<Series> s{{&runs[0].x_ref, runs[0].y_ref, 1, 2, "reference"}};
      for (std::size_t i = 0; i < runs.size(); ++i) {
        const RunLog& r = runs[i];
        const std::string name = label_of(r, i);
        if (r.has_truth) {
          s.push_back({&r.x_true, r.y_true, run_color(i), 1, name + " (ground truth)"});
          s.push_back({&r.x, r.y, run_color(i), 3, name + " (odometry)"});
        } else {
          s.push_back({&r.x, r.y, run_color(i), 1, name});
        }
      }
      double x0, x1, y0, y1;
      range(s, nullptr, x0, x1, [](const Series& a) -> const std::vector<double>& { return *a.x; });
      range(s, nullptr, y0, y1, [](const Series& a) -> const std::vector<double>& { return a.y; });
      plcol0(1);
      plenv(x0, x1, y0, y1, 1, 2);  // 1: equal scales, a square stays square
      pllab("x (m)", "y (m)", "Path in the plane");
      for (const auto& a : s) plot_line(*a.x, a.y, a.color, a.style);
      legend(s);
    });
    written.push_back(xy);

    const auto speeds = out_dir / (std::string("speeds.") + ext);
    figure(speeds, device, options, 2, [&] {
      for (int channel = 0; channel < 2; ++channel) {
        std::vector<Series> s;
        for (std::size_t i = 0; i < runs.size(); ++i) {
          const RunLog& r = runs[i];
          const std::string name = label_of(r, i);
          const auto& meas = channel == 0 ? r.v : r.w;
          const auto& ref = channel == 0 ? r.v_ref : r.w_ref;
          const auto& cmd = channel == 0 ? r.v_cmd : r.w_cmd;
          const char* sym = channel == 0 ? "v" : "ω";
          s.push_back({&r.t, meas, run_color(i), 1, single ? sym : name + " " + sym});
          s.push_back(
              {&r.t, ref, single ? 1 : run_color(i), 2, (single ? "" : name + " ") + sym + "_ref"});
          if (single) s.push_back({&r.t, cmd, 4, 3, std::string(sym) + "_cmd"});
        }
        if (channel == 0) {
          time_panel(s, "v (m/s)", "Linear speed and its reference");
        } else {
          time_panel(s, "ω (rad/s)", "Angular speed and its reference");
        }
      }
    });
    written.push_back(speeds);

    const auto errs = out_dir / (std::string("errors.") + ext);
    figure(errs, device, options, 3, [&] {
      const char* ylabels[3] = {"e#dx#u (m)", "e#dy#u (m)", "|e| (m)"};
      const char* titles[3] = {"Position error along x (x_ref - x)",
                               "Position error along y (y_ref - y)", "Position error norm"};
      for (int c = 0; c < 3; ++c) {
        std::vector<Series> s;
        for (std::size_t i = 0; i < runs.size(); ++i) {
          const Errors& e = errors[i];
          const auto& y = c == 0 ? e.ex : c == 1 ? e.ey : e.norm;
          s.push_back({&runs[i].t, y, run_color(i), 1,
                       label_of(runs[i], i) + (runs[i].has_truth ? "" : " (odometry)")});
        }
        time_panel(s, ylabels[c], titles[c]);
      }
    });
    written.push_back(errs);
  }
  return written;
}

}  // namespace tracklab::render
