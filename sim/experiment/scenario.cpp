#include "sim/experiment/scenario.hpp"

#include "sim/core/data_path.hpp"
#include "sim/core/edit_distance.hpp"
#include "sim/core/format.hpp"
#include "sim/core/yaml_keys.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace tracklab {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kCsvPrefix = "csv:";
constexpr const char* kDefaultUrdf = "robots/pioneer3dx/pioneer3dx.urdf";
constexpr const char* kDefaultProfile = "robots/pioneer3dx/profile.yaml";

constexpr auto kSections = std::to_array<std::string_view>(
    {"robot", "robot.payload", "robot.motor", "robot.firmware", "robot.models",
     "robot.models.linear", "robot.models.angular", "robot.physics", "world", "trajectory",
     "controller", "initial_offset", "model", "limits"});
// The profile's sections a robot.<section>.<key> override may name.
constexpr auto kProfileSections = std::to_array<std::string_view>(
    {"robot.motor.", "robot.firmware.", "robot.models.", "robot.physics."});

// One scalar of the scenario, flattened to its dotted key path.
struct Entry {
  std::string key, value, origin;
  bool from_set = false;
};

struct Context {
  fs::path scenario_dir;  // empty without a file
  fs::path repo_root;
};

[[noreturn]] void fail(const std::string& origin, const std::string& key, const std::string& what) {
  throw std::runtime_error(origin + ": " + key + ": " + what);
}
[[noreturn]] void fail(const Entry& e, const std::string& what) {
  fail(e.origin, e.key, what);
}

bool contains(auto const& list, std::string_view s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

void flatten(const YAML::Node& node, const std::string& prefix, const std::string& file,
             const YAML::Mark& mark, std::vector<Entry>& out) {
  std::string origin = file + ":" + std::to_string(mark.line + 1);
  if (node.IsMap()) {
    for (const auto& kv : node) {
      std::string where = file + ":" + std::to_string(kv.first.Mark().line + 1);
      if (!kv.first.IsScalar())
        fail(where, prefix.empty() ? "(top level)" : prefix, "key must be a plain name");
      const std::string& name = kv.first.Scalar();
      std::string path = prefix.empty() ? name : prefix + "." + name;
      if (name.empty() || name.find('.') != std::string::npos)
        fail(where, path, "key must be a non-empty name without '.'");
      flatten(kv.second, path, file, kv.first.Mark(), out);
    }
  } else if (node.IsScalar()) {
    for (const Entry& e : out)
      if (e.key == prefix) fail(origin, prefix, "duplicate key (first at " + e.origin + ")");
    out.push_back({prefix, node.Scalar(), origin, false});
  } else if (node.IsSequence() && prefix == "world.obstacles") {
    // The one list of a scenario: its items become world.obstacles.0, .1, ... (as --set names
    // them), each a map of the obstacle's fields.
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string item = prefix + "." + std::to_string(i);
      if (!node[i].IsMap())
        fail(file + ":" + std::to_string(node[i].Mark().line + 1), item,
             "expected a map {shape: box|cylinder, x, y, ...}");
      flatten(node[i], item, file, node[i].Mark(), out);
    }
  } else if (node.IsSequence()) {
    fail(origin, prefix, "expected a value or a map, got a list");
  } else {
    fail(origin, prefix, "expected a value, got nothing (null)");
  }
}

std::vector<Entry> read_file(const fs::path& file) {
  const std::optional<std::string> text = read_yaml_file(file);
  if (!text) throw std::runtime_error(file.string() + ": cannot open scenario file");
  YAML::Node root;
  try {
    root = load_yaml(*text, file.string());
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file.string() + ":" + std::to_string(e.mark.line + 1) +
                             ": YAML syntax error: " + e.msg);
  }
  std::vector<Entry> entries;
  if (root.IsNull()) return entries;  // an empty file: defaults only
  if (!root.IsMap())
    throw std::runtime_error(file.string() + ":" + std::to_string(root.Mark().line + 1) +
                             ": expected a map of keys at the top level");
  flatten(root, "", file.string(), root.Mark(), entries);
  return entries;
}

void apply_override(const std::string& text, std::vector<Entry>& entries) {
  std::string origin = "--set " + text;
  std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::runtime_error(origin + ": expected KEY=VALUE, e.g. controller.k_x=0.5");
  std::string key = text.substr(0, eq), value = text.substr(eq + 1);
  if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos)
    fail(origin, key, "malformed key path");
  if (value.empty()) fail(origin, key, "expected a value after '='");
  for (Entry& e : entries)
    if (e.key == key) {
      e = {key, value, origin, true};
      return;
    }
  entries.push_back({key, value, origin, true});
}

double parse_number(const Entry& e) {
  std::string_view s = e.value;
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size())
    fail(e, "expected a number, got '" + e.value + "'");
  if (!std::isfinite(v)) fail(e, "expected a finite number, got '" + e.value + "'");
  return v;
}

bool parse_bool(const Entry& e) {
  if (e.value == "true") return true;
  if (e.value == "false") return false;
  fail(e, "expected true or false, got '" + e.value + "'");
}

double parse_positive(const Entry& e) {
  double v = parse_number(e);
  if (!(v > 0)) fail(e, "expected a number > 0, got '" + e.value + "'");
  return v;
}

// A number within the plausible range of its key: a value past it (a payload of 1e308 kg, a run
// of 1e308 s) is a typo or a probe, refused before any robot moves rather than found when the
// physics or the log gives out.
double parse_within(const Entry& e, double lo, double hi, const char* unit, bool open_low = false) {
  const double v = parse_number(e);
  if (v < lo || v > hi || (open_low && v == lo))
    fail(e, std::string("expected a number ") + (open_low ? "> " : ">= ") + format_number(lo) +
                unit + " and <= " + format_number(hi) + unit + " (a plausible value), got '" +
                e.value + "'");
  return v;
}

bool looks_non_finite(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) s.erase(0, 1);
  return s == "nan" || s == ".nan" || s == "inf" || s == ".inf" || s == "infinity";
}

// With project_folder, a relative path is also looked for in the shipped data (robots/, worlds/);
// a user's own file (a csv: trajectory) is not, so a same-named shipped file is never taken for
// a missing one of the user's.
fs::path resolve_path(const std::string& value, const std::string& key, const std::string& origin,
                      bool from_set, const Context& ctx, bool project_folder = true) {
  fs::path p = value;
  std::vector<fs::path> candidates;
  if (p.is_absolute()) {
    candidates.push_back(p);
  } else {
    if (from_set) candidates.push_back(fs::current_path() / p);
    if (!ctx.scenario_dir.empty()) candidates.push_back(ctx.scenario_dir / p);
    if (project_folder || candidates.empty()) candidates.push_back(ctx.repo_root / p);
  }
  std::string looked;
  for (const fs::path& c : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(c, ec)) return fs::absolute(c).lexically_normal();
    looked += (looked.empty() ? "" : ", ") + fs::absolute(c).lexically_normal().string();
  }
  fail(origin, key, "file not found: '" + value + "' (looked for " + looked + ")");
}

// One scalar key of the scenario: its dotted path, how a value is read into the Scenario and
// written back, and when it is written. The one list that loading, to_yaml, equality, the robot
// variation check and the unknown-key messages all read; the keys that are lists or open-ended
// (world.obstacles, robot.<section>.<key>, controller.<param>, trajectory.<param>) are handled
// beside it.
struct Key {
  std::string_view path;
  void (*read)(Scenario&, const Entry&, const Context&);  // null: read before the others
  std::string (*write)(const Scenario&);
  bool (*shown)(const Scenario&) = nullptr;  // null: always written
  bool variation = false;                    // a robot.* key that changes the robot itself
};

#define TRACKLAB_READ(...) \
  [](Scenario& s, const Entry& e, [[maybe_unused]] const Context& ctx) { __VA_ARGS__; }
#define TRACKLAB_WRITE(...) [](const Scenario& s) -> std::string { return __VA_ARGS__; }
#define TRACKLAB_NUMBER(member) TRACKLAB_WRITE(format_number(s.member))
#define TRACKLAB_FLAG(member) TRACKLAB_WRITE(s.member ? "true" : "false")

bool has_map(const Scenario& s) {
  return !s.world.map.empty();
}
// The model plant's switches are written where they matter: on its runs, or wherever one was set.
bool model_shown(const Scenario& s) {
  return s.backend == "model" || !(s.model == ModelOptions{});
}
// A cap that is not set is no cap: nothing to write.
#define TRACKLAB_CAP(key, member)                                                           \
  Key {                                                                                     \
    "limits." key, TRACKLAB_READ(s.limits.member = parse_positive(e)),                      \
        TRACKLAB_NUMBER(limits.member),                                                     \
        [](const Scenario& s) { return static_cast<bool>(std::isfinite(s.limits.member)); } \
  }

const std::vector<Key>& scenario_keys() {
  static const std::vector<Key> keys = {
      {"robot.urdf",
       TRACKLAB_READ(s.robot.urdf = resolve_path(e.value, e.key, e.origin, e.from_set, ctx)),
       TRACKLAB_WRITE(s.robot.urdf.string())},
      {"robot.profile",
       TRACKLAB_READ(s.robot.profile = resolve_path(e.value, e.key, e.origin, e.from_set, ctx)),
       TRACKLAB_WRITE(s.robot.profile.string())},
      {"robot.mass_scale", TRACKLAB_READ(s.robot.mass_scale = parse_within(e, 0, 100, "", true)),
       TRACKLAB_NUMBER(robot.mass_scale), nullptr, true},
      {"robot.inertia_scale",
       TRACKLAB_READ(s.robot.inertia_scale = parse_within(e, 0, 100, "", true)),
       TRACKLAB_NUMBER(robot.inertia_scale), nullptr, true},
      {"robot.wheel_radius_scale",
       TRACKLAB_READ(s.robot.wheel_radius_scale = parse_within(e, 0, 100, "", true)),
       TRACKLAB_NUMBER(robot.wheel_radius_scale), nullptr, true},
      {"robot.payload.mass", TRACKLAB_READ(s.robot.payload.mass = parse_within(e, 0, 1000, " kg")),
       TRACKLAB_NUMBER(robot.payload.mass), nullptr, true},
      {"robot.payload.x", TRACKLAB_READ(s.robot.payload.x = parse_within(e, -10, 10, " m")),
       TRACKLAB_NUMBER(robot.payload.x), nullptr, true},
      {"robot.payload.y", TRACKLAB_READ(s.robot.payload.y = parse_within(e, -10, 10, " m")),
       TRACKLAB_NUMBER(robot.payload.y), nullptr, true},
      {"robot.payload.z", TRACKLAB_READ(s.robot.payload.z = parse_within(e, -10, 10, " m")),
       TRACKLAB_NUMBER(robot.payload.z), nullptr, true},
      {"world.floor_friction", TRACKLAB_READ(s.world.floor_friction = parse_within(e, 0, 100, "")),
       TRACKLAB_NUMBER(world.floor_friction)},
      {"world.map",
       TRACKLAB_READ(s.world.map = resolve_path(e.value, e.key, e.origin, e.from_set, ctx)),
       TRACKLAB_WRITE(s.world.map.string()), has_map},
      {"world.map_wall_height",
       TRACKLAB_READ(s.world.map_options.wall_height = s.world.map_options.post_height =
                         parse_positive(e)),
       TRACKLAB_NUMBER(world.map_options.wall_height), has_map},
      {"world.map_post_size", TRACKLAB_READ(s.world.map_options.post_size = parse_positive(e)),
       TRACKLAB_NUMBER(world.map_options.post_size), has_map},
      {"trajectory.name", nullptr, TRACKLAB_WRITE(s.trajectory.name)},
      {"controller.name",
       TRACKLAB_READ(if (e.value.empty())
                         fail(e, "expected a controller name or a path to a plugin");
                     // A path names a plugin file; anything else a built-in or installed plugin.
                     s.controller.name =
                         e.value.find('/') != std::string::npos || e.value.ends_with(".so")
                             ? resolve_path(e.value, e.key, e.origin, e.from_set, ctx).string()
                             : e.value),
       TRACKLAB_WRITE(s.controller.name)},
      {"controller.horizon",
       TRACKLAB_READ(const double h = parse_number(e); if (h < 1 || h > 1000 || h != std::floor(h))
                         fail(e, "expected a whole number from 1 to 1000, got '" + e.value + "'");
                     s.controller.horizon = static_cast<std::size_t>(h)),
       TRACKLAB_WRITE(std::to_string(s.controller.horizon))},
      {"T", TRACKLAB_READ(s.T = parse_within(e, 0, 60, " s", true)), TRACKLAB_NUMBER(T)},
      {"duration", TRACKLAB_READ(s.duration = parse_within(e, 0, 1e6, " s", true)),
       TRACKLAB_NUMBER(duration)},
      {"pose_source",
       TRACKLAB_READ(if (e.value == "odometry") s.pose_source = PoseSource::odometry;
                     else if (e.value == "truth") s.pose_source = PoseSource::truth;
                     else fail(e, "expected odometry or truth, got '" + e.value + "'")),
       TRACKLAB_WRITE(to_string(s.pose_source))},
      {"initial_offset.x", TRACKLAB_READ(s.initial_offset.x = parse_within(e, -1e4, 1e4, " m")),
       TRACKLAB_NUMBER(initial_offset.x)},
      {"initial_offset.y", TRACKLAB_READ(s.initial_offset.y = parse_within(e, -1e4, 1e4, " m")),
       TRACKLAB_NUMBER(initial_offset.y)},
      {"initial_offset.theta",
       TRACKLAB_READ(s.initial_offset.theta = parse_within(e, -100, 100, " rad")),
       TRACKLAB_NUMBER(initial_offset.theta)},
      {"backend",
       TRACKLAB_READ(if (e.value.empty()) fail(e, "expected a backend name such as sim");
                     s.backend = e.value),
       TRACKLAB_WRITE(s.backend)},
      {"model.accel_limits", TRACKLAB_READ(s.model.accel_limits = parse_bool(e)),
       TRACKLAB_FLAG(model.accel_limits), model_shown},
      {"model.report", TRACKLAB_READ(s.model.report = parse_bool(e)), TRACKLAB_FLAG(model.report),
       model_shown},
      {"model.quantise", TRACKLAB_READ(s.model.quantise = parse_bool(e)),
       TRACKLAB_FLAG(model.quantise), model_shown},
      {"model.odometry_noise",
       TRACKLAB_READ(s.model.odometry_noise = parse_number(e); if (s.model.odometry_noise < 0)
                         fail(e, "expected a number >= 0, got '" + e.value + "'")),
       TRACKLAB_NUMBER(model.odometry_noise), model_shown},
      {"model.seed",
       TRACKLAB_READ(const double seed = parse_number(e);
                     if (seed < 0 || seed != std::floor(seed) || seed > 9007199254740992.0)
                         fail(e, "expected a whole number >= 0, got '" + e.value + "'");
                     s.model.seed = static_cast<std::uint64_t>(seed)),
       TRACKLAB_WRITE(std::to_string(s.model.seed)), model_shown},
      {"model.step", TRACKLAB_READ(s.model.step = parse_positive(e)), TRACKLAB_NUMBER(model.step),
       model_shown},
      TRACKLAB_CAP("max_v", v_max),
      TRACKLAB_CAP("max_w", w_max),
      TRACKLAB_CAP("max_accel", accel),
      TRACKLAB_CAP("max_alpha", alpha),
  };
  return keys;
}

#undef TRACKLAB_CAP
#undef TRACKLAB_FLAG
#undef TRACKLAB_NUMBER
#undef TRACKLAB_WRITE
#undef TRACKLAB_READ

const Key* find_key(std::string_view path) {
  for (const Key& k : scenario_keys())
    if (k.path == path) return &k;
  return nullptr;
}

// " (did you mean X?)" for the nearest known key within a third of its length, else "".
std::string nearest(std::string_view key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_d = key.size() / 3 + 1;
  for (const std::string& k : known)
    if (std::size_t d = edit_distance(key, k); d == 0)
      return "";  // a known key: nothing to suggest
    else if (d < best_d)
      best_d = d, best = k;
  return best.empty() ? "" : " (did you mean " + best + "?)";
}

// Every robot.* key a scenario may hold, for suggestions.
std::vector<std::string> robot_keys() {
  std::vector<std::string> out;
  for (const Key& k : scenario_keys())
    if (k.path.starts_with("robot.")) out.emplace_back(k.path);
  for (const std::string& k : profile_number_keys()) out.push_back("robot." + k);
  return out;
}

fs::path default_repo_root() {
  return data_root();
}

}  // namespace

std::string Scenario::origin(const std::string& key) const {
  auto it = origins.find(key);
  return it == origins.end() ? "default" : it->second;
}

bool operator==(const Scenario& a, const Scenario& b) {
  // Every table key written as to_yaml writes it: numbers in shortest round-trip form, so equal
  // text is an equal value.
  for (const Key& k : scenario_keys())
    if (k.write(a) != k.write(b)) return false;
  return a.robot.profile_overrides == b.robot.profile_overrides &&
         a.world.obstacles == b.world.obstacles && a.trajectory.params == b.trajectory.params &&
         a.controller.params == b.controller.params;
}

std::vector<Obstacle> world_obstacles(const Scenario& s) {
  std::vector<Obstacle> all = s.world.obstacles;
  if (!s.world.map.empty()) {
    auto walls = load_aria_map(s.world.map, s.world.map_options);
    all.insert(all.end(), walls.begin(), walls.end());
  }
  return all;
}

RobotProfile load_robot_profile(const Scenario& s) {
  RobotProfile profile = load_profile(s.robot.profile);
  profile.urdf = s.robot.urdf;  // the scenario may swap the body and keep the drive train
  for (const auto& [path, value] : s.robot.profile_overrides) {
    try {
      set_profile_number(profile, path, value);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(s.origin("robot." + path) + ": robot." + e.what());
    }
  }
  validate(profile.firmware, s.robot.profile.string() + " with the scenario's robot overrides");
  return profile;
}

std::vector<std::string> robot_variation_keys(const Scenario& s) {
  std::vector<std::string> keys;
  for (const auto& [path, value] : s.robot.profile_overrides) keys.push_back("robot." + path);
  static const Scenario nominal;
  for (const Key& k : scenario_keys())
    if (k.variation && k.write(s) != k.write(nominal)) keys.emplace_back(k.path);
  std::sort(keys.begin(), keys.end());
  return keys;
}

std::vector<std::string> scenario_key_paths() {
  std::vector<std::string> out;
  for (const Key& k : scenario_keys()) out.emplace_back(k.path);
  return out;
}

const char* to_string(PoseSource source) {
  return source == PoseSource::truth ? "truth" : "odometry";
}

Scenario load_scenario(const fs::path& file, const std::vector<std::string>& overrides,
                       const ScenarioOptions& options) {
  Context ctx;
  ctx.repo_root = options.repo_root.empty() ? default_repo_root() : options.repo_root;
  std::vector<Entry> entries;
  if (!file.empty()) {
    entries = read_file(file);
    ctx.scenario_dir = fs::absolute(file).parent_path();
  }
  for (const std::string& o : overrides) apply_override(o, entries);

  Scenario s;
  auto find = [&](std::string_view key) -> const Entry* {
    for (const Entry& e : entries)
      if (e.key == key) return &e;
    return nullptr;
  };

  // The trajectory's name decides which trajectory.<param> keys exist.
  const Entry* traj_entry = find("trajectory.name");
  std::string traj_origin = traj_entry ? traj_entry->origin : "default";
  if (traj_entry) {
    const std::string& name = traj_entry->value;
    if (name.starts_with(kCsvPrefix)) {
      fs::path csv = resolve_path(name.substr(kCsvPrefix.size()), "trajectory.name",
                                  traj_entry->origin, traj_entry->from_set, ctx, false);
      s.trajectory.name = std::string(kCsvPrefix) + csv.string();
    } else {
      s.trajectory.name = name;
    }
  }
  try {
    s.trajectory.params = trajectory_defaults(s.trajectory.name);
  } catch (const std::runtime_error& e) {
    fail(traj_origin, "trajectory.name", e.what());
  }

  bool have_duration = false;
  std::map<int, std::map<std::string, const Entry*>> obstacle_entries;  // index -> field -> entry
  std::vector<const Entry*> profile_entries;  // robot.<section>.<key>, checked once all are read
  const Entry *urdf_entry = nullptr, *profile_entry = nullptr;
  for (const Entry& e : entries) {
    s.origins[e.key] = e.origin;
    const std::string& k = e.key;
    if (k == "trajectory.name") continue;        // read first: it decides the trajectory's keys
    if (k.starts_with("provenance.")) continue;  // what made a run.yaml: recorded, not a setting
    if (const Key* key = find_key(k)) {
      key->read(s, e, ctx);
      if (k == "robot.urdf") urdf_entry = &e;
      if (k == "robot.profile") profile_entry = &e;
      if (k == "duration") have_duration = true;
    } else if (std::any_of(kProfileSections.begin(), kProfileSections.end(),
                           [&](std::string_view p) { return k.starts_with(p); })) {
      s.robot.profile_overrides[k.substr(std::string_view("robot.").size())] = parse_number(e);
      profile_entries.push_back(&e);
    } else if (k.starts_with("robot.profile.")) {
      fail(e,
           "robot.profile is the profile file; set a profile key as robot.SECTION.KEY (e.g. "
           "robot." +
               k.substr(std::string_view("robot.profile.").size()) + ")");
    } else if (k == "world.obstacles") {
      fail(e,
           "expected a list of obstacles, e.g. [{shape: box, x: 2, y: 0, length: 0.5, "
           "width: 0.5, height: 0.5}]");
    } else if (k.starts_with("world.obstacles.")) {
      const std::string rest = k.substr(std::string_view("world.obstacles.").size());
      const std::size_t dot = rest.find('.');
      const std::string index = rest.substr(0, dot);
      // N as written by the list's numbering: no leading zeros (07 is not a second name of 7).
      if (dot == std::string::npos || index.empty() || index.size() > 4 ||
          (index.size() > 1 && index[0] == '0') ||
          !std::all_of(index.begin(), index.end(), [](unsigned char c) { return std::isdigit(c); }))
        fail(e, "expected world.obstacles.N.FIELD (N from 0, no leading zeros)");
      const std::string field = rest.substr(dot + 1);
      constexpr auto kFields = std::to_array<std::string_view>(
          {"shape", "x", "y", "yaw", "length", "width", "radius", "height"});
      if (!contains(kFields, field))
        fail(e,
             "unknown obstacle field (expected shape, x, y, yaw, length, width, radius, "
             "height)");
      obstacle_entries[std::stoi(index)][field] = &e;
    } else if (k.starts_with("controller.")) {
      std::string param = k.substr(std::string_view("controller.").size());
      if (param.find('.') != std::string::npos)
        fail(e, "controller parameters are flat: expected controller.NAME");
      if (looks_non_finite(e.value)) fail(e, "NaN and infinity are not allowed");
      s.controller.params[param] = e.value;
    } else if (k.starts_with("trajectory.")) {
      std::string param = k.substr(std::string_view("trajectory.").size());
      if (!s.trajectory.params.contains(param)) {
        std::string expected;
        for (const auto& [name, value] : s.trajectory.params)
          expected += (expected.empty() ? "" : ", ") + name;
        fail(e, "unknown parameter of trajectory '" + s.trajectory.name + "'" +
                    (expected.empty() ? " (it takes none)" : " (expected " + expected + ")"));
      }
      s.trajectory.params[param] = parse_within(e, 0, 1e4, " (m, m/s or s)", true);
    } else if (contains(kSections, k)) {
      fail(e, "expected a map of keys, got the value '" + e.value + "'");
    } else {
      for (const Key& leaf : scenario_keys())
        if (k.starts_with(std::string(leaf.path) + "."))
          fail(e.origin, std::string(leaf.path), "expected a value, got a map");
      if (k.starts_with("robot."))
        fail(e, "unknown key" + nearest(k, robot_keys()) +
                    " (robot keys: robot.urdf, robot.profile, robot.mass_scale, "
                    "robot.inertia_scale, robot.wheel_radius_scale, robot.payload.{mass,x,y,z}, "
                    "robot.motor.<key>, robot.firmware.<key>, robot.models.{linear,angular}.<key>, "
                    "robot.physics.<key>)");
      std::string known;
      for (const Key& leaf : scenario_keys())
        known += std::string(known.empty() ? "" : ", ") += leaf.path;
      fail(e, "unknown key (expected one of " + known +
                  ", robot.{motor,firmware,models}.<key>, controller.<param>, trajectory.<param>)");
    }
  }

  // Obstacles: numbered from 0 without gaps, each complete for its shape.
  for (const auto& [index, fields] : obstacle_entries) {
    const Entry& any = *fields.begin()->second;
    const std::string item = "world.obstacles." + std::to_string(index);
    if (index != static_cast<int>(s.world.obstacles.size()))
      fail(any.origin, item,
           "obstacles are numbered from 0 without gaps; expected world.obstacles." +
               std::to_string(s.world.obstacles.size()));
    Obstacle o;
    o.height = 0;  // required
    auto it = fields.find("shape");
    if (it == fields.end()) fail(any.origin, item, "expected a shape: box or cylinder");
    if (it->second->value == "box")
      o.shape = Obstacle::Shape::Box;
    else if (it->second->value == "cylinder")
      o.shape = Obstacle::Shape::Cylinder;
    else
      fail(*it->second, "expected box or cylinder, got '" + it->second->value + "'");
    for (const auto& [field, e] : fields) {
      if (field == "shape") continue;
      const bool box_only = field == "length" || field == "width" || field == "yaw";
      if (box_only && o.shape != Obstacle::Shape::Box) fail(*e, "a cylinder has no " + field);
      if (field == "radius" && o.shape != Obstacle::Shape::Cylinder)
        fail(*e, "a box has no radius (it has length and width)");
      double v = parse_number(*e);
      if (field == "x") o.x = v;
      if (field == "y") o.y = v;
      if (field == "yaw") o.yaw = v;
      if (field == "length") o.length = v;
      if (field == "width") o.width = v;
      if (field == "radius") o.radius = v;
      if (field == "height") o.height = v;
    }
    try {
      validate(o, item);
    } catch (const std::invalid_argument& error) {
      throw std::runtime_error(any.origin + ": " + error.what());
    }
    s.world.obstacles.push_back(o);
  }
  // The map is read now, so a bad one is refused before anything runs.
  if (!s.world.map.empty()) (void)load_aria_map(s.world.map, s.world.map_options);

  // Another robot's profile brings its own URDF: a --set robot.profile (or a profile without a
  // robot.urdf beside it) takes the profile's urdf unless robot.urdf is given as late.
  if (profile_entry && !(urdf_entry && (urdf_entry->from_set || !profile_entry->from_set))) {
    try {
      s.robot.urdf = load_profile(s.robot.profile).urdf;
    } catch (const std::runtime_error& e) {
      fail(profile_entry->origin, "robot.profile", e.what());
    }
  }
  if (s.robot.urdf.empty())
    s.robot.urdf = resolve_path(kDefaultUrdf, "robot.urdf", "default", false, ctx);
  if (s.robot.profile.empty())
    s.robot.profile = resolve_path(kDefaultProfile, "robot.profile", "default", false, ctx);

  // Profile overrides: each checked as the profile file's own value would be, then the whole
  // profile's consistency (e.g. stall_duty <= max_duty) once all of them are in.
  if (!profile_entries.empty()) {
    RobotProfile profile = load_profile(s.robot.profile);
    for (const Entry* e : profile_entries) {
      const std::string path = e->key.substr(std::string_view("robot.").size());
      try {
        set_profile_number(profile, path, s.robot.profile_overrides.at(path));
      } catch (const std::invalid_argument& error) {
        std::string what = error.what();
        if (what.starts_with(path + ": ")) what.erase(0, path.size() + 2);
        fail(*e, what + nearest(e->key, robot_keys()));
      }
    }
    try {
      validate(profile.firmware, "");
    } catch (const std::runtime_error& error) {
      // "": firmware.KEY: what": blame the override of KEY if there is one, else the first.
      std::string what = error.what();
      if (what.starts_with(": ")) what.erase(0, 2);
      const Entry* blame = profile_entries.front();
      for (const Entry* e : profile_entries)
        if (what.starts_with(e->key.substr(std::string_view("robot.").size()) + ":")) blame = e;
      fail(blame->origin, blame->key,
           "with the overrides applied to " + s.robot.profile.string() + ": robot." + what);
    }
  }

  std::unique_ptr<Trajectory> trajectory;
  try {
    TrajectoryParams given = s.trajectory.params;
    trajectory = make_trajectory(s.trajectory.name, given);
  } catch (const std::runtime_error& e) {
    fail(traj_origin, "trajectory.name", e.what());
  }
  if (!have_duration) {
    s.duration = trajectory->duration();
    if (!(s.duration > 0))
      fail(traj_origin, "duration",
           "the trajectory's natural duration is 0 (a one-row CSV?): set duration");
  }
  return s;
}

std::string to_yaml(const Scenario& s) {
  // Built as a node tree in the table's order (yaml-cpp keeps a map's insertion order).
  YAML::Node root(YAML::NodeType::Map);
  auto section = [&](const std::vector<std::string>& parts) {
    YAML::Node node = root;
    for (const std::string& part : parts) {
      YAML::Node child = node[part];
      if (!child.IsMap()) child = YAML::Node(YAML::NodeType::Map);
      node.reset(child);
    }
    return node;
  };
  auto put = [&](std::string_view path, const std::string& value) {
    std::vector<std::string> parts = split(std::string(path), '.');
    const std::string leaf = parts.back();
    parts.pop_back();
    section(parts)[leaf] = value;
  };
  for (const Key& k : scenario_keys()) {
    if (k.shown && !k.shown(s)) continue;
    put(k.path, k.write(s));
  }
  // The open-ended keys go last in the sections the table opened (a map keeps its insertion
  // order): profile overrides nested as they are spelt (motor:, firmware:, models: linear:).
  for (const auto& [path, value] : s.robot.profile_overrides)
    put("robot." + path, format_number(value));
  if (!s.world.obstacles.empty()) {
    YAML::Node list(YAML::NodeType::Sequence);
    for (const Obstacle& o : s.world.obstacles) {
      const bool box = o.shape == Obstacle::Shape::Box;
      YAML::Node item(YAML::NodeType::Map);
      item.SetStyle(YAML::EmitterStyle::Flow);
      item["shape"] = box ? "box" : "cylinder";
      item["x"] = format_number(o.x);
      item["y"] = format_number(o.y);
      if (box) {
        item["yaw"] = format_number(o.yaw);
        item["length"] = format_number(o.length);
        item["width"] = format_number(o.width);
      } else {
        item["radius"] = format_number(o.radius);
      }
      item["height"] = format_number(o.height);
      list.push_back(item);
    }
    section({"world"})["obstacles"] = list;
  }
  for (const auto& [name, value] : s.trajectory.params)
    section({"trajectory"})[name] = format_number(value);
  for (const auto& [name, value] : s.controller.params) section({"controller"})[name] = value;
  YAML::Emitter out;
  out << YAML::Comment("tracklab scenario, fully resolved: load it with --config to replay");
  out << root;
  if (!out.good()) throw std::runtime_error("scenario: cannot write YAML: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

}  // namespace tracklab
