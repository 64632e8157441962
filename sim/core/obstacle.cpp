#include "sim/core/obstacle.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace tracklab {

namespace {

std::string trim(const std::string& s) {
  auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// Reads exactly n numbers from a line, or throws naming the file and line.
std::vector<double> numbers(const std::string& line, int n, const std::string& where,
                            const char* what) {
  std::istringstream in(line);
  std::vector<double> v;
  double d;
  while (in >> d) v.push_back(d);
  in.clear();
  std::string rest;
  if (static_cast<int>(v.size()) != n || (in >> rest) || !std::isfinite(v[0]))
    throw std::runtime_error(where + ": expected " + what + ", got '" + line + "'");
  for (double x : v)
    if (!std::isfinite(x)) throw std::runtime_error(where + ": a number is not finite");
  return v;
}

}  // namespace

void validate(const Obstacle& o, const std::string& what) {
  auto positive = [&](double v, const char* name) {
    if (!std::isfinite(v) || !(v > 0))
      throw std::invalid_argument(what + ": " + name + " must be a number > 0 (m)");
  };
  for (double v : {o.x, o.y, o.yaw})
    if (!std::isfinite(v)) throw std::invalid_argument(what + ": x, y and yaw must be finite");
  positive(o.height, "height");
  if (o.shape == Obstacle::Shape::Box) {
    positive(o.length, "length");
    positive(o.width, "width");
  } else {
    positive(o.radius, "radius");
  }
}

std::vector<Obstacle> parse_aria_map(const std::string& text, const std::string& file,
                                     const MapOptions& opt) {
  std::istringstream in(text);
  std::string line;
  int n = 0;
  enum class Section { kHeader, kLines, kData } section = Section::kHeader;
  std::vector<Obstacle> out;
  bool first = true;
  while (std::getline(in, line)) {
    ++n;
    std::string t = trim(line);
    const std::string where = file + ":" + std::to_string(n);
    if (first) {
      if (t.rfind("2D-Map", 0) != 0)
        throw std::runtime_error(where + ": not an ARIA map (expected a first line 2D-Map)");
      first = false;
      continue;
    }
    if (t.empty() || t[0] == ';' || t[0] == '#') continue;
    if (t == "LINES") {
      section = Section::kLines;
      continue;
    }
    if (t == "DATA") {
      section = Section::kData;
      continue;
    }
    if (section == Section::kHeader) continue;  // MinPos:, NumPoints:, Cairn:, ... not obstacles
    if (section == Section::kLines) {
      auto v = numbers(t, 4, where, "a LINES segment 'x1 y1 x2 y2' (mm)");
      double x1 = v[0] / 1000, y1 = v[1] / 1000, x2 = v[2] / 1000, y2 = v[3] / 1000;
      Obstacle w;
      w.x = (x1 + x2) / 2;
      w.y = (y1 + y2) / 2;
      w.yaw = std::atan2(y2 - y1, x2 - x1);
      // The wall's ends overlap by half its thickness, so corners close.
      w.length = std::hypot(x2 - x1, y2 - y1) + opt.wall_thickness;
      w.width = opt.wall_thickness;
      w.height = opt.wall_height;
      out.push_back(w);
    } else {
      auto v = numbers(t, 2, where, "a DATA point 'x y' (mm)");
      Obstacle p;
      p.x = v[0] / 1000;
      p.y = v[1] / 1000;
      p.length = p.width = opt.post_size;
      p.height = opt.post_height;
      out.push_back(p);
    }
  }
  if (first) throw std::runtime_error(file + ": empty file, not an ARIA map");
  return out;
}

std::vector<Obstacle> load_aria_map(const std::filesystem::path& file, const MapOptions& opt) {
  std::ifstream f(file);
  if (!f) throw std::runtime_error(file.string() + ": cannot open the map file");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_aria_map(ss.str(), file.string(), opt);
}

}  // namespace tracklab
