#include "sim/session/params_file.hpp"
#include "sim/core/yaml_keys.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <stdexcept>

namespace tracklab::session {

namespace {

std::string where(const std::filesystem::path& file, const YAML::Node& node) {
  return file.string() + ":" + std::to_string(node.Mark().line + 1);
}

void add(ParamsFile& out, const std::string& name, const YAML::Node& value, const std::string& at) {
  if (!value.IsScalar())
    throw std::runtime_error(at + ": controller." + name + ": expected a value, not a " +
                             (value.IsMap()        ? "map"
                              : value.IsSequence() ? "list"
                                                   : "null"));
  if (name.empty() || name.find('.') != std::string::npos)
    throw std::runtime_error(at + ": controller." + name + ": expected controller.<param>");
  if (name == "name") {
    if (!out.controller.empty()) throw std::runtime_error(at + ": controller.name: given twice");
    out.controller = value.Scalar();
    return;
  }
  const bool seen = std::any_of(out.values.begin(), out.values.end(),
                                [&](const auto& kv) { return kv.first == name; });
  if (seen) throw std::runtime_error(at + ": controller." + name + ": given twice");
  out.values.emplace_back(name, value.Scalar());
}

}  // namespace

ParamsFile load_params_file(const std::filesystem::path& file) {
  const std::optional<std::string> text = read_yaml_file(file);
  if (!text) throw std::runtime_error(file.string() + ": cannot read the params file");
  YAML::Node root;
  try {
    root = load_yaml(*text, file.string());
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file.string() + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap())
    throw std::runtime_error(file.string() +
                             ": expected a map of controller.<param>: value (a tuned.yaml)");
  ParamsFile out;
  out.file = file;
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    const std::string at = where(file, kv.first);
    if (key == "tune") continue;  // tune's notes on the search, not parameters
    if (key == "controller") {
      if (!kv.second.IsMap())
        throw std::runtime_error(at + ": controller: expected a map of <param>: value");
      for (const auto& p : kv.second) add(out, p.first.Scalar(), p.second, where(file, p.first));
    } else if (key.rfind("controller.", 0) == 0) {
      add(out, key.substr(11), kv.second, at);
    } else {
      throw std::runtime_error(at + ": " + key +
                               ": unknown key (expected controller.name and controller.<param>)");
    }
  }
  if (out.controller.empty())
    throw std::runtime_error(file.string() +
                             ": controller.name: missing (which controller are these gains for?)");
  return out;
}

std::vector<std::string> params_overrides(const ParamsFile& params) {
  std::vector<std::string> out;
  for (const auto& [name, value] : params.values) out.push_back("controller." + name + "=" + value);
  return out;
}

void check_params_controller(const ParamsFile& params, const std::string& controller) {
  if (params.controller != controller)
    throw std::runtime_error("--params " + params.file.string() + ": its gains are for '" +
                             params.controller + "', but the run's controller is '" + controller +
                             "'");
}

}  // namespace tracklab::session
