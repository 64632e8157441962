#include "sim/core/yaml_keys.hpp"

#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>
#include <unordered_map>
#include <utility>
#include <vector>

namespace tracklab {

namespace {

// Nodes already walked, by identity. yaml-cpp has no hash of a node, only Node::is; the node's
// position in the text narrows the search to the one or two nodes that start there (a block map
// and its first key's flow map can), so a lookup is constant time.
template <class Value>
class NodeMemo {
 public:
  Value* find(const YAML::Node& n) {
    const auto it = by_pos_.find(n.Mark().pos);
    if (it == by_pos_.end()) return nullptr;
    for (auto& [node, value] : it->second)
      if (node.is(n)) return &value;
    return nullptr;
  }
  Value& add(const YAML::Node& n, Value v) {
    auto& bucket = by_pos_[n.Mark().pos];
    bucket.emplace_back(n, std::move(v));
    return bucket.back().second;
  }

 private:
  std::unordered_map<int, std::vector<std::pair<YAML::Node, Value>>> by_pos_;
};

void check(const YAML::Node& node, const std::string& path, const std::string& name,
           NodeMemo<bool>& seen) {
  if (!node.IsMap() && !node.IsSequence()) return;
  if (seen.find(node)) return;  // a shared node: its keys were checked where first reached
  seen.add(node, true);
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
      check(kv.second, here, name, seen);
    }
  } else {
    for (std::size_t i = 0; i < node.size(); ++i)
      check(node[i], path + "[" + std::to_string(i) + "]", name, seen);
  }
}

// The node count of `node` with every alias expanded, saturating just past kYamlMaxNodes; each
// distinct node is counted once and its count reused wherever an alias names it. A node whose
// count is 0 is being counted: an alias inside it that names it makes the tree infinite.
std::size_t expanded(const YAML::Node& node, NodeMemo<std::size_t>& memo, const std::string& name) {
  if (!node.IsMap() && !node.IsSequence()) return 1;
  if (const std::size_t* known = memo.find(node)) {
    if (*known == 0)
      throw std::runtime_error(name + ":" + std::to_string(node.Mark().line + 1) +
                               ": an alias names the node that contains it (an endless document)");
    return *known;
  }
  memo.add(node, 0);
  constexpr std::size_t cap = kYamlMaxNodes + 1;
  std::size_t total = 1;
  const auto add = [&](std::size_t n) { total = (total + n > cap) ? cap : total + n; };
  if (node.IsMap()) {
    for (const auto& kv : node) {
      add(expanded(kv.first, memo, name));
      add(expanded(kv.second, memo, name));
      if (total == cap) break;
    }
  } else {
    for (const auto& child : node) {
      add(expanded(child, memo, name));
      if (total == cap) break;
    }
  }
  *memo.find(node) = total;  // looked up again: counting the children may have moved the entry
  return total;
}

std::string too_big(const std::string& name, std::uintmax_t bytes) {
  return name + ": " + std::to_string(bytes) + " bytes, over the limit of " +
         std::to_string(kYamlMaxBytes) + " bytes for a YAML file";
}

}  // namespace

std::optional<std::string> read_yaml_file(const std::filesystem::path& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return std::nullopt;
  if (S_ISDIR(st.st_mode)) return std::nullopt;
  if (!S_ISREG(st.st_mode)) throw std::runtime_error(file.string() + ": not a regular file");
  if (static_cast<std::uintmax_t>(st.st_size) > kYamlMaxBytes)
    throw std::runtime_error(too_big(file.string(), static_cast<std::uintmax_t>(st.st_size)));
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  // Read at most one byte past the limit: the file may have grown since it was measured.
  std::string text(kYamlMaxBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw std::runtime_error(file.string() + ": cannot read: " + std::strerror(errno));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kYamlMaxBytes) throw std::runtime_error(too_big(file.string(), text.size()));
  return text;
}

YAML::Node load_yaml(const std::string& text, const std::string& name) {
  if (text.size() > kYamlMaxBytes) throw std::runtime_error(too_big(name, text.size()));
  YAML::Node root = YAML::Load(text);
  NodeMemo<std::size_t> memo;
  if (expanded(root, memo, name) > kYamlMaxNodes)
    throw std::runtime_error(name + ": the document expands to more than " +
                             std::to_string(kYamlMaxNodes) +
                             " nodes with its aliases expanded (the limit for a YAML file)");
  check_unique_keys(root, name);
  return root;
}

void check_unique_keys(const YAML::Node& root, const std::string& name) {
  NodeMemo<bool> seen;
  check(root, "", name, seen);
}

}  // namespace tracklab
