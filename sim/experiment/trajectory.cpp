#include "sim/experiment/trajectory.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

namespace tracklab {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::string_view kCsvPrefix = "csv:";

void check_time(double t) {
  if (!(t >= 0) || !std::isfinite(t))
    throw std::runtime_error("trajectory: time must be finite and >= 0, got " + std::to_string(t));
}

// Laps repeat: arc length folded into [0, length).
double fold(double s, double length) {
  double r = std::fmod(s, length);
  return r < 0 ? r + length : r;
}

class Square final : public Trajectory {
 public:
  Square(double side, double speed) : side_(side), speed_(speed) {}
  Eigen::Vector2d position(double t) const override {
    auto [k, along] = locate(t);
    return corner(k) + direction(k) * along;
  }
  Eigen::Vector2d velocity(double t) const override { return direction(locate(t).first) * speed_; }
  double duration() const override { return 4 * side_ / speed_; }
  double initial_heading() const override { return 0; }

 private:
  std::pair<int, double> locate(double t) const {
    check_time(t);
    double s = fold(speed_ * t, 4 * side_);
    int k = std::clamp(static_cast<int>(s / side_), 0, 3);
    return {k, s - k * side_};
  }
  Eigen::Vector2d corner(int k) const {
    static constexpr std::array<std::array<double, 2>, 4> c{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
    return Eigen::Vector2d(c[k][0], c[k][1]) * side_;
  }
  static Eigen::Vector2d direction(int k) {
    static constexpr std::array<std::array<double, 2>, 4> d{{{1, 0}, {0, 1}, {-1, 0}, {0, -1}}};
    return {d[k][0], d[k][1]};
  }
  double side_, speed_;
};

class Circle final : public Trajectory {
 public:
  Circle(double radius, double speed) : r_(radius), speed_(speed) {}
  Eigen::Vector2d position(double t) const override {
    double phi = phase(t);
    return {r_ * std::sin(phi), r_ * (1 - std::cos(phi))};
  }
  Eigen::Vector2d velocity(double t) const override {
    double phi = phase(t);
    return {speed_ * std::cos(phi), speed_ * std::sin(phi)};
  }
  double duration() const override { return 2 * kPi * r_ / speed_; }
  double initial_heading() const override { return 0; }

 private:
  // Folding keeps sin/cos accurate over many laps.
  double phase(double t) const {
    check_time(t);
    return fold(speed_ * t, 2 * kPi * r_) / r_;
  }
  double r_, speed_;
};

// Two tangent circles: lower counter-clockwise from its bottom, upper clockwise, lower again.
class FigureEight final : public Trajectory {
 public:
  FigureEight(double radius, double speed) : r_(radius), speed_(speed) {}
  Eigen::Vector2d position(double t) const override {
    auto [upper, a] = locate(t);
    if (upper) return {-r_ * std::sin(a), 3 * r_ - r_ * std::cos(a)};
    return {r_ * std::sin(a), r_ - r_ * std::cos(a)};
  }
  Eigen::Vector2d velocity(double t) const override {
    auto [upper, a] = locate(t);
    if (upper) return {-speed_ * std::cos(a), speed_ * std::sin(a)};
    return {speed_ * std::cos(a), speed_ * std::sin(a)};
  }
  double duration() const override { return 4 * kPi * r_ / speed_; }
  double initial_heading() const override { return 0; }

 private:
  // Which circle, and the angle travelled on it from its bottom point.
  std::pair<bool, double> locate(double t) const {
    check_time(t);
    double s = fold(speed_ * t, 4 * kPi * r_);
    if (s < kPi * r_) return {false, s / r_};
    if (s < 3 * kPi * r_) return {true, (s - kPi * r_) / r_};
    return {false, (s - 2 * kPi * r_) / r_};
  }
  double r_, speed_;
};

// Bernoulli lemniscate p0(u) = a (cos u, sin u cos u) / (1 + sin^2 u), whose speed is
// |p0'(u)| = a / sqrt(1 + sin^2 u); turned by -90 deg and shifted so the tip p0(0) lands on the
// origin heading +x. Constant speed needs the arc length s(u): tabulated by Gauss-Legendre and
// inverted by Newton.
class Lemniscate final : public Trajectory {
 public:
  Lemniscate(double a, double speed) : a_(a), speed_(speed) {
    table_.resize(kIntervals + 1);
    table_[0] = 0;
    for (int i = 0; i < kIntervals; ++i) table_[i + 1] = table_[i] + arc(node(i), node(i + 1));
    length_ = table_.back();
  }
  Eigen::Vector2d position(double t) const override {
    double u = parameter(t);
    double s = std::sin(u), c = std::cos(u), d = 1 + s * s;
    double x0 = a_ * c / d, y0 = a_ * s * c / d;
    return {y0, a_ - x0};
  }
  Eigen::Vector2d velocity(double t) const override {
    double u = parameter(t);
    double s = std::sin(u), d = 1 + s * s;
    double dx0 = -a_ * s * (3 - s * s) / (d * d);
    double dy0 = a_ * (std::cos(2 * u) * d - 0.5 * std::sin(2 * u) * std::sin(2 * u)) / (d * d);
    Eigen::Vector2d tangent(dy0, -dx0);
    return tangent.normalized() * speed_;
  }
  double duration() const override { return length_ / speed_; }
  double initial_heading() const override { return 0; }

 private:
  static constexpr int kIntervals = 256;
  static double node(int i) { return 2 * kPi * i / kIntervals; }
  double ds(double u) const {
    double s = std::sin(u);
    return a_ / std::sqrt(1 + s * s);
  }
  // 5-point Gauss-Legendre: on intervals of 2 pi / 256 its error is below rounding.
  double arc(double u0, double u1) const {
    static constexpr std::array<double, 5> x{0, -0.5384693101056831, 0.5384693101056831,
                                             -0.9061798459386640, 0.9061798459386640};
    static constexpr std::array<double, 5> w{0.5688888888888889, 0.4786286704993665,
                                             0.4786286704993665, 0.2369268850561891,
                                             0.2369268850561891};
    double m = 0.5 * (u0 + u1), h = 0.5 * (u1 - u0), sum = 0;
    for (int k = 0; k < 5; ++k) sum += w[k] * ds(m + h * x[k]);
    return sum * h;
  }
  double parameter(double t) const {
    check_time(t);
    double target = fold(speed_ * t, length_);
    int i =
        static_cast<int>(std::upper_bound(table_.begin(), table_.end(), target) - table_.begin()) -
        1;
    i = std::clamp(i, 0, kIntervals - 1);
    double u0 = node(i);
    double u = u0 + (target - table_[i]) / ds(u0);
    for (int iter = 0; iter < 6; ++iter) {
      double step = (table_[i] + arc(u0, u) - target) / ds(u);
      u -= step;
      if (std::abs(step) < 1e-15) break;
    }
    return u;
  }
  double a_, speed_, length_ = 0;
  std::vector<double> table_;
};

class Line final : public Trajectory {
 public:
  Line(double length, double speed) : length_(length), speed_(speed) {}
  Eigen::Vector2d position(double t) const override {
    check_time(t);
    return {std::min(speed_ * t, length_), 0};
  }
  Eigen::Vector2d velocity(double t) const override {
    check_time(t);
    return {speed_ * t < length_ ? speed_ : 0, 0};
  }
  double duration() const override { return length_ / speed_; }
  double initial_heading() const override { return 0; }

 private:
  double length_, speed_;
};

class CsvTrajectory final : public Trajectory {
 public:
  CsvTrajectory(std::vector<double> t, std::vector<Eigen::Vector2d> p)
      : t_(std::move(t)), p_(std::move(p)) {}
  Eigen::Vector2d position(double t) const override {
    check_time(t);
    if (t <= t_.front()) return p_.front();
    if (t >= t_.back()) return p_.back();
    std::size_t i = segment(t);
    double f = (t - t_[i]) / (t_[i + 1] - t_[i]);
    return p_[i] + f * (p_[i + 1] - p_[i]);
  }
  Eigen::Vector2d velocity(double t) const override {
    check_time(t);
    if (t < t_.front() || t >= t_.back()) return Eigen::Vector2d::Zero();
    std::size_t i = segment(t);
    return (p_[i + 1] - p_[i]) / (t_[i + 1] - t_[i]);
  }
  double duration() const override { return t_.back(); }
  double initial_heading() const override {
    for (std::size_t i = 1; i < p_.size(); ++i) {
      Eigen::Vector2d d = p_[i] - p_[0];
      if (d.x() != 0 || d.y() != 0) return std::atan2(d.y(), d.x());
    }
    return 0;
  }

 private:
  // Index i with t_[i] <= t < t_[i+1], for t_.front() <= t < t_.back().
  std::size_t segment(double t) const {
    return static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin()) - 1;
  }
  std::vector<double> t_;
  std::vector<Eigen::Vector2d> p_;
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

bool parse_number(std::string_view s, double& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size();
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

const TrajectoryParams& builtin_defaults(const std::string& name) {
  static const std::map<std::string, TrajectoryParams> defaults{
      {"square", {{"size", 4.0}, {"speed", 0.3}}},
      {"circle", {{"size", 4.0}, {"speed", 0.3}}},
      {"lemniscate", {{"size", 4.0}, {"speed", 0.3}}},
      {"figure-eight", {{"size", 2.0}, {"speed", 0.3}}},
      {"line", {{"size", 4.0}, {"speed", 0.3}}},
  };
  auto it = defaults.find(name);
  if (it == defaults.end())
    throw std::runtime_error("trajectory '" + name +
                             "': unknown (expected square, circle, lemniscate, figure-eight, "
                             "line or csv:FILE)");
  return it->second;
}

}  // namespace

TrajectoryParams trajectory_defaults(const std::string& name) {
  if (name.starts_with(kCsvPrefix)) return {};
  return builtin_defaults(name);
}

std::unique_ptr<Trajectory> make_trajectory(const std::string& name, const TrajectoryParams& params,
                                            const std::filesystem::path& base_dir) {
  if (name.starts_with(kCsvPrefix)) {
    std::filesystem::path file = name.substr(kCsvPrefix.size());
    if (file.empty()) throw std::runtime_error("trajectory 'csv:': expected csv:FILE");
    if (!params.empty())
      throw std::runtime_error("trajectory '" + name + "': takes no parameters, got '" +
                               params.begin()->first + "'");
    // Relative to base_dir, else to the working folder; named in full, so an error says where.
    file =
        std::filesystem::absolute(base_dir.empty() || file.is_absolute() ? file : base_dir / file)
            .lexically_normal();
    return load_csv_trajectory(file);
  }
  TrajectoryParams p = builtin_defaults(name);
  for (const auto& [key, value] : params) {
    if (!p.contains(key))
      throw std::runtime_error("trajectory '" + name + "': unknown parameter '" + key +
                               "' (expected size, speed)");
    if (!std::isfinite(value) || value <= 0)
      throw std::runtime_error("trajectory '" + name + "': " + key +
                               " must be finite and > 0, got " + std::to_string(value));
    p[key] = value;
  }
  double size = p.at("size"), speed = p.at("speed");
  if (name == "square") return std::make_unique<Square>(size, speed);
  if (name == "circle") return std::make_unique<Circle>(size, speed);
  if (name == "lemniscate") return std::make_unique<Lemniscate>(size, speed);
  if (name == "figure-eight") return std::make_unique<FigureEight>(size, speed);
  return std::make_unique<Line>(size, speed);
}

std::unique_ptr<Trajectory> load_csv_trajectory(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw std::runtime_error(file.string() +
                             ": cannot open trajectory CSV: " + std::strerror(errno));
  std::vector<double> ts;
  std::vector<Eigen::Vector2d> ps;
  std::string raw;
  int line_no = 0;
  bool first = true;
  while (std::getline(in, raw)) {
    ++line_no;
    std::string_view line = trim(raw);
    if (line.empty() || line.front() == '#') continue;
    auto where = [&] { return file.string() + ":" + std::to_string(line_no) + ": "; };
    std::vector<std::string_view> fields = split(line);
    std::array<double, 3> v{};
    bool any_number = false;
    for (std::size_t i = 0; i < fields.size() && i < 3; ++i)
      any_number |= parse_number(fields[i], v[i]);
    if (first && !any_number) {  // a header line such as "t,x,y"
      first = false;
      if (fields.size() != 3)
        throw std::runtime_error(where() + "header has " + std::to_string(fields.size()) +
                                 " fields, expected 3 (t,x,y)");
      // Columns are read by position: a header naming them in another order would be misread.
      if (trim(fields[0]) != "t" || trim(fields[1]) != "x" || trim(fields[2]) != "y")
        throw std::runtime_error(where() + "header must be t,x,y (columns are read in that order)");
      continue;
    }
    first = false;
    if (fields.size() != 3)
      throw std::runtime_error(where() + "expected 3 fields t,x,y, got " +
                               std::to_string(fields.size()));
    static constexpr std::array<const char*, 3> names{"t", "x", "y"};
    for (std::size_t i = 0; i < 3; ++i) {
      if (!parse_number(fields[i], v[i]))
        throw std::runtime_error(where() + names[i] + ": expected a number, got '" +
                                 std::string(trim(fields[i])) + "'");
      if (!std::isfinite(v[i]))
        throw std::runtime_error(where() + names[i] + ": expected a finite number, got '" +
                                 std::string(trim(fields[i])) + "'");
    }
    if (v[0] < 0)
      throw std::runtime_error(where() + "t: expected t >= 0, got " + std::string(fields[0]));
    if (!ts.empty() && !(v[0] > ts.back())) {
      std::ostringstream msg;
      msg.precision(17);
      msg << where() << "t: expected t to increase, got " << v[0] << " after " << ts.back();
      throw std::runtime_error(msg.str());
    }
    ts.push_back(v[0]);
    ps.emplace_back(v[1], v[2]);
  }
  if (in.bad()) throw std::runtime_error(file.string() + ": read error: " + std::strerror(errno));
  if (ts.empty()) throw std::runtime_error(file.string() + ": no data rows (expected lines t,x,y)");
  return std::make_unique<CsvTrajectory>(std::move(ts), std::move(ps));
}

}  // namespace tracklab
