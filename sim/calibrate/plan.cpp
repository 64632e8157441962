#include "sim/calibrate/plan.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

#include "sim/core/format.hpp"
#include "sim/core/yaml_keys.hpp"

namespace tracklab::calibrate {
namespace {

[[noreturn]] void fail(const std::string& file, const YAML::Node& n, const std::string& where,
                       const std::string& what) {
  std::ostringstream os;
  os << file;
  if (n.IsDefined() && !n.Mark().is_null())
    os << ':' << n.Mark().line + 1 << ':' << n.Mark().column + 1;
  os << ": " << where << ": " << what;
  throw std::runtime_error(os.str());
}

// One map of the plan: numbers by key, each consumed key remembered so leftovers are refused.
class Keys {
 public:
  Keys(const YAML::Node& n, std::string where, const std::string& file)
      : n_(n), where_(std::move(where)), file_(file) {
    if (!n_.IsMap()) fail(file_, n_, where_, "expected a mapping");
  }
  bool has(const std::string& k) const { return n_[k].IsDefined() && !n_[k].IsNull(); }
  double number(const std::string& k, double lo, double hi, const char* unit) {
    const YAML::Node v = get(k);
    double x = 0;
    try {
      x = v.as<double>();
    } catch (const YAML::Exception&) {
      fail(file_, v, at(k), std::string("expected a number (") + unit + ")");
    }
    if (!std::isfinite(x) || x < lo || x > hi)
      fail(file_, v, at(k),
           "expected a number in [" + format_number(lo) + ", " + format_number(hi) + "] " + unit +
               ", got " + v.Scalar());
    return x;
  }
  double number_or(const std::string& k, double fallback, double lo, double hi, const char* unit) {
    return has(k) ? number(k, lo, hi, unit) : fallback;
  }
  std::string text(const std::string& k) {
    const YAML::Node v = get(k);
    if (!v.IsScalar() || v.Scalar().empty()) fail(file_, v, at(k), "expected a non-empty string");
    return v.Scalar();
  }
  YAML::Node node(const std::string& k) { return get(k); }
  void finish() const {
    for (auto it = n_.begin(); it != n_.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (!used_.count(k)) fail(file_, it->first, at(k), "unknown key");
    }
  }
  [[noreturn]] void fail_at(const std::string& k, const std::string& what) const {
    fail(file_, n_[k].IsDefined() ? n_[k] : n_, at(k), what);
  }
  const YAML::Node& yaml() const { return n_; }

 private:
  std::string at(const std::string& k) const { return where_.empty() ? k : where_ + "." + k; }
  YAML::Node get(const std::string& k) {
    const YAML::Node v = n_[k];
    if (!v.IsDefined() || v.IsNull()) fail(file_, n_, at(k), "missing required key");
    used_.insert(k);
    return v;
  }
  YAML::Node n_;
  std::string where_;
  const std::string& file_;
  std::set<std::string> used_;
};

// Commands are built per segment: hold a twist for a whole number of periods.
class Builder {
 public:
  Builder(ExcitePlan& p) : p_(p) {}
  void hold(const Twist2& c, double seconds) {
    const auto n = static_cast<std::size_t>(std::llround(seconds / p_.period));
    for (std::size_t i = 0; i < n; ++i) p_.commands.push_back(c);
  }
  void push(const Twist2& c) { p_.commands.push_back(c); }
  std::size_t periods(double seconds) const {
    return static_cast<std::size_t>(std::llround(seconds / p_.period));
  }

 private:
  ExcitePlan& p_;
};

// Speeds beyond these are no excitation a Pioneer-class robot's plan needs; the plan is refused.
constexpr double kMaxV = 1.5, kMaxW = 5.0;  // m/s, rad/s

void add_segment(ExcitePlan& plan, const YAML::Node& node, std::size_t index,
                 const std::string& file) {
  const std::string where = "segments." + std::to_string(index);
  Keys k(node, where, file);
  PlanSegment seg;
  seg.type = k.text("type");
  seg.name = k.has("name") ? k.text("name") : seg.type + " " + std::to_string(index);
  seg.first = plan.commands.size();
  Builder b(plan);
  const double dt = plan.period;
  auto speed = [&](const char* key, double max) {
    return k.number_or(key, 0, -max, max, key[0] == 'v' ? "m/s" : "rad/s");
  };
  auto time = [&](const char* key, double fallback) {
    return k.number_or(key, fallback, 0, 600, "s");
  };
  if (seg.type == "rest") {
    b.hold({}, k.number("duration", dt, 600, "s"));
  } else if (seg.type == "step" || seg.type == "arc") {
    // Out and back: +(v, w) for `hold`, rest, -(v, w) for `hold`, rest. The second half retraces
    // the first (an arc driven backwards with the opposite turn), so the robot returns.
    const Twist2 c{speed("v", kMaxV), speed("w", kMaxW)};
    if (c.v == 0 && c.w == 0) k.fail_at("v", "a step needs v or w (or both) non-zero");
    const double hold = k.number("hold", dt, 600, "s"), rest = time("rest", 1.0);
    b.hold(c, hold);
    b.hold({}, rest);
    b.hold({-c.v, -c.w}, hold);
    b.hold({}, rest);
  } else if (seg.type == "ramp") {
    // 0 -> peak -> 0 over `rise` each way, rest; then the same negative: a speed the profile's
    // acceleration limit never clips, against which the wheel loop's lag shows.
    const Twist2 c{speed("v", kMaxV), speed("w", kMaxW)};
    if (c.v == 0 && c.w == 0) k.fail_at("v", "a ramp needs v or w (or both) non-zero");
    const std::size_t n = b.periods(k.number("rise", dt, 600, "s"));
    const double rest = time("rest", 1.0);
    for (double sign : {1.0, -1.0}) {
      for (std::size_t i = 1; i <= n; ++i) {
        const double f = static_cast<double>(i) / static_cast<double>(n);
        b.push({sign * f * c.v, sign * f * c.w});
      }
      for (std::size_t i = n; i-- > 0;) {
        const double f = static_cast<double>(i) / static_cast<double>(n);
        b.push({sign * f * c.v, sign * f * c.w});
      }
      b.hold({}, rest);
    }
  } else if (seg.type == "stop_and_go") {
    // `repeat` bursts at (v, w), each `go` long and followed by `stop` at zero, then as many
    // backwards: the acceleration and deceleration limits, over and over.
    const Twist2 c{speed("v", kMaxV), speed("w", kMaxW)};
    if (c.v == 0 && c.w == 0) k.fail_at("v", "stop_and_go needs v or w (or both) non-zero");
    const double go = k.number("go", dt, 60, "s"), stop = k.number("stop", dt, 60, "s");
    const int repeat = static_cast<int>(k.number("repeat", 1, 100, "bursts"));
    for (double sign : {1.0, -1.0})
      for (int i = 0; i < repeat; ++i) {
        b.hold({sign * c.v, sign * c.w}, go);
        b.hold({}, stop);
      }
  } else if (seg.type == "chirp") {
    // A sine whose frequency sweeps linearly from f0 to f1 Hz over `duration`, in v, w or both:
    // the wheel loop's and the latency's phase across the band. Starts and ends at zero.
    const double av = speed("v", kMaxV), aw = speed("w", kMaxW);
    if (av == 0 && aw == 0) k.fail_at("v", "a chirp needs a v or w amplitude");
    const double f0 = k.number("f0", 0.01, 10, "Hz"), f1 = k.number("f1", 0.01, 10, "Hz");
    const double T = k.number("duration", 1, 600, "s");
    const std::size_t n = b.periods(T);
    // Then the same sweep negated, so the robot retraces it and ends where it started.
    for (double sign : {1.0, -1.0})
      for (std::size_t i = 0; i < n; ++i) {
        const double t = static_cast<double>(i) * dt;
        const double phase = 2 * std::numbers::pi * (f0 * t + 0.5 * (f1 - f0) * t * t / T);
        const double s = sign * std::sin(phase);
        b.push({av * s, aw * s});
      }
    b.hold({}, time("rest", 1.0));
  } else if (seg.type == "square") {
    // UMBmark: a square of `side` driven at v with turns in place at w, counter-clockwise (ccw)
    // or clockwise (cw); driving it both ways separates wheel-radius from track errors.
    const double side = k.number("side", 0.1, 10, "m");
    const double v = k.number("v", 0.01, kMaxV, "m/s"), w = k.number("w", 0.01, kMaxW, "rad/s");
    const std::string dir = k.text("direction");
    if (dir != "ccw" && dir != "cw")
      k.fail_at("direction", "expected ccw or cw, got '" + dir + "'");
    const double rest = time("rest", 0.5);
    // Whole periods for each side and turn, the speeds trimmed to them: a side is `side` long
    // and a turn a quarter turn exactly, so the square closes.
    const std::size_t n_side = std::max<std::size_t>(1, b.periods(side / v));
    const std::size_t n_turn = std::max<std::size_t>(1, b.periods(std::numbers::pi / 2 / w));
    const double v_side = side / (static_cast<double>(n_side) * dt);
    const double w_turn = std::numbers::pi / 2 / (static_cast<double>(n_turn) * dt);
    for (int i = 0; i < 4; ++i) {
      for (std::size_t k = 0; k < n_side; ++k) b.push({v_side, 0});
      b.hold({}, rest);
      for (std::size_t k = 0; k < n_turn; ++k) b.push({0, dir == "ccw" ? w_turn : -w_turn});
      b.hold({}, rest);
    }
  } else {
    k.fail_at("type", "expected one of rest, step, arc, ramp, stop_and_go, chirp, square, got '" +
                          seg.type + "'");
  }
  k.finish();
  seg.count = plan.commands.size() - seg.first;
  if (seg.count == 0)
    fail(file, node, where, "the segment holds no command (durations shorter than the period)");
  plan.segment_of.resize(plan.commands.size(), plan.segments.size());
  plan.segments.push_back(seg);
}

}  // namespace

ExcitePlan parse_plan(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = load_yaml(text, name);
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << name;
    if (!e.mark.is_null()) os << ':' << e.mark.line + 1 << ':' << e.mark.column + 1;
    os << ": malformed YAML: " << e.msg;
    throw std::runtime_error(os.str());
  }
  if (!root.IsDefined() || root.IsNull()) throw std::runtime_error(name + ": empty plan");
  ExcitePlan plan;
  plan.file = name;
  plan.yaml = text;
  Keys top(root, "", name);
  plan.name = top.text("name");
  plan.period = top.number("period", 0.001, 10, "s");
  const YAML::Node segs = top.node("segments");
  if (!segs.IsSequence() || segs.size() == 0)
    fail(name, segs, "segments", "expected a non-empty list of segments");
  for (std::size_t i = 0; i < segs.size(); ++i) add_segment(plan, segs[i], i, name);
  top.finish();
  return plan;
}

ExcitePlan load_plan(const std::filesystem::path& file) {
  const std::optional<std::string> text = read_yaml_file(file);
  if (!text) throw std::runtime_error(file.string() + ": cannot open excitation plan");
  ExcitePlan plan = parse_plan(*text, file.string());
  plan.file = file;
  return plan;
}

Footprint footprint(const ExcitePlan& plan, double margin) {
  Footprint f;
  f.margin = margin;
  double x = 0, y = 0, th = 0;
  const double dt = plan.period;
  for (const Twist2& c : plan.commands) {
    // Exact arc of one period at constant (v, w).
    if (std::abs(c.w) > 1e-12) {
      const double r = c.v / c.w;
      x += r * (std::sin(th + c.w * dt) - std::sin(th));
      y -= r * (std::cos(th + c.w * dt) - std::cos(th));
    } else {
      x += c.v * dt * std::cos(th);
      y += c.v * dt * std::sin(th);
    }
    th += c.w * dt;
    f.x_min = std::min(f.x_min, x), f.x_max = std::max(f.x_max, x);
    f.y_min = std::min(f.y_min, y), f.y_max = std::max(f.y_max, y);
  }
  f.end_distance = std::hypot(x, y);
  return f;
}

std::pair<double, double> parse_space(const std::string& text, const std::string& option) {
  const auto x = text.find_first_of("xX");
  auto number = [&](const std::string& s) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || s.empty() || !std::isfinite(v) || !(v > 0))
      throw std::invalid_argument(option + ": expected WxH in metres (e.g. 3x3), got '" + text +
                                  "'");
    return v;
  };
  if (x == std::string::npos)
    throw std::invalid_argument(option + ": expected WxH in metres (e.g. 3x3), got '" + text + "'");
  return {number(text.substr(0, x)), number(text.substr(x + 1))};
}

void check_space(const ExcitePlan& plan, double width, double height, double margin) {
  const Footprint f = footprint(plan, margin);
  if (f.width() > width || f.height() > height) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  ": the plan needs %.2f m x %.2f m (its path x %.2f..%.2f m, y %.2f..%.2f m from "
                  "the start, facing +x, and %.3f m of body around it); the space is %.2f m x "
                  "%.2f m",
                  f.width(), f.height(), f.x_min, f.x_max, f.y_min, f.y_max, margin, width, height);
    throw std::runtime_error(plan.file.string() + buf);
  }
}

}  // namespace tracklab::calibrate
