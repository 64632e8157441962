// A controller written in Python as the plugin host sees it: a tl_controller_plugin table whose
// functions call into a tracklab.Controller instance with the GIL held, so the Python object
// goes through the host's checks (parameters, NaN guards, messages) like any plugin.
#pragma once

#include <pybind11/pybind11.h>

#include <optional>
#include <stop_token>
#include <string>

#include "sim/experiment/controller_plugin.hpp"

namespace tracklab::python {

// What a run from Python shares with the Python controllers and its progress callback on the
// calling thread: a stop the run honours, and the KeyboardInterrupt (or other pending signal
// exception) to raise once the outputs are written. Install it with ScopedRunContext.
struct RunContext {
  std::stop_source stop;
  std::optional<pybind11::error_already_set> pending;  // touched only with the GIL held
};

// Makes `context` the current thread's run context for its lifetime.
class ScopedRunContext {
 public:
  explicit ScopedRunContext(RunContext& context);
  ~ScopedRunContext();
  ScopedRunContext(const ScopedRunContext&) = delete;
  ScopedRunContext& operator=(const ScopedRunContext&) = delete;

 private:
  RunContext* previous_;
};

// The current thread's run context, or nullptr outside a run.
RunContext* current_run_context();

// Records a pending signal exception (KeyboardInterrupt) on the current run and asks it to stop;
// needs the GIL. Returns false when there is no run to stop.
bool interrupt_current_run(pybind11::error_already_set&& e);

// Registers tracklab._core.Input, what a Python controller's compute() receives.
void bind_controller_types(pybind11::module_& m);

// Wraps `instance` (a tracklab.Controller) as a host Controller named `name`. Needs the GIL; the
// returned Controller takes it again whenever it calls into Python and when destroyed.
Controller make_python_controller(const std::string& name, pybind11::object instance);

// "python:module:QualName" of a class: the name a worker process imports it by.
std::string importable_name(const pybind11::handle& cls);

// Exports tracklab._core.controller_api, the capsule through which the host
// (sim/experiment/python_host.hpp) makes "python:package.module:Class" controllers.
void bind_controller_api(pybind11::module_& m);

}  // namespace tracklab::python
