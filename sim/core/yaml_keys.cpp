#include "sim/core/yaml_keys.hpp"

#include <yaml-cpp/yaml.h>

#include <map>
#include <stdexcept>

namespace tracklab {

namespace {

void check(const YAML::Node& node, const std::string& path, const std::string& name) {
  if (node.IsMap()) {
    std::map<std::string, int> lines;  // scalar key -> line of its first occurrence (1-based)
    for (const auto& kv : node) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string();
      const std::string here = path.empty() ? key : path + "." + key;
      if (kv.first.IsScalar()) {
        const int line = kv.first.Mark().line + 1;
        const auto [it, fresh] = lines.emplace(key, line);
        if (!fresh)
          throw std::runtime_error(name + ":" + std::to_string(line) + ": " + here +
                                   ": duplicate key (first at line " + std::to_string(it->second) +
                                   ")");
      }
      check(kv.second, here, name);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      check(node[i], path + "[" + std::to_string(i) + "]", name);
  }
}

}  // namespace

void check_unique_keys(const YAML::Node& root, const std::string& name) {
  check(root, "", name);
}

}  // namespace tracklab
