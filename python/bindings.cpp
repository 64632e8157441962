// tracklab._core: the session layer as Python sees it. The package (tracklab/__init__.py) wraps
// these in the documented API; here are the calls, the GIL handling and the error mapping:
// bad input (scenario, parameters, options) is ValueError, a failed run is reported back as a
// status (the package raises RuntimeError), a signal during a run (Ctrl-C) stops the robot and
// re-raises once the outputs are written.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "python/python_controller.hpp"
#include "sim/core/data_path.hpp"
#include "sim/experiment/identify.hpp"
#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "sim/hardware/arcos/transport.hpp"
#include "sim/robot/profile.hpp"
#include "sim/serve/served_world.hpp"
#include "sim/session/backends.hpp"
#include "sim/session/comparison.hpp"
#include "sim/session/recording.hpp"
#include "sim/session/report.hpp"
#include "sim/session/run_session.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace pybind11::literals;
using namespace tracklab;
using namespace tracklab::session;
using namespace tracklab::python;

namespace tracklab::python {
void bind_sweep(py::module_& m);  // sweep_bindings.cpp
void bind_env(py::module_& m);    // env_bindings.cpp
}  // namespace tracklab::python

namespace {

// Runs f, turning the library's input errors into ValueError (a std::system_error or an
// ArcosError, e.g. a refused connection, stays a RuntimeError: not the caller's input is wrong).
template <class F>
auto bad_input_is_value_error(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const std::system_error&) {
    throw;
  } catch (const arcos::ArcosError&) {
    throw;  // the robot could not be reached or stopped answering
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  } catch (const std::runtime_error& e) {
    throw py::value_error(e.what());
  }
}

std::optional<fs::path> optional_path(const std::string& s) {
  if (s.empty()) return std::nullopt;
  return fs::path(s);
}

// Python controllers by name (instances of tracklab.Controller); others load as plugins.
using PythonControllers = std::map<std::string, py::object>;

PythonControllers python_controllers(const py::dict& d) {
  PythonControllers out;
  for (const auto& [k, v] : d) out[k.cast<std::string>()] = py::reinterpret_borrow<py::object>(v);
  return out;
}

ControllerFactory factory_for(const PythonControllers& controllers) {
  return [&controllers](const std::string& name) {
    const auto it = controllers.find(name);
    if (it == controllers.end()) return Controller::load(name);
    py::gil_scoped_acquire gil;
    try {
      return make_python_controller(name, it->second);
    } catch (py::error_already_set& e) {
      throw ControllerError("controller '" + name + "': " + e.what());
    }
  };
}

// RunControl whose stop is the run context's and whose progress callback runs Python's signal
// handlers (with the GIL taken briefly, at most every 20 ms of wall time: often enough for
// Ctrl-C to feel immediate, rarely enough to cost nothing per period).
RunControl signal_checking_control(RunContext& ctx) {
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  RunControl c;
  c.stop = ctx.stop.get_token();
  c.progress = [last](double, double) {
    const auto now = std::chrono::steady_clock::now();
    if (now - *last < std::chrono::milliseconds(20)) return;
    *last = now;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) interrupt_current_run(py::error_already_set());
  };
  return c;
}

// Raises what a signal handler raised during the run (KeyboardInterrupt), if anything.
void raise_pending(RunContext& ctx) {
  if (!ctx.pending) return;
  py::error_already_set e = std::move(*ctx.pending);
  ctx.pending.reset();
  throw e;
}

py::dict outcome_dict(const RunOutcome& o) {
  py::dict d;
  d["status"] = status_name(o.status);
  d["error"] = o.error;
  d["last_t"] = o.last_t;
  return d;
}

py::dict run(const Scenario& scenario, const std::string& out, const std::string& models,
             const BackendOptions& backend_options, const RecordingOptions& recording_options,
             const py::dict& controllers) {
  const PythonControllers pyc = python_controllers(controllers);
  RunContext ctx;
  const ScopedRunContext scope(ctx);
  RunOutcome outcome;
  std::vector<std::string> files;
  {
    py::gil_scoped_release release;
    PreparedRun prepared = bad_input_is_value_error([&] {
      if ((!recording_options.video.empty() || !recording_options.snapshots.empty()) &&
          !session::backend_kind(scenario.backend).world)
        throw std::runtime_error("video/snapshots: recording needs the simulated backend");
      return prepare_run(scenario, optional_path(models), backend_options, false, factory_for(pyc));
    });
    auto recording = bad_input_is_value_error([&] {
      prepare_output_dir(out);
      return std::make_unique<Recording>(recording_options, std::vector<PreparedRun*>{&prepared});
    });
    outcome =
        execute_runs({&prepared}, {out}, recording.get(), signal_checking_control(ctx)).front();
    recording->finish();
    recording->plot({out}, {});
    files = recording->files();
  }
  raise_pending(ctx);
  py::dict d = outcome_dict(outcome);
  d["files"] = files;
  d["controller"] = scenario.controller.name;
  return d;
}

py::dict compare(const std::string& title, const Scenario& base,
                 const std::vector<std::string>& names, const std::string& models,
                 const std::string& out, const RecordingOptions& recording_options,
                 const py::dict& controllers) {
  const PythonControllers pyc = python_controllers(controllers);
  RunContext ctx;
  const ScopedRunContext scope(ctx);
  Comparison c;
  std::string odometry, truth;
  {
    py::gil_scoped_release release;
    const RunControl control = signal_checking_control(ctx);
    // Everything run_comparison throws before the first period is about its input.
    c = bad_input_is_value_error([&] {
      return run_comparison(title, base, names, optional_path(models), out, recording_options,
                            control, factory_for(pyc));
    });
    odometry = format_ise_table(c, false);
    truth = format_ise_table(c, true);
    std::string label;
    for (const std::string& n : names) label += (label.empty() ? "" : ",") + n;
    // The page `tracklab compare` writes, when the caller keeps the folder.
    c.files.push_back(write_report(out, comparison_report(c, label, base.trajectory.name, out)));
  }
  raise_pending(ctx);
  py::dict d;
  py::list columns;
  for (const auto& col : c.columns) {
    py::dict cd = outcome_dict(col.outcome);
    cd["controller"] = col.controller;
    cd["dir"] = col.dir.string();
    columns.append(cd);
  }
  d["columns"] = columns;
  d["files"] = c.files;
  d["complete"] = c.complete();
  d["table_odometry"] = odometry;
  d["table_truth"] = truth;
  return d;
}

py::dict fopdt_dict(const FopdtModel& m) {
  py::dict d;
  d["k"] = m.k;
  d["tau"] = m.tau;
  d["t0"] = m.t0;
  return d;
}

py::dict step_dict(const StepRecord& r) {
  py::dict d = fopdt_dict(r.model);
  d["two_point"] = fopdt_dict(r.fit.two_point);
  d["least_squares"] = fopdt_dict(r.fit.model);
  d["rms_residual"] = r.fit.rms_residual;
  d["t"] = py::array_t<double>(r.t.size(), r.t.data());
  d["command"] = py::array_t<double>(r.command.size(), r.command.data());
  d["response"] = py::array_t<double>(r.response.size(), r.response.data());
  return d;
}

py::dict identify_robot(const std::string& profile_path, IdentifyOptions options,
                        const std::string& method, double floor_friction, const std::string& out,
                        const std::string& steps_out) {
  IdentifyResult result;
  RobotProfile profile;
  {
    py::gil_scoped_release release;
    profile = bad_input_is_value_error([&] {
      if (method == "least-squares")
        options.method = FitMethod::least_squares;
      else if (method == "two-point")
        options.method = FitMethod::two_point;
      else
        throw std::invalid_argument("method: expected 'least-squares' or 'two-point', got '" +
                                    method + "'");
      if (!std::isfinite(floor_friction) || !(floor_friction > 0))
        throw std::invalid_argument("floor_friction: expected a positive number");
      return load_profile(profile_path.empty() ? default_profile_path() : fs::path(profile_path));
    });
    options.period = profile.firmware.report_period;  // one control cycle per motor report
    const std::unique_ptr<Backend> backend = make_sim_backend(profile, floor_friction);
    result = bad_input_is_value_error([&] { return identify(*backend, options); });
    backend->stop();
    if (!out.empty()) {
      write_models_yaml(out, result);
      write_steps_csv(steps_out, result);
    }
  }
  py::dict d;
  d["linear"] = step_dict(result.linear);
  d["angular"] = step_dict(result.angular);
  d["profile"] =
      py::dict("linear"_a = fopdt_dict(profile.linear), "angular"_a = fopdt_dict(profile.angular));
  d["models_yaml"] = models_yaml(result.linear.model, result.angular.model);
  return d;
}

// The ARCOS server on a simulated world, in a thread of its own until stop().
class ServedSimulation {
 public:
  ServedSimulation(const std::string& listen, int robots, double speed, const std::string& profile,
                   const std::string& physics, const std::string& name, bool quiet, bool lockstep) {
    bad_input_is_value_error([&] {
      if (robots < 1 || robots > 64) throw std::invalid_argument("robots: expected 1 to 64");
      if (!(speed > 0) || !std::isfinite(speed))
        throw std::invalid_argument("speed: expected a positive number");
      const auto [host, port] = arcos::parse_host_port(listen, 8101);
      if (port + robots - 1 > 65535) throw std::invalid_argument("listen port + robots > 65535");
      profile_ = load_profile(profile.empty() ? default_profile_path() : fs::path(profile));
      world_ = make_served_world(profile_, robots, physics);
      arcos::ServerOptions so;
      so.speed = speed;
      so.identity.name = name;
      so.lockstep = lockstep;
      if (quiet) so.log = [](const std::string&) {};
      server_ = std::make_unique<arcos::Server>(*world_, so);
      for (int i = 0; i < robots; ++i)
        ports_.push_back(server_->listen_tcp(i, host, port == 0 ? 0 : port + i));
      host_ = host;
      return 0;
    });
    thread_ = std::thread([this] {
      try {
        server_->run(stop_);
      } catch (const std::exception& e) {
        error_ = e.what();
      }
    });
  }
  ~ServedSimulation() { stop(); }

  void stop() {
    stop_ = true;
    if (thread_.joinable()) {
      py::gil_scoped_release release;
      thread_.join();
    }
  }
  const std::vector<int>& ports() const { return ports_; }
  const std::string& host() const { return host_; }
  const std::string& error() const { return error_; }
  bool running() const { return thread_.joinable() && !stop_; }

 private:
  RobotProfile profile_;
  std::unique_ptr<arcos::ServedWorld> world_;
  std::unique_ptr<arcos::Server> server_;
  std::vector<int> ports_;
  std::string host_, error_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "tracklab's C++ session layer; use the tracklab package, not this module.";
  bind_controller_types(m);
  bind_controller_api(m);
  bind_sweep(m);
  bind_env(m);

  py::class_<Scenario>(m, "ScenarioData", "A loaded, validated scenario (C++ tracklab::Scenario).")
      .def("to_yaml", [](const Scenario& s) { return to_yaml(s); })
      .def_property_readonly("controller", [](const Scenario& s) { return s.controller.name; })
      .def_property_readonly("controller_params",
                             [](const Scenario& s) { return s.controller.params; })
      .def_property_readonly("trajectory", [](const Scenario& s) { return s.trajectory.name; })
      .def_property_readonly("trajectory_params",
                             [](const Scenario& s) { return s.trajectory.params; })
      .def_property_readonly("T", [](const Scenario& s) { return s.T; })
      .def_property_readonly("duration", [](const Scenario& s) { return s.duration; })
      .def_property_readonly("backend", [](const Scenario& s) { return s.backend; })
      .def_property_readonly(
          "pose_source", [](const Scenario& s) { return std::string(to_string(s.pose_source)); })
      .def_property_readonly("urdf", [](const Scenario& s) { return s.robot.urdf.string(); })
      .def_property_readonly("profile", [](const Scenario& s) { return s.robot.profile.string(); })
      .def_property_readonly("floor_friction",
                             [](const Scenario& s) { return s.world.floor_friction; })
      .def_property_readonly("initial_offset", [](const Scenario& s) {
        return py::make_tuple(s.initial_offset.x, s.initial_offset.y, s.initial_offset.theta);
      });

  m.def(
      "load_scenario",
      [](const std::string& file, const std::vector<std::string>& overrides) {
        return bad_input_is_value_error([&] { return load_scenario(file, overrides); });
      },
      "file"_a, "overrides"_a);
  m.def("data_root", [] { return bad_input_is_value_error([] { return data_root().string(); }); });
  m.def("controller_search_path", [] {
    std::vector<std::string> out;
    for (const auto& p : controller_search_path()) out.push_back(p.string());
    return out;
  });
  m.def("list_controllers", [] {
    py::list out;
    for (const ControllerInfo& c : list_controllers()) {
      py::list params;
      for (const ControllerParam& p : c.params)
        params.append(py::dict("name"_a = p.name, "default"_a = p.default_value, "min"_a = p.min,
                               "max"_a = p.max, "min_open"_a = p.min_open,
                               "max_open"_a = p.max_open, "unit"_a = p.unit, "help"_a = p.help,
                               "choices"_a = p.choices, "range"_a = p.range()));
      out.append(py::dict("name"_a = c.name, "summary"_a = c.summary, "path"_a = c.path.string(),
                          "params"_a = params, "error"_a = c.error));
    }
    return out;
  });
  // Checks a Python controller's declaration as the host would (what the controllers() listing
  // and a run see): returns its resolved default parameter values, or raises ValueError.
  m.def("check_controller", [](const std::string& name, const py::object& instance) {
    try {
      Controller c = make_python_controller(name, instance);
      return c.resolve({});
    } catch (const ControllerError& e) {
      throw py::value_error(e.what());
    } catch (py::error_already_set& e) {
      throw py::value_error("controller '" + name + "': " + e.what());
    }
  });

  // For bench/python: seconds per compute() through the host (the whole path a run takes:
  // host guards, NaN checks, and for a Python controller the GIL and the call), over n calls.
  m.def(
      "bench_compute",
      [](const std::string& name, const py::object& instance, std::size_t n) {
        Controller c =
            instance.is_none() ? Controller::load(name) : make_python_controller(name, instance);
        c.configure({}, 0.1, RobotLimits{0.75, 5.236});
        double sink = 0, seconds = 0;
        {
          py::gil_scoped_release release;  // as in a run: each Python call takes the GIL
          tl_controller_input in{};
          const auto start = std::chrono::steady_clock::now();
          for (std::size_t i = 0; i < n; ++i) {
            in.n = i;
            in.t = 0.1 * static_cast<double>(i);
            in.v = 1e-3 * static_cast<double>(i % 100);
            sink += c.compute(in).v_cmd;
          }
          seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        }
        return py::make_tuple(seconds / static_cast<double>(n), sink);
      },
      "name"_a, "instance"_a, "n"_a);

  py::class_<BackendOptions>(m, "BackendOptions")
      .def(py::init([](const std::string& serial, const std::string& connect, bool dry_run,
                       bool lockstep) {
             BackendOptions o;
             o.serial = serial;
             o.connect = connect;
             o.dry_run = dry_run;
             o.lockstep = lockstep;
             return o;
           }),
           "serial"_a = "", "connect"_a = "", "dry_run"_a = false, "lockstep"_a = false);
  py::class_<RecordingOptions>(m, "RecordingOptions")
      .def(py::init([](const std::string& video, const std::vector<std::string>& snapshots,
                       const std::string& camera, const std::string& resolution, int fps,
                       bool plots) {
             return RecordingOptions{video, snapshots, camera, resolution, fps, plots};
           }),
           "video"_a = "", "snapshots"_a = std::vector<std::string>{}, "camera"_a = "top-down",
           "resolution"_a = "1280x720", "fps"_a = 30, "plots"_a = false);

  m.def("run", &run, "scenario"_a, "out"_a, "models"_a, "backend"_a, "recording"_a,
        "controllers"_a);
  m.def("compare", &compare, "title"_a, "scenario"_a, "names"_a, "models"_a, "out"_a, "recording"_a,
        "controllers"_a);
  m.def(
      "identify",
      [](const std::string& profile, double v_step, double w_step, double settle, double record,
         const std::string& method, double floor_friction, const std::string& out,
         const std::string& steps_out) {
        IdentifyOptions o;
        o.v_step = v_step;
        o.w_step = w_step;
        o.settle = settle;
        o.record = record;
        return identify_robot(profile, o, method, floor_friction, out, steps_out);
      },
      "profile"_a, "v_step"_a, "w_step"_a, "settle"_a, "record"_a, "method"_a, "floor_friction"_a,
      "out"_a, "steps_out"_a);
  m.attr("IDENTIFY_DEFAULTS") = [] {
    const IdentifyOptions o;
    return py::dict("v_step"_a = o.v_step, "w_step"_a = o.w_step, "settle"_a = o.settle,
                    "record"_a = o.record);
  }();

  py::class_<ServedSimulation>(m, "ServedSimulation")
      .def(py::init<const std::string&, int, double, const std::string&, const std::string&,
                    const std::string&, bool, bool>(),
           "listen"_a, "robots"_a, "speed"_a, "profile"_a, "physics"_a, "name"_a, "quiet"_a,
           "lockstep"_a = false)
      .def("stop", &ServedSimulation::stop)
      .def_property_readonly("ports", &ServedSimulation::ports)
      .def_property_readonly("host", &ServedSimulation::host)
      .def_property_readonly("error", &ServedSimulation::error)
      .def_property_readonly("running", &ServedSimulation::running);
}
