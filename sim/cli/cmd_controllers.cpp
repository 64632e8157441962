// `tracklab controllers [NAME|PATH]`: the controller plugins on the search path, each with its
// parameters, defaults, ranges and units; or the one named.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "sim/cli/commands.hpp"
#include "sim/experiment/controller_plugin.hpp"

namespace tracklab::cli {
namespace {

void print(std::ostream& out, const ControllerInfo& c) {
  out << c.name << " - " << (c.error.empty() ? c.summary : "failed to load") << "\n  "
      << c.path.string() << "\n";
  if (!c.error.empty()) {
    out << "  error: " << c.error << "\n";
    return;
  }
  size_t w_name = 9, w_def = 7, w_range = 5, w_unit = 4;
  for (const auto& p : c.params) {
    w_name = std::max(w_name, p.name.size());
    w_def = std::max(w_def, p.format(p.default_value).size());
    w_range = std::max(w_range, p.range().size());
    w_unit = std::max(w_unit, p.unit.size());
  }
  auto row = [&](const std::string& a, const std::string& b, const std::string& r,
                 const std::string& u, const std::string& h) {
    out << "    " << a << std::string(w_name - a.size() + 2, ' ') << b
        << std::string(w_def - b.size() + 2, ' ') << r << std::string(w_range - r.size() + 2, ' ')
        << u << std::string(w_unit - u.size() + 2, ' ') << h << "\n";
  };
  if (c.params.empty()) {
    out << "    (no parameters)\n";
    return;
  }
  row("parameter", "default", "range", "unit", "meaning");
  for (const auto& p : c.params) row(p.name, p.format(p.default_value), p.range(), p.unit, p.help);
}

}  // namespace

void add_controllers_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "controllers",
      "List the controller plugins found, with their parameters, defaults and units");
  auto target = std::make_shared<std::string>();
  cmd->add_option("controller", *target, "Show only this plugin (a name or a .so path)");
  cmd->footer(
      "Plugins are libtracklab_<name>.so files searched in TRACKLAB_PLUGIN_PATH (colon-separated), "
      "the build's plugin folder, then <exe>/../lib/tracklab/plugins.");
  cmd->callback([target] {
    std::ostream& out = std::cout;
    if (!target->empty()) {
      const Controller c = Controller::load(*target);  // a ControllerError says what went wrong
      print(out, {c.name(), c.summary(), c.path(), c.params(), {}});
      return;
    }
    const auto all = list_controllers();
    out << "search path:";
    for (const auto& d : controller_search_path()) out << " " << d.string();
    out << "\n";
    if (all.empty()) out << "no controller plugins found\n";
    for (const auto& c : all) {
      out << "\n";
      print(out, c);
    }
  });
}

}  // namespace tracklab::cli
