// The host side of the controller plugin ABI (controllers/tracklab/controller.h): finds a plugin
// by name or path, checks it, resolves its parameters, and guards every call into it. Every
// failure is a ControllerError whose message names the plugin.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sim/core/types.hpp"
#include "tracklab/controller.h"

namespace tracklab {

class ControllerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One parameter a plugin declares, as the host checks and shows it.
// The SHA-256 of `bytes` as 64 lowercase hex digits (OpenSSL): what identifies a plugin binary,
// and a sweep point's resolved content.
std::string sha256_hex(std::string_view bytes);

struct ControllerParam {
  std::string name, unit, help;
  double default_value = 0, min = 0, max = 0;
  bool min_open = false, max_open = false;
  std::vector<std::string> choices;  // empty for a number; else the value is an index into it

  std::string format(double value) const;  // choice name, or the shortest exact decimal
  std::string range() const;               // "(0, 1)", "[0, 100]" or "zn|simc|explicit"
};

// Parameter values as a scenario writes them: name -> text ("0.5", "simc", "16").
using ControllerParams = std::map<std::string, std::string>;

// What `tracklab controllers` shows of one plugin file; error is set if it failed to load.
struct ControllerInfo {
  std::string name, summary;
  std::filesystem::path path;
  std::vector<ControllerParam> params;
  std::string error;
};

// Folders searched for libtracklab_<name>.so, in order: each entry of TRACKLAB_PLUGIN_PATH
// (colon-separated), <exe>/../lib/tracklab/plugins (an install), this build's plugin folder.
std::vector<std::filesystem::path> controller_search_path();

// Every plugin on the search path; a name found twice is listed once, from the first folder.
std::vector<ControllerInfo> list_controllers();

// One loaded controller instance. Move-only; the library stays loaded while it lives.
class Controller {
 public:
  // name_or_path: a name ("lacr") searched on controller_search_path(), or a file (contains '/'
  // or ends in .so). Checks the ABI version and the plugin's description.
  static Controller load(const std::string& name_or_path);
  // An in-process controller (e.g. one written in Python): `table` describes it as a plugin would
  // and `self` is its instance, already created; both go through the same checks and guards as a
  // loaded plugin. `owner` keeps table and instance alive; destroy(self) runs before it is
  // released. `path` only names it in messages and path().
  static Controller from_table(const tl_controller_plugin* table, void* self,
                               std::shared_ptr<void> owner, std::filesystem::path path);

  Controller(Controller&&) noexcept;
  Controller& operator=(Controller&&) noexcept;
  ~Controller();

  const std::string& name() const;
  const std::string& summary() const;
  const std::filesystem::path& path() const;
  const std::vector<ControllerParam>& params() const;
  // SHA-256 of the plugin file loaded (hex); empty for from_table(). For run.yaml's provenance.
  const std::string& sha256() const;
  // The ABI version the plugin declares (checked equal to this host's on load).
  std::uint32_t abi_version() const;

  // Values in declaration order: defaults, overridden by `values`. Throws on an unknown name, a
  // value that is not a number (or not one of the choices), or one out of range.
  std::vector<double> resolve(const ControllerParams& values) const;

  // resolve(values), then the plugin's configure(); leaves it reset.
  void configure(const ControllerParams& values, double T, const RobotLimits& limits);
  // Every parameter after configure(), declaration order, as text that resolve() reads back to
  // the identical double: for run.yaml.
  std::vector<std::pair<std::string, std::string>> resolved_params() const;
  const std::vector<double>& param_values() const;

  void reset();
  // One period. Throws if the plugin reports an error, throws, or returns NaN or infinity.
  tl_controller_output compute(const tl_controller_input& in);

 private:
  struct Impl;
  explicit Controller(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace tracklab
