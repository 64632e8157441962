#include "python/python_controller.hpp"

#include <pybind11/stl.h>

#include <algorithm>
#include <cstdio>
#include <deque>
#include <memory>
#include <vector>

#include "sim/experiment/python_host.hpp"

namespace py = pybind11;

namespace tracklab::python {

namespace {

thread_local RunContext* t_context = nullptr;

// One Python controller instance and the table describing it. The strings and parameter infos
// live here because the table points into them; `self` of every table function is this object.
struct PythonTable {
  tl_controller_plugin table{};
  std::deque<std::string> strings;  // stable addresses for the table's const char*
  std::vector<tl_param_info> infos;
  py::object instance, compute, configure, reset;

  const char* keep(std::string s) { return strings.emplace_back(std::move(s)).c_str(); }

  ~PythonTable() {
    // The last reference may go while the GIL is released (end of a run).
    py::gil_scoped_acquire gil;
    instance = compute = configure = reset = py::object();
  }
};

void write_error(char* err, std::size_t len, const std::string& what) {
  if (len == 0) return;
  std::snprintf(err, len, "%s", what.c_str());
}

void* create_none() {
  return nullptr;  // never called: from_table adopts an existing instance
}
void destroy_none(void*) {}

int configure_fn(void* self, const tl_controller_config* config, char* err, std::size_t len) {
  auto& t = *static_cast<PythonTable*>(self);
  py::gil_scoped_acquire gil;
  try {
    std::vector<double> values(config->params, config->params + t.table.n_params);
    t.configure(values, config->T, config->v_max, config->w_max);
    return 0;
  } catch (py::error_already_set& e) {
    write_error(err, len, e.what());
    return 1;
  }
}

void reset_fn(void* self) {
  auto& t = *static_cast<PythonTable*>(self);
  py::gil_scoped_acquire gil;
  try {
    t.reset();
  } catch (py::error_already_set& e) {
    // The host guards reset() and turns this into a ControllerError naming the controller.
    throw std::runtime_error(e.what());
  }
}

// What compute() sees: the period's input, read-only.
struct Input {
  tl_controller_input in;
  std::vector<tl_reference_point> ref;  // a copy: the Input may outlive the call
};

int compute_fn(void* self, const tl_controller_input* in, tl_controller_output* out, char* err,
               std::size_t len) {
  auto& t = *static_cast<PythonTable*>(self);
  py::gil_scoped_acquire gil;
  try {
    const py::object result = t.compute(Input{*in, {in->ref, in->ref + in->horizon}});
    // A tuple (the usual return) is read without the generic sequence protocol: it is the
    // common case and the one the overhead benchmark measures.
    double v[4] = {0, 0, 0, 0};
    std::size_t n = 0;
    if (PyTuple_Check(result.ptr())) {
      n = static_cast<std::size_t>(PyTuple_GET_SIZE(result.ptr()));
      if (n == 2 || n == 4)
        for (std::size_t i = 0; i < n; ++i) {
          v[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(result.ptr(), i));
          if (v[i] == -1.0 && PyErr_Occurred()) throw py::error_already_set();
        }
    } else if (py::isinstance<py::sequence>(result) && !py::isinstance<py::str>(result)) {
      const auto seq = py::reinterpret_borrow<py::sequence>(result);
      n = seq.size();
      for (std::size_t i = 0; i < n && i < 4; ++i) {
        v[i] = PyFloat_AsDouble(py::object(seq[i]).ptr());
        if (v[i] == -1.0 && PyErr_Occurred()) throw py::error_already_set();
      }
    }
    if (n != 2 && n != 4) {
      write_error(err, len,
                  "compute() must return (v_cmd, w_cmd) or (v_cmd, w_cmd, v_ref, w_ref), got " +
                      std::string(py::repr(result)));
      return 1;
    }
    out->v_cmd = v[0];
    out->w_cmd = v[1];
    out->v_ref = n == 4 ? v[2] : v[0];
    out->w_ref = n == 4 ? v[3] : v[1];
    return 0;
  } catch (py::error_already_set& e) {
    // Ctrl-C inside the controller ends the run as interrupted (robot stopped), not as failed;
    // this period's command is zero.
    if (e.matches(PyExc_KeyboardInterrupt) && interrupt_current_run(std::move(e))) {
      *out = tl_controller_output{};
      return 0;
    }
    write_error(err, len, e.what());
    return 1;
  } catch (const std::exception& e) {
    write_error(err, len, e.what());
    return 1;
  }
}

// One field of every reference point, as a tuple (the horizon long).
py::tuple ref_tuple(const Input& i, double tl_reference_point::*field) {
  py::tuple t(i.ref.size());
  for (std::size_t k = 0; k < i.ref.size(); ++k) t[k] = py::float_(i.ref[k].*field);
  return t;
}

}  // namespace

ScopedRunContext::ScopedRunContext(RunContext& context) : previous_(t_context) {
  t_context = &context;
}
ScopedRunContext::~ScopedRunContext() {
  t_context = previous_;
}

RunContext* current_run_context() {
  return t_context;
}

bool interrupt_current_run(py::error_already_set&& e) {
  RunContext* c = t_context;
  if (!c) return false;
  if (!c->pending) c->pending.emplace(std::move(e));
  c->stop.request_stop();
  return true;
}

void bind_controller_types(py::module_& m) {
  py::class_<Input>(m, "Input",
                    "What a controller sees each period (SI units): the measured pose and speeds "
                    "and the reference at t + k*T for k = 0..horizon-1.")
      .def_property_readonly(
          "n", [](const Input& i) { return i.in.n; }, "period index, 0 at the first compute")
      .def_property_readonly(
          "t", [](const Input& i) { return i.in.t; }, "time n*T, s")
      .def_property_readonly(
          "x", [](const Input& i) { return i.in.x; }, "measured x, m")
      .def_property_readonly(
          "y", [](const Input& i) { return i.in.y; }, "measured y, m")
      .def_property_readonly(
          "theta", [](const Input& i) { return i.in.theta; }, "measured heading, rad")
      .def_property_readonly(
          "v", [](const Input& i) { return i.in.v; }, "measured linear speed, m/s")
      .def_property_readonly(
          "w", [](const Input& i) { return i.in.w; }, "measured angular speed, rad/s")
      .def_property_readonly(
          "horizon", [](const Input& i) { return i.ref.size(); },
          "reference points (controller.horizon, default 4)")
      .def_property_readonly(
          "x_ref", [](const Input& i) { return ref_tuple(i, &tl_reference_point::x); },
          "reference x at t + k*T, k = 0..horizon-1, m")
      .def_property_readonly(
          "y_ref", [](const Input& i) { return ref_tuple(i, &tl_reference_point::y); },
          "reference y at t + k*T, m")
      .def_property_readonly(
          "heading_ref", [](const Input& i) { return ref_tuple(i, &tl_reference_point::theta); },
          "reference heading at t + k*T, rad")
      .def_property_readonly(
          "speed_ref", [](const Input& i) { return ref_tuple(i, &tl_reference_point::v); },
          "reference speed along the path at t + k*T, m/s")
      .def_property_readonly(
          "turn_rate_ref", [](const Input& i) { return ref_tuple(i, &tl_reference_point::w); },
          "reference angular speed at t + k*T, rad/s")
      .def_property_readonly(
          "curvature_ref", [](const Input& i) { return ref_tuple(i, &tl_reference_point::kappa); },
          "reference curvature at t + k*T, 1/m")
      .def("__repr__", [](const Input& i) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "Input(n=%llu, t=%g, x=%g, y=%g, theta=%g, v=%g, w=%g)",
                      static_cast<unsigned long long>(i.in.n), i.in.t, i.in.x, i.in.y, i.in.theta,
                      i.in.v, i.in.w);
        return std::string(buf);
      });
}

namespace {

// The table of `instance` under `name`; needs the GIL.
std::shared_ptr<PythonTable> make_table(const std::string& name, py::object instance) {
  auto t = std::make_shared<PythonTable>();
  t->instance = instance;
  t->compute = instance.attr("compute");
  t->configure = instance.attr("_tl_configure");
  t->reset = instance.attr("reset");
  // (name, default, min, max, unit, help, choices or None, flags) per parameter, declaration order.
  const py::list rows = instance.attr("_tl_param_table")();
  for (const py::handle row : rows) {
    const auto r = row.cast<py::tuple>();
    if (r.size() != 8) throw ControllerError("controller '" + name + "': bad parameter table");
    tl_param_info p{};
    p.name = t->keep(r[0].cast<std::string>());
    p.default_value = r[1].cast<double>();
    p.min = r[2].cast<double>();
    p.max = r[3].cast<double>();
    p.unit = t->keep(r[4].cast<std::string>());
    p.help = t->keep(r[5].cast<std::string>());
    p.choices = r[6].is_none() ? nullptr : t->keep(r[6].cast<std::string>());
    p.flags = r[7].cast<std::uint32_t>();
    t->infos.push_back(p);
  }
  const py::object cls = py::type::of(instance);
  std::string summary;
  if (py::hasattr(cls, "summary") && !cls.attr("summary").is_none())
    summary = py::str(cls.attr("summary"));
  tl_controller_plugin& d = t->table;
  d.abi_version = TRACKLAB_CONTROLLER_ABI_VERSION;
  d.name = t->keep(name);
  d.summary = t->keep(summary);
  d.n_params = t->infos.size();
  d.params = t->infos.empty() ? nullptr : t->infos.data();
  d.create = create_none;
  d.destroy = destroy_none;
  d.configure = configure_fn;
  d.reset = reset_fn;
  d.compute = compute_fn;
  return t;
}

// The class a "python:package.module:Class" name names, imported; needs the GIL.
py::object import_class(const std::string& name) {
  const std::string spec = name.substr(std::string(kPythonControllerPrefix).size());
  const std::size_t colon = spec.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size())
    throw std::invalid_argument("expected python:package.module:Class");
  py::object cls = py::module_::import(spec.substr(0, colon).c_str());
  for (std::size_t at = colon + 1; at <= spec.size();) {
    const std::size_t dot = std::min(spec.find('.', at), spec.size());
    cls = cls.attr(spec.substr(at, dot - at).c_str());
    at = dot + 1;
  }
  const py::object base = py::module_::import("tracklab").attr("Controller");
  if (!PyType_Check(cls.ptr()) || !PyObject_IsSubclass(cls.ptr(), base.ptr()))
    throw std::invalid_argument(std::string(py::repr(cls)) + " is not a tracklab.Controller class");
  return cls;
}

int open_fn(const char* name, const tl_controller_plugin** table, void** self, void** owner,
            char* err, std::size_t len) {
  try {
    auto t = make_table(name, import_class(name)());
    *table = &t->table;
    *self = t.get();
    *owner = new std::shared_ptr<PythonTable>(std::move(t));
    return 0;
  } catch (py::error_already_set& e) {
    write_error(err, len, e.what());
  } catch (const std::exception& e) {
    write_error(err, len, e.what());
  }
  return 1;
}

void release_fn(void* owner) {
  delete static_cast<std::shared_ptr<PythonTable>*>(owner);
}

const PythonControllerApi kApi{open_fn, release_fn};

}  // namespace

std::string importable_name(const py::handle& cls) {
  return std::string(kPythonControllerPrefix) +
         py::str(cls.attr("__module__")).cast<std::string>() + ":" +
         py::str(cls.attr("__qualname__")).cast<std::string>();
}

Controller make_python_controller(const std::string& name, py::object instance) {
  auto t = make_table(name, instance);
  const std::string where = importable_name(py::type::of(instance));
  PythonTable* self = t.get();
  const tl_controller_plugin* table = &t->table;
  return Controller::from_table(table, self, std::move(t), where);
}

void bind_controller_api(py::module_& m) {
  // A static table: the capsule owns nothing.
  m.attr("controller_api") =
      py::capsule(const_cast<PythonControllerApi*>(&kApi), "tracklab._core.controller_api");
}

}  // namespace tracklab::python
