// `--params FILE`: a controller's parameter values kept in a file (tune's tuned.yaml, or any YAML
// map of `controller.<name>: value`), turned into scenario overrides for run, compare, sweep and
// reproduce. Accepted shapes: a nested `controller:` map or dotted `controller.<name>:` keys; a
// `tune:` map (what tune writes about the search) is read past. `controller.name` is required,
// since gains are only meaningful for the controller they were found for.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace tracklab::session {

// What one params file holds.
struct ParamsFile {
  std::filesystem::path file;
  std::string controller;                                   // controller.name
  std::vector<std::pair<std::string, std::string>> values;  // param -> value as written, in order
};

// Reads FILE; throws std::runtime_error "FILE:LINE: KEY: what" on an unknown key, a missing
// controller.name, a value that is not a scalar or a parameter given twice.
ParamsFile load_params_file(const std::filesystem::path& file);

// "controller.<param>=value" for each value, in the file's order, for load_scenario.
std::vector<std::string> params_overrides(const ParamsFile& params);

// Throws std::runtime_error naming the file unless `controller` (the run's controller.name) is
// the one the file was written for.
void check_params_controller(const ParamsFile& params, const std::string& controller);

}  // namespace tracklab::session
