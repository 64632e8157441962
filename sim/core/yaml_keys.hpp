// yaml-cpp keeps both entries of a key given twice in one map and answers lookups with the
// first, so a file's second value would be silently ignored. Every YAML the project reads goes
// through this check after parsing.
#pragma once

#include <string>

namespace YAML {
class Node;
}

namespace tracklab {

// Throws std::runtime_error "NAME:LINE: a.b: duplicate key (first at line N)" for the first key
// given twice in any map of `root`, at any depth. `name` is the file (or text) the node came from.
void check_unique_keys(const YAML::Node& root, const std::string& name);

}  // namespace tracklab
