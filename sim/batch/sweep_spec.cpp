#include "sim/batch/sweep_spec.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>

#include "sim/core/format.hpp"
#include "sim/core/yaml_keys.hpp"

namespace tracklab::session {
namespace {

namespace fs = std::filesystem;

// Far beyond any sweep worth running on one machine, and small enough to expand in memory.
constexpr std::size_t kMaxRuns = 10'000'000;

constexpr std::array<std::string_view, 8> kSpecKeys{"config", "grid", "random", "samples",
                                                    "seed",   "set",  "keep",   "controllers"};
constexpr std::array<std::string_view, 3> kKeepValues{"all", "failed", "none"};

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

bool contains(const auto& list, std::string_view s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

std::string_view trim(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

enum class Number { ok, not_a_number, non_finite, out_of_range };

// Classifies text as a number the way load_scenario reads one (from_chars, optional '+'), and
// recognises the non-finite spellings of C and of YAML so they are refused, not taken as text.
Number parse_number(std::string_view s, double& out) {
  s = trim(s);
  std::string lower(s);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::string_view bare = lower;
  if (!bare.empty() && (bare.front() == '+' || bare.front() == '-')) bare.remove_prefix(1);
  if (bare == ".inf" || bare == ".nan") return Number::non_finite;
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && (s.front() == '+' || s.front() == '-')) return Number::not_a_number;
  }
  if (s.empty()) return Number::not_a_number;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  if (end != s.data() + s.size()) return Number::not_a_number;
  if (ec == std::errc::result_out_of_range) return Number::out_of_range;
  if (ec != std::errc()) return Number::not_a_number;
  return std::isfinite(out) ? Number::ok : Number::non_finite;
}

// A finite number or an error naming `what` (the part of the text it came from).
double require_number(std::string_view text, const std::string& where, const std::string& what) {
  double v = 0;
  switch (parse_number(text, v)) {
    case Number::ok:
      return v;
    case Number::non_finite:
      fail(where, what + " must be a finite number, got '" + std::string(trim(text)) + "'");
    case Number::out_of_range:
      fail(where, what + " is out of range, got '" + std::string(trim(text)) + "'");
    case Number::not_a_number:
      break;
  }
  fail(where, what + " must be a number, got '" + std::string(trim(text)) + "'");
}

// A whole number >= 0 written in decimal, nothing else.
bool parse_count(std::string_view s, std::uint64_t& out) {
  s = trim(s);
  if (s.empty()) return false;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size();
}

// A scenario key path: dotted plain names. The scenario loader decides whether it exists.
void check_key(const std::string& key, const std::string& where, bool varied = true) {
  const bool chars_ok = !key.empty() && std::all_of(key.begin(), key.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '-' || c == '.';
  });
  if (!chars_ok || key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos)
    fail(where,
         "malformed key '" + key + "' (expected a dotted scenario key such as controller.k_x)");
  // Runs are grouped by controller for the summary, so controllers vary only through their list.
  if (varied && key == "controller.name")
    fail(where, "controller.name cannot vary here; list the controllers under `controllers`");
}

// One value of a list: a number becomes its shortest round-trip form, anything else stays text.
std::string list_value(std::string_view item, const std::string& where) {
  item = trim(item);
  if (item.empty()) fail(where, "empty value in the list");
  double v = 0;
  switch (parse_number(item, v)) {
    case Number::ok:
      return format_number(v);
    case Number::non_finite:
      fail(where, "'" + std::string(item) + "' is not a finite number");
    case Number::out_of_range:
      fail(where, "'" + std::string(item) + "' is out of range");
    case Number::not_a_number:
      break;
  }
  return std::string(item);
}

void check_distinct(const std::vector<std::string>& values, const std::string& where,
                    bool from_range) {
  std::set<std::string_view> seen;
  for (const std::string& v : values)
    if (!seen.insert(v).second)
      fail(where, from_range ? "the range is too narrow for N: value " + v + " repeats"
                             : "value '" + v + "' is listed twice");
}

// A grid value as the user meant it. Each step is rounded once or twice, so 0.2:1:5 computes
// 0.6000000000000001 and -1:1:21 computes 0.10000000000000009 where 0.6 and 0.1 were meant.
// `tolerance` bounds that error (a few ulps of the range's ends); a decimal of at most 12
// digits that close is what the grid meant, and longer values (1/3) keep every digit.
std::string grid_decimal(double x, double tolerance) {
  if (std::abs(x) <= tolerance) return "0";
  for (int digits = 1; digits <= 12; ++digits) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    double y = 0;
    if (parse_number(buf, y) == Number::ok && std::abs(y - x) <= tolerance) return format_number(y);
  }
  return format_number(x);
}

// "LO:HI:N" gives N evenly spaced values, LO and HI included.
std::vector<std::string> range_values(std::string_view text, const std::string& where) {
  const auto first = text.find(':'), second = text.find(':', first + 1);
  const double lo = require_number(text.substr(0, first), where, "LO");
  const double hi = require_number(text.substr(first + 1, second - first - 1), where, "HI");
  std::uint64_t n = 0;
  const std::string_view n_text = trim(text.substr(second + 1));
  if (!parse_count(n_text, n))
    fail(where, "N must be a whole number >= 1, got '" + std::string(n_text) + "'");
  if (n == 0) fail(where, "empty range (N = 0)");
  if (lo > hi)
    fail(where, "reversed range (" + format_number(lo) + " > " + format_number(hi) + ")");
  if (n > kMaxRuns) fail(where, "N = " + std::to_string(n) + " is more than a sweep can run");
  if (n == 1) return {format_number(lo)};
  if (lo == hi)
    fail(where, "LO = HI gives the same value " + std::to_string(n) + " times; write N = 1");
  const double width = hi - lo;
  if (!std::isfinite(width)) fail(where, "the range is too wide to divide");
  const double magnitude = std::max(std::abs(lo), std::abs(hi));
  const double tolerance = 4 * (std::nextafter(magnitude, INFINITY) - magnitude);
  std::vector<std::string> values;
  for (std::uint64_t k = 0; k < n; ++k) {
    const double v = lo + width * static_cast<double>(k) / static_cast<double>(n - 1);
    values.push_back(k == 0       ? format_number(lo)
                     : k + 1 == n ? format_number(hi)
                                  : grid_decimal(v, tolerance));
  }
  check_distinct(values, where, true);
  return values;
}

// The text after "KEY=" of a grid axis: a range if it reads as LO:HI:N, else a list. Text whose
// first field is not a number ("csv:/path.csv") is a one-value list, not a malformed range.
std::vector<std::string> grid_values(std::string_view text, const std::string& where) {
  text = trim(text);
  if (text.empty()) fail(where, "expected LO:HI:N or v1,v2,...");
  double lo = 0;
  if (std::count(text.begin(), text.end(), ':') == 2 && text.find(',') == std::string_view::npos &&
      parse_number(text.substr(0, text.find(':')), lo) != Number::not_a_number)
    return range_values(text, where);
  std::vector<std::string> values;
  for (const std::string& item : split(std::string(text), ','))
    values.push_back(list_value(item, where));
  check_distinct(values, where, false);
  return values;
}

void check_random(const RandomAxis& axis, const std::string& where) {
  if (!std::isfinite(axis.a) || !std::isfinite(axis.b))
    fail(where, "parameters must be finite numbers");
  if (axis.dist == RandomAxis::Dist::uniform) {
    if (!(axis.b > axis.a))
      fail(where, "empty interval: b (" + format_number(axis.b) + ") must be > a (" +
                      format_number(axis.a) + ")");
    if (!std::isfinite(axis.b - axis.a)) fail(where, "the interval is too wide");
  } else if (!(axis.b > 0)) {
    fail(where, "sigma must be > 0, got " + format_number(axis.b));
  }
}

// The text after "KEY=" of a random axis: DIST(a,b).
RandomAxis random_axis(const std::string& key, std::string_view text, const std::string& where) {
  text = trim(text);
  const auto open = text.find('(');
  if (open == std::string_view::npos || text.back() != ')')
    fail(where, "expected uniform(a,b), normal(mu,sigma) or lognormal(mu,sigma)");
  const std::string name(trim(text.substr(0, open)));
  RandomAxis axis{key, RandomAxis::Dist::uniform, 0, 1};
  if (name == "uniform") {
    axis.dist = RandomAxis::Dist::uniform;
  } else if (name == "normal") {
    axis.dist = RandomAxis::Dist::normal;
  } else if (name == "lognormal") {
    axis.dist = RandomAxis::Dist::lognormal;
  } else {
    fail(where, "unknown distribution '" + name + "' (expected uniform, normal or lognormal)");
  }
  const auto args = split(std::string(text.substr(open + 1, text.size() - open - 2)), ',');
  if (args.size() != 2)
    fail(where, name + " takes two numbers, got " + std::to_string(args.size()));
  const bool uniform = axis.dist == RandomAxis::Dist::uniform;
  axis.a = require_number(args[0], where, uniform ? "a" : "mu");
  axis.b = require_number(args[1], where, uniform ? "b" : "sigma");
  check_random(axis, where);
  return axis;
}

// "KEY=VALUE" split at the first '=', KEY trimmed; an error when either side is missing.
std::pair<std::string, std::string_view> split_assignment(std::string_view text,
                                                          const std::string& where,
                                                          const char* expected) {
  const auto eq = text.find('=');
  if (eq == std::string_view::npos) fail(where, std::string("expected ") + expected);
  std::string key(trim(text.substr(0, eq)));
  if (key.empty()) fail(where, std::string("expected ") + expected + " (KEY is missing)");
  return {std::move(key), text.substr(eq + 1)};
}

void check_set(const std::string& text, const std::string& where) {
  auto [key, value] = split_assignment(text, where, "KEY=VALUE");
  check_key(key, where, false);
  if (trim(value).empty()) fail(where, "expected a value after '='");
}

std::string set_key(const std::string& text) {
  return std::string(trim(std::string_view(text).substr(0, text.find('='))));
}

// ---- Random draws --------------------------------------------------------------------------

// splitmix64's output function: a bijective 64-bit mix with good avalanche.
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The (i+1)-th splitmix64 output from state `seed`: a counter-based hash of (seed, i).
std::uint64_t derive(std::uint64_t seed, std::uint64_t i) {
  return mix64(seed + 0x9e3779b97f4a7c15ULL * (i + 1));
}

// FNV-1a: a fixed, portable hash of the axis key (std::hash may differ between libraries).
std::uint64_t hash_key(std::string_view key) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : key) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

// The sample alone, not the grid point nor the controller: every grid point and every controller
// meets the same random robots (common random numbers), so gain and controller comparisons are
// paired, not blurred by different draws. Counter-based, so growing `samples` keeps the draws
// already made.
std::uint64_t sample_seed(std::uint64_t sweep_seed, std::size_t sample) {
  return derive(sweep_seed, sample);
}

// [0, 1) with 53 random bits. std::uniform_real_distribution and std::normal_distribution are
// left to each standard library, so draws are made here from mt19937_64's specified output.
double uniform01(std::mt19937_64& engine) {
  return static_cast<double>(engine() >> 11) * 0x1.0p-53;
}

double standard_normal(std::mt19937_64& engine) {
  const double u1 = 1.0 - uniform01(engine);  // (0, 1]: log(u1) is finite
  const double u2 = uniform01(engine);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);  // Box-Muller
}

// Each axis draws from its own engine, keyed by its name, so adding or removing another random
// axis leaves this one's values unchanged.
double draw(const RandomAxis& axis, std::uint64_t seed) {
  std::mt19937_64 engine(derive(seed, hash_key(axis.key)));
  switch (axis.dist) {
    case RandomAxis::Dist::uniform: {
      const double v = axis.a + (axis.b - axis.a) * uniform01(engine);
      return v < axis.b ? v : std::nextafter(axis.b, axis.a);  // rounding may reach b
    }
    case RandomAxis::Dist::normal:
      return axis.a + axis.b * standard_normal(engine);
    case RandomAxis::Dist::lognormal:
      return std::exp(axis.a + axis.b * standard_normal(engine));
  }
  return 0;
}

std::size_t grid_points(const SweepSpec& spec) {
  std::size_t n = 1;
  for (const GridAxis& axis : spec.grid) {
    if (axis.values.empty()) return 0;
    if (n > kMaxRuns / axis.values.size()) return kMaxRuns + 1;
    n *= axis.values.size();
  }
  return n;
}

// ---- YAML -----------------------------------------------------------------------------------

struct Reader {
  std::string name;
  fs::path base_dir;
  std::map<std::string, std::string> axis_origins;  // varied key -> "FILE:LINE", for duplicates
  std::set<std::string> skip;                       // keys the caller reads (a bench task's name)

  std::string at(const YAML::Mark& mark) const {
    return name + ":" + std::to_string(mark.line + 1);
  }
  std::string at(const YAML::Node& node) const { return at(node.Mark()); }

  const std::string& scalar(const YAML::Node& node, const std::string& key,
                            const char* expected) const {
    if (!node.IsScalar()) fail(at(node) + ": " + key, std::string("expected ") + expected);
    return node.Scalar();
  }

  void claim_axis(const std::string& key, const std::string& where) {
    auto [it, fresh] = axis_origins.emplace(key, where);
    if (!fresh) fail(where, "duplicate axis key (first at " + it->second + ")");
  }

  // Walks a grid/random map; nested maps and dotted names both spell a dotted key.
  template <class Leaf>
  void walk(const YAML::Node& node, const std::string& section, const std::string& prefix,
            Leaf&& leaf) {
    const std::string label = prefix.empty() ? section : section + "." + prefix;
    if (!node.IsMap()) fail(at(node) + ": " + label, "expected a map of scenario keys");
    for (const auto& kv : node) {
      const std::string& name = scalar(kv.first, label, "a plain key");
      const std::string key = prefix.empty() ? name : prefix + "." + name;
      if (kv.second.IsMap()) {
        walk(kv.second, section, key, leaf);
        continue;
      }
      const std::string where = at(kv.first) + ": " + section + "." + key;
      check_key(key, where);
      claim_axis(key, where);
      leaf(key, kv.second, where);
    }
  }

  void read_grid(const YAML::Node& node, SweepSpec& spec) {
    walk(node, "grid", "", [&](const std::string& key, const YAML::Node& v, const std::string& w) {
      GridAxis axis{key, {}};
      if (v.IsScalar()) {
        axis.values = grid_values(v.Scalar(), w + ": \"" + v.Scalar() + "\"");
      } else if (v.IsSequence()) {
        if (v.size() == 0) fail(w, "empty list of values");
        for (std::size_t i = 0; i < v.size(); ++i) {
          const std::string item_where = at(v[i]) + ": grid." + key + "[" + std::to_string(i) + "]";
          if (!v[i].IsScalar()) fail(item_where, "expected a value");
          axis.values.push_back(list_value(v[i].Scalar(), item_where));
        }
        check_distinct(axis.values, w, false);
      } else {
        fail(w, "expected \"LO:HI:N\", \"v1,v2,...\" or a list of values");
      }
      spec.grid.push_back(std::move(axis));
    });
  }

  void read_random(const YAML::Node& node, SweepSpec& spec) {
    walk(node, "random", "",
         [&](const std::string& key, const YAML::Node& v, const std::string& w) {
           if (!v.IsScalar())
             fail(w,
                  "expected \"uniform(a,b)\", \"normal(mu,sigma)\" or "
                  "\"lognormal(mu,sigma)\"");
           spec.random.push_back(random_axis(key, v.Scalar(), w + ": \"" + v.Scalar() + "\""));
         });
  }

  std::vector<std::string> read_list(const YAML::Node& node, const std::string& key,
                                     const char* expected) const {
    if (!node.IsSequence()) fail(at(node) + ": " + key, std::string("expected ") + expected);
    std::vector<std::string> out;
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string where = at(node[i]) + ": " + key + "[" + std::to_string(i) + "]";
      if (!node[i].IsScalar()) fail(where, "expected a value");
      out.emplace_back(trim(node[i].Scalar()));
      if (out.back().empty()) fail(where, "empty value");
    }
    return out;
  }

  void read_controllers(const YAML::Node& node, SweepSpec& spec) const {
    spec.controllers =
        read_list(node, "controllers", "a list of controller names, e.g. [lacr, pi]");
    for (std::size_t i = 0; i < spec.controllers.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (spec.controllers[i] == spec.controllers[j])
          fail(at(node[i]) + ": controllers[" + std::to_string(i) + "]",
               "'" + spec.controllers[i] + "' is listed twice");
  }

  void read_set(const YAML::Node& node, SweepSpec& spec) const {
    spec.set = read_list(node, "set", "a list of \"KEY=VALUE\" overrides");
    for (std::size_t i = 0; i < spec.set.size(); ++i)
      check_set(spec.set[i],
                at(node[i]) + ": set[" + std::to_string(i) + "]: \"" + spec.set[i] + "\"");
  }

  fs::path read_config(const YAML::Node& node) const {
    fs::path config = std::string(trim(scalar(node, "config", "a scenario file path")));
    if (config.empty() || config.is_absolute() || base_dir.empty()) return config;
    std::error_code ec;
    const fs::path beside = fs::absolute(base_dir / config, ec).lexically_normal();
    return !ec && fs::exists(beside, ec) ? beside : config;
  }

  SweepSpec read(const YAML::Node& root) {
    SweepSpec spec;
    if (root.IsNull()) return spec;
    if (!root.IsMap()) fail(at(root), "expected a map of sweep keys at the top level");
    std::map<std::string, std::string> seen;
    YAML::Node set_node;
    for (const auto& kv : root) {
      const std::string& key = scalar(kv.first, "(top level)", "a plain key");
      const std::string where = at(kv.first) + ": " + key;
      if (skip.count(key)) continue;
      if (!contains(kSpecKeys, key))
        fail(where,
             "unknown key (expected config, controllers, grid, random, samples, seed, set "
             "or keep)");
      auto [it, fresh] = seen.emplace(key, at(kv.first));
      if (!fresh) fail(where, "duplicate key (first at " + it->second + ")");
      const YAML::Node& v = kv.second;
      if (key == "config") {
        spec.config = read_config(v);
      } else if (key == "controllers") {
        read_controllers(v, spec);
      } else if (key == "grid") {
        read_grid(v, spec);
      } else if (key == "random") {
        read_random(v, spec);
      } else if (key == "samples") {
        std::uint64_t n = 0;
        if (!parse_count(scalar(v, where, "a whole number"), n) || n == 0)
          fail(where, "expected a whole number >= 1, got '" + v.Scalar() + "'");
        if (n > kMaxRuns) fail(where, std::to_string(n) + " is more than a sweep can run");
        spec.samples = static_cast<std::size_t>(n);
      } else if (key == "seed") {
        if (!parse_count(scalar(v, where, "a whole number"), spec.seed))
          fail(where, "expected a whole number from 0 to 2^64-1, got '" + v.Scalar() + "'");
      } else if (key == "set") {
        set_node = v;
        read_set(v, spec);
      } else if (key == "keep") {
        spec.keep = std::string(trim(scalar(v, where, "all, failed or none")));
        if (!contains(kKeepValues, spec.keep))
          fail(where, "expected all, failed or none, got '" + spec.keep + "'");
      }
    }
    for (std::size_t i = 0; i < spec.set.size(); ++i) {
      auto it = axis_origins.find(set_key(spec.set[i]));
      if (it != axis_origins.end())
        fail(at(set_node[i]) + ": set[" + std::to_string(i) + "]",
             it->first + " is both fixed here and varied at " + it->second);
      if (set_key(spec.set[i]) == "controller.name" && !spec.controllers.empty())
        fail(at(set_node[i]) + ": set[" + std::to_string(i) + "]",
             "controller.name is fixed here but `controllers` lists several");
    }
    return spec;
  }
};

}  // namespace

const char* to_string(RandomAxis::Dist dist) {
  switch (dist) {
    case RandomAxis::Dist::uniform:
      return "uniform";
    case RandomAxis::Dist::normal:
      return "normal";
    case RandomAxis::Dist::lognormal:
      return "lognormal";
  }
  return "?";
}

std::string describe(const RandomAxis& axis) {
  return std::string(to_string(axis.dist)) + "(" + format_number(axis.a) + "," +
         format_number(axis.b) + ")";
}

GridAxis parse_grid(std::string_view text) {
  const std::string where = "--grid " + std::string(text);
  auto [key, value] = split_assignment(text, where, "KEY=LO:HI:N or KEY=v1,v2,...");
  check_key(key, where);
  return {key, grid_values(value, where)};
}

RandomAxis parse_random(std::string_view text) {
  const std::string where = "--random " + std::string(text);
  auto [key, value] =
      split_assignment(text, where, "KEY=uniform(a,b), normal(mu,sigma) or lognormal(mu,sigma)");
  check_key(key, where);
  return random_axis(key, value, where);
}

void validate(const SweepSpec& spec) {
  if (spec.samples == 0) fail("--samples 0", "expected a whole number >= 1");
  if (!contains(kKeepValues, spec.keep))
    fail("--keep " + spec.keep, "expected all, failed or none");
  for (std::size_t i = 0; i < spec.controllers.size(); ++i) {
    if (trim(spec.controllers[i]).empty()) fail("--controllers", "empty controller name");
    for (std::size_t j = 0; j < i; ++j)
      if (spec.controllers[i] == spec.controllers[j])
        fail("--controllers", "'" + spec.controllers[i] + "' is listed twice");
  }
  std::vector<std::string> keys;
  const auto claim = [&](const std::string& key, const std::string& where) {
    check_key(key, where);
    if (contains(keys, key)) fail(where, key + " varies twice");
    keys.push_back(key);
  };
  for (const GridAxis& axis : spec.grid) {
    const std::string where = "--grid " + axis.key;
    claim(axis.key, where);
    if (axis.values.empty()) fail(where, "no values");
    for (const std::string& v : axis.values)
      if (v.empty() || trim(v) != v)
        fail(where, "value '" + v + "' is empty or padded with spaces");
    check_distinct(axis.values, where, false);
  }
  for (const RandomAxis& axis : spec.random) {
    const std::string where = "--random " + axis.key + "=" + describe(axis);
    claim(axis.key, where);
    check_random(axis, where);
  }
  for (const std::string& s : spec.set) {
    const std::string where = "--set " + s;
    check_set(s, where);
    if (contains(keys, set_key(s))) fail(where, set_key(s) + " is both fixed and varied");
    if (set_key(s) == "controller.name" && !spec.controllers.empty())
      fail(where, "controller.name is fixed but --controllers lists several");
  }
  run_count(spec);
}

SweepSpec parse_sweep_spec(std::string_view yaml, const std::string& name,
                           const fs::path& base_dir) {
  YAML::Node root;
  try {
    root = load_yaml(std::string(yaml), name);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(name + ":" + std::to_string(e.mark.line + 1) +
                             ": YAML syntax error: " + e.msg);
  }
  try {
    return parse_sweep_spec_node(root, name, base_dir);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    throw std::runtime_error(what.starts_with(name + ":") ? what : name + ": " + what);
  }
}

SweepSpec parse_sweep_spec_node(const YAML::Node& node, const std::string& name,
                                const fs::path& base_dir, const std::set<std::string>& skip) {
  Reader reader{name, base_dir, {}, skip};
  SweepSpec spec = reader.read(node);
  validate(spec);  // what is left: the run count
  return spec;
}

SweepSpec load_sweep_spec(const fs::path& file) {
  const std::optional<std::string> text = read_yaml_file(file);
  if (!text) throw std::runtime_error(file.string() + ": cannot open sweep spec");
  return parse_sweep_spec(*text, file.string(),
                          file.parent_path().empty() ? "." : file.parent_path());
}

std::string to_yaml(const SweepSpec& spec) {
  YAML::Emitter out;
  const auto text = [&](const std::string& s) { out << YAML::DoubleQuoted << s; };
  out << YAML::BeginMap;
  out << YAML::Key << "config" << YAML::Value;
  text(spec.config.string());
  out << YAML::Key << "controllers" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const std::string& c : spec.controllers) text(c);
  out << YAML::EndSeq;
  out << YAML::Key << "grid" << YAML::Value << YAML::BeginMap;
  for (const GridAxis& axis : spec.grid) {
    out << YAML::Key << axis.key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const std::string& v : axis.values) {
      double x = 0;
      // Numbers are already in shortest form, which YAML reads back as the same plain text.
      if (parse_number(v, x) == Number::ok && format_number(x) == v) {
        out << v;
      } else {
        text(v);
      }
    }
    out << YAML::EndSeq;
  }
  out << YAML::EndMap;
  out << YAML::Key << "random" << YAML::Value << YAML::BeginMap;
  for (const RandomAxis& axis : spec.random) {
    out << YAML::Key << axis.key << YAML::Value;
    text(describe(axis));
  }
  out << YAML::EndMap;
  out << YAML::Key << "samples" << YAML::Value << std::to_string(spec.samples);
  out << YAML::Key << "seed" << YAML::Value << std::to_string(spec.seed);
  out << YAML::Key << "set" << YAML::Value << YAML::BeginSeq;
  for (const std::string& s : spec.set) text(s);
  out << YAML::EndSeq;
  out << YAML::Key << "keep" << YAML::Value << spec.keep;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::size_t run_count(const SweepSpec& spec) {
  const std::size_t controllers = std::max<std::size_t>(1, spec.controllers.size());
  const std::size_t points = grid_points(spec);
  const bool too_many = points > kMaxRuns || spec.samples > kMaxRuns ||
                        (points > 0 && spec.samples > kMaxRuns / points) ||
                        controllers > kMaxRuns / std::max<std::size_t>(1, points * spec.samples);
  if (too_many)
    throw std::invalid_argument("the sweep has more than " + std::to_string(kMaxRuns) +
                                " runs; split it or narrow the grid");
  return controllers * points * spec.samples;
}

std::vector<SweepPoint> expand(const SweepSpec& spec) {
  const std::size_t points = grid_points(spec);
  std::vector<SweepPoint> out;
  out.reserve(run_count(spec));
  std::vector<std::string> controllers = spec.controllers;
  if (controllers.empty()) controllers.emplace_back();
  for (const std::string& controller : controllers) {
    for (std::size_t g = 0; g < points; ++g) {
      for (std::size_t s = 0; s < spec.samples; ++s) {
        SweepPoint p;
        p.index = out.size();
        p.controller = controller;
        p.grid_point = g;
        p.sample = s;
        p.seed = sample_seed(spec.seed, s);
        // Mixed radix with the last axis fastest, so the first axis varies slowest.
        std::vector<std::size_t> digit(spec.grid.size());
        std::size_t rest = g;
        for (std::size_t a = spec.grid.size(); a-- > 0;) {
          digit[a] = rest % spec.grid[a].values.size();
          rest /= spec.grid[a].values.size();
        }
        for (std::size_t a = 0; a < spec.grid.size(); ++a)
          p.values.emplace_back(spec.grid[a].key, spec.grid[a].values[digit[a]]);
        for (const RandomAxis& axis : spec.random)
          p.values.emplace_back(axis.key, format_number(draw(axis, p.seed)));
        out.push_back(std::move(p));
      }
    }
  }
  return out;
}

std::vector<std::string> overrides(const SweepSpec& spec, const SweepPoint& point) {
  std::vector<std::string> out = spec.set;
  if (!point.controller.empty()) out.push_back("controller.name=" + point.controller);
  for (const auto& [key, value] : point.values) out.push_back(key + "=" + value);
  return out;
}

}  // namespace tracklab::session
