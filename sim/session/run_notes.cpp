#include "sim/session/run_notes.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>

#include "sim/core/format.hpp"
#include "sim/core/yaml_keys.hpp"
#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/session/run_session.hpp"
#include "sim/session/version.hpp"

namespace tracklab::session {

namespace fs = std::filesystem;

namespace {

// Four significant digits: a note for a person, not a value to read back.
std::string brief(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

}  // namespace

std::string provenance_yaml(const PreparedRun& run, const BackendOptions& backend_options) {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "provenance" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "tracklab" << YAML::Value << tracklab_version();
  if (run.controller) {
    std::error_code ec;
    const fs::path resolved = fs::canonical(run.controller->path(), ec);
    out << YAML::Key << "plugin" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "path" << YAML::Value << (ec ? run.controller->path() : resolved).string();
    if (!run.controller->sha256().empty())
      out << YAML::Key << "sha256" << YAML::Value << run.controller->sha256();
    out << YAML::Key << "abi_version" << YAML::Value << run.controller->abi_version();
    out << YAML::EndMap;
  }
  if (const auto* arcos = dynamic_cast<const arcos::ArcosBackend*>(run.backend.get())) {
    out << YAML::Key << "robot" << YAML::Value << YAML::BeginMap;
    if (!backend_options.serial.empty())
      out << YAML::Key << "serial" << YAML::Value << backend_options.serial;
    else
      out << YAML::Key << "connect" << YAML::Value
          << (backend_options.connect.empty() ? arcos::ArcosOptions{}.connect
                                              : backend_options.connect);
    // SYNC2's three strings, as the robot (or the server) sent them.
    out << YAML::Key << "name" << YAML::Value << arcos->identity().name;
    out << YAML::Key << "type" << YAML::Value << arcos->identity().robot_class;
    out << YAML::Key << "subtype" << YAML::Value << arcos->identity().subclass;
    out << YAML::EndMap;
  }
  out << YAML::EndMap << YAML::EndMap;
  return "# What ran (recorded, not read back as settings):\n" + std::string(out.c_str()) + "\n";
}

std::vector<std::string> replay_warnings(const fs::path& config, const PreparedRun& run) {
  if (config.empty() || !run.controller || run.controller->sha256().empty()) return {};
  try {
    const std::optional<std::string> text = read_yaml_file(config);
    if (!text) return {};
    const YAML::Node plugin = load_yaml(*text, config.string())["provenance"]["plugin"];
    if (!plugin || !plugin["sha256"]) return {};
    const std::string recorded = plugin["sha256"].as<std::string>();
    if (recorded == run.controller->sha256()) return {};
    const std::string was = plugin["path"] ? plugin["path"].as<std::string>() : "(unrecorded)";
    std::error_code ec;
    const fs::path now = fs::canonical(run.controller->path(), ec);
    return {config.string() + ": recorded with plugin " + was + " (sha256 " + recorded +
            "), this run loads " + (ec ? run.controller->path() : now).string() + " (sha256 " +
            run.controller->sha256() + "): another binary, so the replay may not be identical"};
  } catch (const YAML::Exception&) {
    return {};
  }
}

std::vector<std::string> run_warnings(const PreparedRun& run) {
  std::vector<std::string> notes;
  const Scenario& s = run.scenario;
  const double periods = s.duration / s.T;
  // The run loop ends at the nearest whole period (TrackingRun: round(duration / T) periods);
  // 1e-9 of a period is float noise from decimal input, not a request.
  if (std::abs(periods - std::round(periods)) > 1e-9 * std::max(1.0, periods) &&
      s.origin("duration").starts_with("--set ")) {
    const double ends = std::round(periods) * s.T;
    notes.push_back("--duration " + format_number(s.duration) +
                    " s is not a whole number of periods (T = " + format_number(s.T) +
                    " s): the run ends at t = " + brief(ends) + " s (" +
                    format_number(std::round(periods)) + " periods)");
  }
  if (run.reference && run.backend) {
    const double v_max = run.backend->limits().v_max;
    double fastest = 0, at = 0;
    const auto n = static_cast<long long>(std::llround(periods));
    for (long long k = 0; k <= n; ++k) {
      const double t = double(k) * s.T;
      const double v = run.reference->velocity(t).norm();
      if (v > fastest) fastest = v, at = t;
    }
    if (v_max > 0 && fastest > v_max)
      notes.push_back(
          "the reference moves at up to " + brief(fastest) + " m/s (at t = " + brief(at) +
          " s), faster than the robot's speed limit v_max = " + brief(v_max) + " m/s (" +
          run.backend->name() + "): it cannot be tracked; lower trajectory.speed");
  }
  return notes;
}

}  // namespace tracklab::session
