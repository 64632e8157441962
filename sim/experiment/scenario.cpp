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

constexpr auto kLeaves = std::to_array<std::string_view>({"robot.urdf",
                                                          "robot.profile",
                                                          "robot.mass_scale",
                                                          "robot.inertia_scale",
                                                          "robot.wheel_radius_scale",
                                                          "robot.payload.mass",
                                                          "robot.payload.x",
                                                          "robot.payload.y",
                                                          "robot.payload.z",
                                                          "world.floor_friction",
                                                          "world.map",
                                                          "world.map_wall_height",
                                                          "world.map_post_size",
                                                          "trajectory.name",
                                                          "controller.name",
                                                          "controller.horizon",
                                                          "T",
                                                          "duration",
                                                          "pose_source",
                                                          "initial_offset.x",
                                                          "initial_offset.y",
                                                          "initial_offset.theta",
                                                          "backend",
                                                          "model.accel_limits",
                                                          "model.report",
                                                          "model.quantise",
                                                          "model.odometry_noise",
                                                          "model.seed",
                                                          "model.step",
                                                          "limits.max_v",
                                                          "limits.max_w",
                                                          "limits.max_accel",
                                                          "limits.max_alpha"});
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

// " (did you mean X?)" for the nearest known key within a third of its length, else "".
std::string nearest(std::string_view key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_d = key.size() / 3 + 1;
  for (const std::string& k : known)
    if (std::size_t d = edit_distance(key, k); d < best_d) best_d = d, best = k;
  return best.empty() ? "" : " (did you mean " + best + "?)";
}

// Every robot.* key a scenario may hold, for suggestions.
std::vector<std::string> robot_keys() {
  std::vector<std::string> out;
  for (std::string_view leaf : kLeaves)
    if (leaf.starts_with("robot.")) out.emplace_back(leaf);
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
  auto same_pose = [](const Pose2& p, const Pose2& q) {
    return p.x == q.x && p.y == q.y && p.theta == q.theta;
  };
  const auto& ra = a.robot;
  const auto& rb = b.robot;
  const bool same_robot = ra.profile_overrides == rb.profile_overrides &&
                          ra.mass_scale == rb.mass_scale && ra.inertia_scale == rb.inertia_scale &&
                          ra.payload.mass == rb.payload.mass && ra.payload.x == rb.payload.x &&
                          ra.payload.y == rb.payload.y && ra.payload.z == rb.payload.z &&
                          ra.wheel_radius_scale == rb.wheel_radius_scale;
  return same_robot && a.robot.urdf == b.robot.urdf && a.robot.profile == b.robot.profile &&
         a.world.floor_friction == b.world.floor_friction &&
         a.world.obstacles == b.world.obstacles && a.world.map == b.world.map &&
         a.world.map_options.wall_height == b.world.map_options.wall_height &&
         a.world.map_options.post_size == b.world.map_options.post_size &&
         a.trajectory.name == b.trajectory.name && a.trajectory.params == b.trajectory.params &&
         a.controller.name == b.controller.name && a.controller.params == b.controller.params &&
         a.controller.horizon == b.controller.horizon && a.T == b.T && a.duration == b.duration &&
         a.pose_source == b.pose_source && same_pose(a.initial_offset, b.initial_offset) &&
         a.backend == b.backend && a.model == b.model && a.limits.v_max == b.limits.v_max &&
         a.limits.w_max == b.limits.w_max && a.limits.accel == b.limits.accel &&
         a.limits.alpha == b.limits.alpha;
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
  const Scenario::Robot& r = s.robot;
  for (const auto& [path, value] : r.profile_overrides) keys.push_back("robot." + path);
  if (r.mass_scale != 1) keys.push_back("robot.mass_scale");
  if (r.inertia_scale != 1) keys.push_back("robot.inertia_scale");
  if (r.wheel_radius_scale != 1) keys.push_back("robot.wheel_radius_scale");
  if (r.payload.mass != 0) keys.push_back("robot.payload.mass");
  if (r.payload.x != 0) keys.push_back("robot.payload.x");
  if (r.payload.y != 0) keys.push_back("robot.payload.y");
  if (r.payload.z != 0) keys.push_back("robot.payload.z");
  std::sort(keys.begin(), keys.end());
  return keys;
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
    if (k == "trajectory.name") continue;
    if (k.starts_with("provenance.")) continue;  // what made a run.yaml: recorded, not a setting
    if (k == "robot.urdf") {
      s.robot.urdf = resolve_path(e.value, k, e.origin, e.from_set, ctx);
      urdf_entry = &e;
    } else if (k == "robot.profile") {
      s.robot.profile = resolve_path(e.value, k, e.origin, e.from_set, ctx);
      profile_entry = &e;
    } else if (k == "robot.mass_scale") {
      s.robot.mass_scale = parse_within(e, 0, 100, "", true);
    } else if (k == "robot.inertia_scale") {
      s.robot.inertia_scale = parse_within(e, 0, 100, "", true);
    } else if (k == "robot.wheel_radius_scale") {
      s.robot.wheel_radius_scale = parse_within(e, 0, 100, "", true);
    } else if (k == "robot.payload.mass") {
      s.robot.payload.mass = parse_within(e, 0, 1000, " kg");
    } else if (k == "robot.payload.x") {
      s.robot.payload.x = parse_within(e, -10, 10, " m");
    } else if (k == "robot.payload.y") {
      s.robot.payload.y = parse_within(e, -10, 10, " m");
    } else if (k == "robot.payload.z") {
      s.robot.payload.z = parse_within(e, -10, 10, " m");
    } else if (std::any_of(kProfileSections.begin(), kProfileSections.end(),
                           [&](std::string_view p) { return k.starts_with(p); })) {
      s.robot.profile_overrides[k.substr(std::string_view("robot.").size())] = parse_number(e);
      profile_entries.push_back(&e);
    } else if (k.starts_with("robot.profile.")) {
      fail(e,
           "robot.profile is the profile file; set a profile key as robot.SECTION.KEY (e.g. "
           "robot." +
               k.substr(std::string_view("robot.profile.").size()) + ")");
    } else if (k == "world.floor_friction") {
      s.world.floor_friction = parse_within(e, 0, 100, "");
    } else if (k == "world.map") {
      s.world.map = resolve_path(e.value, k, e.origin, e.from_set, ctx);
    } else if (k == "world.map_wall_height") {
      s.world.map_options.wall_height = s.world.map_options.post_height = parse_positive(e);
    } else if (k == "world.map_post_size") {
      s.world.map_options.post_size = parse_positive(e);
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
    } else if (k == "controller.name") {
      if (e.value.empty()) fail(e, "expected a controller name or a path to a plugin");
      if (e.value.find('/') != std::string::npos || e.value.ends_with(".so"))
        s.controller.name = resolve_path(e.value, k, e.origin, e.from_set, ctx).string();
      else
        s.controller.name = e.value;
    } else if (k == "controller.horizon") {
      const double h = parse_number(e);
      if (h < 1 || h > 1000 || h != std::floor(h))
        fail(e, "expected a whole number from 1 to 1000, got '" + e.value + "'");
      s.controller.horizon = static_cast<std::size_t>(h);
    } else if (k == "T") {
      s.T = parse_within(e, 0, 60, " s", true);
    } else if (k == "duration") {
      s.duration = parse_within(e, 0, 1e6, " s", true);
      have_duration = true;
    } else if (k == "pose_source") {
      if (e.value == "odometry")
        s.pose_source = PoseSource::odometry;
      else if (e.value == "truth")
        s.pose_source = PoseSource::truth;
      else
        fail(e, "expected odometry or truth, got '" + e.value + "'");
    } else if (k == "initial_offset.x") {
      s.initial_offset.x = parse_within(e, -1e4, 1e4, " m");
    } else if (k == "initial_offset.y") {
      s.initial_offset.y = parse_within(e, -1e4, 1e4, " m");
    } else if (k == "initial_offset.theta") {
      s.initial_offset.theta = parse_within(e, -100, 100, " rad");
    } else if (k == "backend") {
      if (e.value.empty()) fail(e, "expected a backend name such as sim");
      s.backend = e.value;
    } else if (k == "model.accel_limits") {
      s.model.accel_limits = parse_bool(e);
    } else if (k == "model.report") {
      s.model.report = parse_bool(e);
    } else if (k == "model.quantise") {
      s.model.quantise = parse_bool(e);
    } else if (k == "model.odometry_noise") {
      s.model.odometry_noise = parse_number(e);
      if (s.model.odometry_noise < 0) fail(e, "expected a number >= 0, got '" + e.value + "'");
    } else if (k == "model.seed") {
      const double seed = parse_number(e);
      if (seed < 0 || seed != std::floor(seed) || seed > 9007199254740992.0)
        fail(e, "expected a whole number >= 0, got '" + e.value + "'");
      s.model.seed = static_cast<std::uint64_t>(seed);
    } else if (k == "model.step") {
      s.model.step = parse_positive(e);
    } else if (k == "limits.max_v") {
      s.limits.v_max = parse_positive(e);
    } else if (k == "limits.max_w") {
      s.limits.w_max = parse_positive(e);
    } else if (k == "limits.max_accel") {
      s.limits.accel = parse_positive(e);
    } else if (k == "limits.max_alpha") {
      s.limits.alpha = parse_positive(e);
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
      for (std::string_view leaf : kLeaves)
        if (k.starts_with(std::string(leaf) + "."))
          fail(e.origin, std::string(leaf), "expected a value, got a map");
      if (k.starts_with("robot."))
        fail(e, "unknown key" + nearest(k, robot_keys()) +
                    " (robot keys: robot.urdf, robot.profile, robot.mass_scale, "
                    "robot.inertia_scale, robot.wheel_radius_scale, robot.payload.{mass,x,y,z}, "
                    "robot.motor.<key>, robot.firmware.<key>, robot.models.{linear,angular}.<key>, "
                    "robot.physics.<key>)");
      std::string known;
      for (std::string_view leaf : kLeaves) known += std::string(known.empty() ? "" : ", ") += leaf;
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
  YAML::Emitter out;
  auto num = [](double x) { return format_number(x); };
  out << YAML::Comment("tracklab scenario, fully resolved: load it with --config to replay");
  out << YAML::BeginMap;
  out << YAML::Key << "robot" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "urdf" << YAML::Value << s.robot.urdf.string();
  out << YAML::Key << "profile" << YAML::Value << s.robot.profile.string();
  out << YAML::Key << "mass_scale" << YAML::Value << num(s.robot.mass_scale);
  out << YAML::Key << "inertia_scale" << YAML::Value << num(s.robot.inertia_scale);
  out << YAML::Key << "wheel_radius_scale" << YAML::Value << num(s.robot.wheel_radius_scale);
  out << YAML::Key << "payload" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "mass" << YAML::Value << num(s.robot.payload.mass);
  out << YAML::Key << "x" << YAML::Value << num(s.robot.payload.x);
  out << YAML::Key << "y" << YAML::Value << num(s.robot.payload.y);
  out << YAML::Key << "z" << YAML::Value << num(s.robot.payload.z);
  out << YAML::EndMap;
  // Profile overrides nested as they are spelt (motor:, firmware:, models: linear:); the map is
  // sorted, so keys sharing a section are adjacent.
  std::vector<std::string> open;  // the sections currently open
  for (const auto& [path, value] : s.robot.profile_overrides) {
    std::vector<std::string> parts = split(path, '.');
    const std::string leaf = parts.back();
    parts.pop_back();
    std::size_t common = 0;
    while (common < open.size() && common < parts.size() && open[common] == parts[common]) ++common;
    for (std::size_t i = open.size(); i > common; --i) out << YAML::EndMap;
    open.resize(common);
    for (std::size_t i = common; i < parts.size(); ++i) {
      out << YAML::Key << parts[i] << YAML::Value << YAML::BeginMap;
      open.push_back(parts[i]);
    }
    out << YAML::Key << leaf << YAML::Value << num(value);
  }
  for (std::size_t i = 0; i < open.size(); ++i) out << YAML::EndMap;
  out << YAML::EndMap;
  out << YAML::Key << "world" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "floor_friction" << YAML::Value << num(s.world.floor_friction);
  if (!s.world.map.empty()) {
    out << YAML::Key << "map" << YAML::Value << s.world.map.string();
    out << YAML::Key << "map_wall_height" << YAML::Value << num(s.world.map_options.wall_height);
    out << YAML::Key << "map_post_size" << YAML::Value << num(s.world.map_options.post_size);
  }
  if (!s.world.obstacles.empty()) {
    out << YAML::Key << "obstacles" << YAML::Value << YAML::BeginSeq;
    for (const Obstacle& o : s.world.obstacles) {
      const bool box = o.shape == Obstacle::Shape::Box;
      out << YAML::Flow << YAML::BeginMap;
      out << YAML::Key << "shape" << YAML::Value << (box ? "box" : "cylinder");
      out << YAML::Key << "x" << YAML::Value << num(o.x);
      out << YAML::Key << "y" << YAML::Value << num(o.y);
      if (box) {
        out << YAML::Key << "yaw" << YAML::Value << num(o.yaw);
        out << YAML::Key << "length" << YAML::Value << num(o.length);
        out << YAML::Key << "width" << YAML::Value << num(o.width);
      } else {
        out << YAML::Key << "radius" << YAML::Value << num(o.radius);
      }
      out << YAML::Key << "height" << YAML::Value << num(o.height);
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  out << YAML::EndMap;
  out << YAML::Key << "trajectory" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << s.trajectory.name;
  for (const auto& [k, v] : s.trajectory.params) out << YAML::Key << k << YAML::Value << num(v);
  out << YAML::EndMap;
  out << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << s.controller.name;
  out << YAML::Key << "horizon" << YAML::Value << s.controller.horizon;
  for (const auto& [k, v] : s.controller.params) out << YAML::Key << k << YAML::Value << v;
  out << YAML::EndMap;
  out << YAML::Key << "T" << YAML::Value << num(s.T);
  out << YAML::Key << "duration" << YAML::Value << num(s.duration);
  out << YAML::Key << "pose_source" << YAML::Value << to_string(s.pose_source);
  out << YAML::Key << "initial_offset" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "x" << YAML::Value << num(s.initial_offset.x);
  out << YAML::Key << "y" << YAML::Value << num(s.initial_offset.y);
  out << YAML::Key << "theta" << YAML::Value << num(s.initial_offset.theta);
  out << YAML::EndMap;
  out << YAML::Key << "backend" << YAML::Value << s.backend;
  // The model plant's switches, where they matter: on its runs, or wherever one was set.
  if (s.backend == "model" || !(s.model == ModelOptions{})) {
    out << YAML::Key << "model" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "accel_limits" << YAML::Value << (s.model.accel_limits ? "true" : "false");
    out << YAML::Key << "report" << YAML::Value << (s.model.report ? "true" : "false");
    out << YAML::Key << "quantise" << YAML::Value << (s.model.quantise ? "true" : "false");
    out << YAML::Key << "odometry_noise" << YAML::Value << num(s.model.odometry_noise);
    out << YAML::Key << "seed" << YAML::Value << std::to_string(s.model.seed);
    out << YAML::Key << "step" << YAML::Value << num(s.model.step);
    out << YAML::EndMap;
  }
  // The caps that were set (an unset one is no cap: nothing to write).
  const std::pair<const char*, double> caps[] = {{"max_v", s.limits.v_max},
                                                 {"max_w", s.limits.w_max},
                                                 {"max_accel", s.limits.accel},
                                                 {"max_alpha", s.limits.alpha}};
  if (std::any_of(std::begin(caps), std::end(caps),
                  [](auto& c) { return std::isfinite(c.second); })) {
    out << YAML::Key << "limits" << YAML::Value << YAML::BeginMap;
    for (const auto& [key, value] : caps)
      if (std::isfinite(value)) out << YAML::Key << key << YAML::Value << num(value);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("scenario: cannot write YAML: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

}  // namespace tracklab
