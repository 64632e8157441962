// The one way the project reads YAML. yaml-cpp keeps both entries of a key given twice in one
// map and answers lookups with the first, so a file's second value would be silently ignored;
// and it shares a node among the aliases that name it, so a few hundred bytes of nested aliases
// expand to billions of nodes for any reader that walks the tree. Every YAML the project reads
// goes through load_yaml (and read_yaml_file for files), which bounds both.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace YAML {
class Node;
}

namespace tracklab {

// The largest YAML text read (bytes): the project's files are a few kilobytes; a 100 MB file
// takes half a minute and gigabytes to parse before it can be found wrong.
inline constexpr std::uintmax_t kYamlMaxBytes = std::uintmax_t{4} << 20;  // 4 MiB
// The most nodes a document may hold with every alias expanded: what a reader walking the tree
// visits. A 4 MiB flow list holds about two million; the project's files a few hundred.
inline constexpr std::size_t kYamlMaxNodes = 1'000'000;

// The text of a YAML file, refused by its size before any of it is read: std::runtime_error
// "FILE: N bytes, over the limit of M bytes for a YAML file", or "FILE: not a regular file"
// (a FIFO or device would block or never end). std::nullopt when the file cannot be opened, for
// the caller to say what the file was for.
std::optional<std::string> read_yaml_file(const std::filesystem::path& file);

// Parses `text` (from `name`, a file or "--set ..."): refuses it over kYamlMaxBytes, then
// parses, then refuses a document that expands past kYamlMaxNodes and one with a duplicate key
// (std::runtime_error naming `name`). Syntax errors propagate as YAML::ParserException for the
// caller to word. Linear in the text.
YAML::Node load_yaml(const std::string& text, const std::string& name);

// Throws std::runtime_error "NAME:LINE: a.b: duplicate key (first at line N)" for the first key
// given twice in any map of `root`, at any depth. `name` is the file (or text) the node came from.
// A node shared by aliases is checked once, where it is first reached.
void check_unique_keys(const YAML::Node& root, const std::string& name);

}  // namespace tracklab
