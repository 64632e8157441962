// Controllers written in Python and named by an importable path, "python:package.module:Class",
// wherever a controller name goes. The host reaches Python through the tracklab module itself
// (python/): it loads libpython into a process that has none (the tracklab command, a sweep's
// worker), imports tracklab._core and asks it, through the C table below, for the class's
// instance as a plugin table. In a Python process the interpreter is the one already running.
#pragma once

#include <cstddef>
#include <string>

#include "tracklab/controller.h"

namespace tracklab {

class Controller;

// The prefix of a Python controller's name.
inline constexpr const char* kPythonControllerPrefix = "python:";

bool is_python_controller(const std::string& name);

// Imports the class `name` names ("python:package.module:Class") and returns an instance of it
// checked as a plugin is. Throws ControllerError naming it: not importable, not a
// tracklab.Controller, no Python in this build or on this machine.
Controller load_python_controller(const std::string& name);

// What tracklab._core exports as the capsule "tracklab._core.controller_api". Called with the
// GIL held.
struct PythonControllerApi {
  // Makes an instance of the class `name` names; on success 0 with *table, *self and *owner set
  // (owner keeps both alive until release(owner), which takes the GIL itself); else non-zero
  // with the reason in err.
  int (*open)(const char* name, const tl_controller_plugin** table, void** self, void** owner,
              char* err, std::size_t len);
  void (*release)(void* owner);
};

}  // namespace tracklab
