#include "render/plots.hpp"

#include <plplot.h>
#include <yaml-cpp/yaml.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

#include "render/image.hpp"
#include "sim/core/csv.hpp"
#include "sim/core/yaml_keys.hpp"

namespace tracklab::render {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

// The largest magnitude a log may hold to be drawn (m, m/s, rad, s).
constexpr double kMaxPlotted = 1e12;

// Whether a figure PLplot wrote is whole: PLplot does not report a failed write (a full disk
// leaves a 0-byte or truncated file), so the file's own end is checked: a PNG's IEND chunk, an
// SVG's closing tag.
bool whole_figure(const std::filesystem::path& file, const std::filesystem::path& name) {
  std::ifstream in(file, std::ios::binary);
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (!in || size <= 0) return false;
  const std::streamoff n = std::min<std::streamoff>(size, 256);
  std::string tail(static_cast<std::size_t>(n), '\0');
  in.seekg(size - n);
  in.read(tail.data(), n);
  if (!in) return false;
  const std::string ext = name.extension().string();
  if (ext == ".png") return tail.ends_with(std::string("IEND\xae\x42\x60\x82", 8));
  if (ext == ".svg") return tail.find("</svg>") != std::string::npos;
  return true;
}

// Opens a PLplot stream on a temporary beside `file` with the given device, draws, closes it,
// and renames it into place once it is whole; throws naming `file` otherwise (nothing is left).
template <class Draw>
void figure(const std::filesystem::path& file, const char* device, const PlotOptions& o, int panels,
            Draw draw) {
  check_writable(file);  // PLplot would exit() the process on an unwritable file
  static std::atomic<unsigned long> counter{0};
  std::filesystem::path tmp = file;
  tmp += "." + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".tmp";
  struct Remove {
    const std::filesystem::path& path;
    bool armed = true;
    ~Remove() {
      std::error_code ec;
      if (armed) std::filesystem::remove(path, ec);
    }
  } remove{tmp};
  PLINT stream = 0;
  plmkstrm(&stream);
  plsdev(device);
  plsfnam(tmp.c_str());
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
  if (!whole_figure(tmp, file))
    throw std::runtime_error(file.string() +
                             ": the figure could not be written whole (a full disk?)");
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw std::runtime_error(file.string() + ": cannot rename into place: " + ec.message());
  remove.armed = false;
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

// Draws the finite stretches of a series (NaN splits the line), each decimated to the pixels
// of the page: a 30-minute run would otherwise put every one of its 18000 samples (and, dashed,
// every dash along their jitter) into the SVG.
void plot_line(const std::vector<double>& x, const std::vector<double>& y, int color, int style) {
  plcol0(color);
  pllsty(style);
  plwidth(2.0);
  PLFLT wx0 = 0, wx1 = 1, wy0 = 0, wy1 = 1;
  plgvpw(&wx0, &wx1, &wy0, &wy1);  // the current panel's window, in data units
  PLFLT xp = 0, yp = 0;
  PLINT page_w = 0, page_h = 0, xoff = 0, yoff = 0;
  plgpage(&xp, &yp, &page_w, &page_h, &xoff, &yoff);  // pixels: a panel has no more than these
  // A dashed line is drawn dash by dash (one SVG element each), so its cost is its length: over a
  // dense band of samples, a column per 4 px (about a dash) still shows the band and its peaks.
  const int px = style == 1 ? 1 : 4;
  const int columns = std::max<int>(100, page_w / px), rows = std::max<int>(100, page_h / px);
  std::vector<double> xs, ys;
  auto draw = [](const PlotLine& l) {
    if (l.x.size() > 1) plline(PLINT(l.x.size()), l.x.data(), l.y.data());
  };
  auto flush = [&] {
    if (xs.size() > 1) {
      PlotLine l{std::move(xs), std::move(ys)};
      if (std::is_sorted(l.x.begin(), l.x.end())) {
        draw(decimate_series(l, wx0, wx1, columns));
      } else {
        for (const PlotLine& part : decimate_path(l, wx0, wx1, wy0, wy1, columns, rows)) draw(part);
      }
    }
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

}  // namespace

PlotLine decimate_series(const PlotLine& line, double x0, double x1, int columns) {
  const std::size_t n = std::min(line.x.size(), line.y.size());
  if (n <= 4 || columns < 1 || !(x1 > x0)) return line;
  PlotLine out;
  const double scale = columns / (x1 - x0);
  auto column = [&](double x) {
    return static_cast<long>(std::clamp(std::floor((x - x0) * scale), -1.0, double(columns)));
  };
  std::size_t begin = 0;
  while (begin < n) {
    const long c = column(line.x[begin]);
    std::size_t end = begin, lo = begin, hi = begin;
    while (end < n && column(line.x[end]) == c) {
      if (line.y[end] < line.y[lo]) lo = end;
      if (line.y[end] > line.y[hi]) hi = end;
      ++end;
    }
    // first, lowest, highest, last: in index order, each once.
    std::size_t keep[4] = {begin, std::min(lo, hi), std::max(lo, hi), end - 1};
    for (int k = 0; k < 4; ++k) {
      if (k > 0 && keep[k] == keep[k - 1]) continue;
      out.x.push_back(line.x[keep[k]]);
      out.y.push_back(line.y[keep[k]]);
    }
    begin = end;
  }
  return out;
}

std::vector<PlotLine> decimate_path(const PlotLine& line, double x0, double x1, double y0,
                                    double y1, int columns, int rows) {
  const std::size_t n = std::min(line.x.size(), line.y.size());
  if (n <= 2 || columns < 1 || rows < 1 || !(x1 > x0) || !(y1 > y0)) return {line};
  const double sx = columns / (x1 - x0), sy = rows / (y1 - y0);
  auto cell = [&](std::size_t i) {
    const auto cx = static_cast<std::int64_t>(std::floor((line.x[i] - x0) * sx));
    const auto cy = static_cast<std::int64_t>(std::floor((line.y[i] - y0) * sy));
    return std::pair{cx, cy};
  };
  std::set<std::pair<std::pair<std::int64_t, std::int64_t>, std::pair<std::int64_t, std::int64_t>>>
      drawn;  // steps between pixels already in the figure
  std::vector<PlotLine> out(1);
  auto add = [&](std::size_t i) {
    out.back().x.push_back(line.x[i]);
    out.back().y.push_back(line.y[i]);
  };
  add(0);
  auto last = cell(0);
  for (std::size_t i = 1; i < n; ++i) {
    const auto c = cell(i);
    if (c == last && i + 1 < n) continue;  // within the same pixel as the last point kept
    if (c != last && !drawn.insert({std::min(last, c), std::max(last, c)}).second) {
      // Already drawn: end this polyline here, start the next one at this point.
      if (out.back().x.size() > 1) out.emplace_back();
      out.back().x.assign(1, line.x[i]);
      out.back().y.assign(1, line.y[i]);
    } else {
      add(i);
    }
    last = c;
  }
  std::erase_if(out, [](const PlotLine& l) { return l.x.size() < 2; });
  return out;
}

namespace {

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
  const CsvTable table = read_csv_table(file);
  const std::string where = file.string() + ":";
  const std::vector<std::string>& header = table.header;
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
  for (std::size_t row = 0; row < table.rows.size(); ++row) {
    number = table.lines[row];
    const std::vector<std::string>& cells = table.rows[row];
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
      // An axis must span its values in doubles with room for a margin: 1e308 overflowed the
      // range to infinity and PLplot drew a blank figure. No robot goes 1e12 m or m/s.
      if (std::abs(v) > kMaxPlotted)
        throw std::runtime_error(where + std::to_string(number) + ": column '" + name +
                                 "': " + cell + " is beyond +-1e12, which no figure can show");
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
      const std::optional<std::string> text = read_yaml_file(yaml);
      if (!text) throw std::runtime_error(yaml.string() + ": cannot read");
      const YAML::Node root = load_yaml(*text, yaml.string());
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

namespace tracklab::render {
namespace {

// Viridis-like cmap1: dark blue (low) to yellow (high), readable in grey too.
void set_sequential_cmap() {
  PLFLT pos[] = {0.0, 0.5, 1.0};
  PLFLT r[] = {0.267, 0.128, 0.993}, g[] = {0.005, 0.567, 0.906}, b[] = {0.329, 0.551, 0.144};
  plscmap1n(256);
  plscmap1l(1, 3, pos, r, g, b, nullptr);
}

constexpr PLINT kGrey = 15;  // cmap0 slot set to light grey for cells without a value

// Cell edges around each centre: midpoints to its neighbours in ascending order, the outer
// edges half a gap out (or +-0.5 for a single value).
std::vector<std::pair<double, double>> cell_edges(const std::vector<double>& centres) {
  std::vector<double> sorted = centres;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  std::vector<std::pair<double, double>> out;
  for (double c : centres) {
    const std::size_t k = std::lower_bound(sorted.begin(), sorted.end(), c) - sorted.begin();
    const double lo_gap =
        k > 0 ? c - sorted[k - 1] : (k + 1 < sorted.size() ? sorted[k + 1] - c : 1);
    const double hi_gap =
        k + 1 < sorted.size() ? sorted[k + 1] - c : (k > 0 ? c - sorted[k - 1] : 1);
    out.emplace_back(c - lo_gap / 2, c + hi_gap / 2);
  }
  return out;
}

// R type 7 quantile of ascending values.
double quantile7(const std::vector<double>& x, double p) {
  const double h = (x.size() - 1) * p;
  const std::size_t i = static_cast<std::size_t>(std::floor(h));
  if (i + 1 >= x.size()) return x.back();
  return x[i] + (h - i) * (x[i + 1] - x[i]);
}

std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

std::vector<std::filesystem::path> write_heat_map(const HeatMap& map,
                                                  const std::filesystem::path& stem,
                                                  const PlotOptions& options) {
  const std::size_t nx = map.x.size(), ny = map.y.size();
  if (nx == 0 || ny == 0 || map.values.size() != nx * ny ||
      (!map.failed.empty() && map.failed.size() != nx * ny))
    throw std::runtime_error("heat map: " + std::to_string(map.values.size()) + " values for a " +
                             std::to_string(nx) + " x " + std::to_string(ny) + " grid");
  const auto ex = cell_edges(map.x), ey = cell_edges(map.y);
  double x0 = ex.front().first, x1 = ex.front().second, y0 = ey.front().first,
         y1 = ey.front().second;
  for (const auto& [a, b] : ex) x0 = std::min(x0, a), x1 = std::max(x1, b);
  for (const auto& [a, b] : ey) y0 = std::min(y0, a), y1 = std::max(y1, b);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : map.values)
    if (std::isfinite(v) && v > 0)
      lo = std::min(lo, std::log10(v)), hi = std::max(hi, std::log10(v));
  if (!(lo <= hi)) lo = -1, hi = 0;
  if (hi - lo < 1e-9) lo -= 0.5, hi += 0.5;

  std::vector<std::filesystem::path> written;
  std::lock_guard lock(plplot_mutex);
  for (const char* ext : {"png", "svg"}) {
    const char* device = std::string(ext) == "png" ? "pngcairo" : "svg";
    std::filesystem::path file = stem;
    file += std::string(".") + ext;
    figure(file, device, options, 1, [&] {
      set_sequential_cmap();
      plscol0(kGrey, 200, 200, 200);
      pladv(0);
      plvpor(0.1, 0.8, 0.12, 0.9);
      plwind(x0, x1, y0, y1);
      for (std::size_t iy = 0; iy < ny; ++iy)
        for (std::size_t ix = 0; ix < nx; ++ix) {
          const double v = map.values[iy * nx + ix];
          PLFLT px[4] = {ex[ix].first, ex[ix].second, ex[ix].second, ex[ix].first};
          PLFLT py[4] = {ey[iy].first, ey[iy].first, ey[iy].second, ey[iy].second};
          const bool has = std::isfinite(v) && v > 0;
          if (has) {
            plcol1((std::log10(v) - lo) / (hi - lo));
          } else {
            plcol0(kGrey);
          }
          plfill(4, px, py);
          const double cx = (ex[ix].first + ex[ix].second) / 2,
                       cy = (ey[iy].first + ey[iy].second) / 2;
          if (!map.failed.empty() && map.failed[iy * nx + ix]) {
            plcol0(3);  // red cross: some run at this point failed
            plwidth(2.0);
            pljoin(px[0], py[0], px[2], py[2]);
            pljoin(px[1], py[1], px[3], py[3]);
            plwidth(1.0);
          }
          if (nx * ny <= 144) {
            const bool dark = has && (std::log10(v) - lo) / (hi - lo) < 0.5;
            plcol0(dark ? 0 : 1);
            plschr(0, 0.7);
            plptex(cx, cy, 1, 0, 0.5, has ? short_number(v).c_str() : "-");
            plschr(0, 0.9);
          }
        }
      plcol0(1);
      plbox("bcnst", 0, 0, "bcnstv", 0, 0);
      pllab(map.x_label.c_str(), map.y_label.c_str(), map.title.c_str());
      // The colour bar: log10 of the value.
      plvpor(0.85, 0.88, 0.12, 0.9);
      plwind(0, 1, lo, hi);
      for (int k = 0; k < 100; ++k) {
        const double a = lo + (hi - lo) * k / 100.0, b = lo + (hi - lo) * (k + 1) / 100.0;
        PLFLT px[4] = {0, 1, 1, 0}, py[4] = {a, a, b, b};
        plcol1((k + 0.5) / 100.0);
        plfill(4, px, py);
      }
      plcol0(1);
      plbox("bc", 0, 0, "bcmstv", 0, 0);
      plmtex("r", 5.0, 0.5, 0.5, ("log#d10#u " + map.value_label).c_str());
    });
    written.push_back(file);
  }
  return written;
}

std::vector<std::filesystem::path> write_distributions(const std::vector<DistributionPanel>& panels,
                                                       const std::filesystem::path& stem,
                                                       const PlotOptions& options) {
  if (panels.empty()) throw std::runtime_error("distribution: no panels to draw");
  std::vector<std::filesystem::path> written;
  std::lock_guard lock(plplot_mutex);
  for (const char* ext : {"png", "svg"}) {
    const char* device = std::string(ext) == "png" ? "pngcairo" : "svg";
    std::filesystem::path file = stem;
    file += std::string(".") + ext;
    PlotOptions o = options;
    o.height = std::max(o.height, 300 * int(panels.size()));
    figure(file, device, o, int(panels.size()), [&] {
      for (const DistributionPanel& panel : panels) {
        const std::size_t n = panel.groups.size();
        std::vector<std::vector<double>> sorted(n);
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        bool positive = true;
        for (std::size_t g = 0; g < n; ++g) {
          for (double v : panel.groups[g].values)
            if (std::isfinite(v)) sorted[g].push_back(v);
          std::sort(sorted[g].begin(), sorted[g].end());
          for (double v : sorted[g]) lo = std::min(lo, v), hi = std::max(hi, v), positive &= v > 0;
        }
        // Values spread over decades (a controller 10x worse) read better on a log axis.
        const bool log_axis = positive && lo <= hi && hi > 30 * lo;
        auto tr = [&](double v) { return log_axis ? std::log10(v) : v; };
        double y0 = lo <= hi ? tr(lo) : 0, y1 = lo <= hi ? tr(hi) : 1;
        const double pad = std::max(0.08 * (y1 - y0), 1e-12 + 1e-3 * std::abs(y1));
        y0 -= pad, y1 += pad;
        pladv(0);
        plvsta();
        plwind(0.5, double(n) + 0.5, y0, y1);
        plcol0(1);
        plbox("bc", 0, 0, log_axis ? "bcgnstvl" : "bcgnstv", 0, 0);
        pllab("", panel.y_label.c_str(), panel.title.c_str());
        for (std::size_t g = 0; g < n; ++g) {
          const double c = double(g) + 1;
          const std::string label =
              panel.groups[g].label + " (n=" + std::to_string(sorted[g].size()) + ")";
          plcol0(1);
          plmtex("b", 1.5, (double(g) + 0.5) / double(n), 0.5, label.c_str());
          const auto& x = sorted[g];
          if (x.empty()) continue;
          const double p5 = tr(quantile7(x, 0.05)), q1 = tr(quantile7(x, 0.25)),
                       med = tr(quantile7(x, 0.5)), q3 = tr(quantile7(x, 0.75)),
                       p95 = tr(quantile7(x, 0.95));
          const double w = 0.3;
          PLFLT bx[5] = {c - w, c + w, c + w, c - w, c - w}, by[5] = {q1, q1, q3, q3, q1};
          plcol0(run_color(g));
          plfill(4, bx, by);
          plcol0(1);
          plline(5, bx, by);
          plwidth(3.0);
          pljoin(c - w, med, c + w, med);
          plwidth(1.0);
          pljoin(c, q3, c, p95);
          pljoin(c, q1, c, p5);
          pljoin(c - w / 2, p95, c + w / 2, p95);
          pljoin(c - w / 2, p5, c + w / 2, p5);
          std::vector<PLFLT> ox, oy;
          for (double v : x)
            if (tr(v) < p5 || tr(v) > p95) ox.push_back(c), oy.push_back(tr(v));
          if (!ox.empty()) plpoin(PLINT(ox.size()), ox.data(), oy.data(), 4);
        }
      }
    });
    written.push_back(file);
  }
  return written;
}

std::vector<std::filesystem::path> write_line_plot(const LinePlot& plot,
                                                   const std::filesystem::path& stem,
                                                   const PlotOptions& options) {
  // The drawn coordinates: log10 of y on a log axis, pairs that cannot be drawn as NaN.
  std::vector<std::vector<double>> ys(plot.curves.size());
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (std::size_t c = 0; c < plot.curves.size(); ++c) {
    const PlotCurve& curve = plot.curves[c];
    for (std::size_t i = 0; i < std::min(curve.x.size(), curve.y.size()); ++i) {
      double y = curve.y[i];
      y = plot.log_y ? (y > 0 ? std::log10(y) : kNaN) : y;
      ys[c].push_back(y);
      if (std::isfinite(curve.x[i]) && std::isfinite(y)) {
        x0 = std::min(x0, curve.x[i]), x1 = std::max(x1, curve.x[i]);
        y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    }
  }
  if (!(x0 <= x1)) throw std::runtime_error("line plot: no point to draw");
  const double px = std::max(0.03 * (x1 - x0), 0.5), py = std::max(0.05 * (y1 - y0), 1e-3);
  std::vector<std::filesystem::path> written;
  std::lock_guard lock(plplot_mutex);
  for (const char* ext : {"png", "svg"}) {
    const char* device = std::string(ext) == "png" ? "pngcairo" : "svg";
    const auto file = std::filesystem::path(stem.string() + "." + ext);
    figure(file, device, options, 1, [&] {
      plcol0(1);
      plenv(x0 - px, x1 + px, y0 - py, y1 + py, 0, plot.log_y ? 22 : 2);  // +2: a grid
      pllab(plot.xlabel.c_str(), plot.ylabel.c_str(), plot.title.c_str());
      std::vector<Series> legend_entries;
      for (std::size_t c = 0; c < plot.curves.size(); ++c) {
        const PlotCurve& curve = plot.curves[c];
        if (curve.points) {
          std::vector<PLFLT> px_, py_;
          for (std::size_t i = 0; i < ys[c].size(); ++i)
            if (std::isfinite(curve.x[i]) && std::isfinite(ys[c][i]))
              px_.push_back(curve.x[i]), py_.push_back(ys[c][i]);
          plcol0(run_color(c));
          if (!px_.empty()) plpoin(PLINT(px_.size()), px_.data(), py_.data(), 4);
        } else {
          plot_line(curve.x, ys[c], run_color(c), 1);
        }
        legend_entries.push_back({&curve.x, {}, run_color(c), curve.points ? 3 : 1, curve.label});
      }
      legend(legend_entries);
    });
    written.push_back(file);
  }
  return written;
}

}  // namespace tracklab::render
