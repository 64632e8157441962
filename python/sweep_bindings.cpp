// tracklab._core's sweep calls: the session layer's run_sweep with its thread runner, or with a
// runner that hands each point to a Python concurrent.futures.Executor (a process pool, a Dask
// client's executor), so the outputs are the same files whatever ran the points.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <memory>
#include <stdexcept>

#include "python/python_controller.hpp"
#include "sim/batch/sweep.hpp"
#include "sim/experiment/python_host.hpp"
#include "sim/experiment/scenario.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace pybind11::literals;
using namespace tracklab::session;

namespace tracklab::python {

namespace {

py::dict row_dict(const SweepRow& r) {
  py::dict d;
  d["index"] = r.point.index;
  d["controller"] = r.point.controller;
  d["grid_point"] = r.point.grid_point;
  d["sample"] = r.point.sample;
  d["seed"] = r.point.seed;
  for (const auto& [k, v] : r.point.values) d[py::str(k)] = v;
  d["status"] = r.status;
  d["error"] = r.error;
  for (const auto& [k, v] : r.metrics) d[py::str(k)] = v;
  return d;
}

// Each point goes to executor.submit(tracklab._sweep.run_point_task, spec_yaml, index, ...): all
// plain values, so the task pickles to worker processes or machines, which rebuild the point
// from the spec (expand() is deterministic). Rows come back in completion order.
class ExecutorRunner : public PointRunner {
 public:
  explicit ExecutorRunner(py::object executor) : executor_(std::move(executor)) {}
  ~ExecutorRunner() override {
    py::gil_scoped_acquire gil;
    executor_ = py::object();
  }

  void run(const SweepSpec& spec, const std::vector<SweepPoint>& points,
           const PointOptions& options, const std::function<void(const SweepRow&)>& done) override {
    py::gil_scoped_acquire gil;
    const py::object map_points = py::module_::import("tracklab._sweep").attr("map_points");
    std::vector<std::size_t> indices;
    for (const auto& p : points) indices.push_back(p.index);
    const std::string models = options.models ? options.models->string() : std::string();
    std::map<std::size_t, const SweepPoint*> by_index;
    for (const auto& p : points) by_index[p.index] = &p;
    const py::iterable rows =
        map_points(executor_, to_yaml(spec), indices, models, options.runs_dir.string(),
                   options.keep, options.diverged_position_error);
    for (const py::handle item : rows) {
      const auto t = item.cast<py::tuple>();
      const auto index = t[0].cast<std::size_t>();
      const py::dict d = t[1].cast<py::dict>();
      SweepRow row;
      row.point = *by_index.at(index);
      row.status = d["status"].cast<std::string>();
      row.error = d["error"].cast<std::string>();
      row.metrics = d["metrics"].cast<std::map<std::string, double>>();
      if (row.status == "interrupted") continue;  // not reported, as the thread runner does
      py::gil_scoped_release release;             // done() writes files; Python may run meanwhile
      done(row);
    }
  }

 private:
  py::object executor_;
};

// Whether any run of the sweep hosts a Python controller: those run in worker processes (each
// with its own interpreter), so that the GIL does not serialise them.
bool runs_python(const SweepSpec& spec) {
  for (const std::string& c : spec.controllers)
    if (is_python_controller(c)) return true;
  for (const GridAxis& axis : spec.grid)
    if (axis.key == "controller.name")
      for (const std::string& v : axis.values)
        if (is_python_controller(v)) return true;
  return spec.controllers.empty() &&
         is_python_controller(load_scenario(spec.config, spec.set).controller.name);
}

SweepSpec spec_from(const std::string& yaml, const std::string& name, const std::string& base) {
  try {
    return parse_sweep_spec(yaml, name, base);
  } catch (const std::exception& e) {
    throw py::value_error(e.what());
  }
}

}  // namespace

void bind_sweep(py::module_& m) {
  m.def(
      "sweep_spec_yaml",
      [](const std::string& yaml, const std::string& name, const std::string& base) {
        const SweepSpec spec = spec_from(yaml, name, base);
        try {
          validate(spec);
          run_count(spec);
        } catch (const std::exception& e) {
          throw py::value_error(e.what());
        }
        return to_yaml(spec);
      },
      "Checks a sweep spec (YAML text) and returns it with every default written out.", "yaml"_a,
      "name"_a, "base_dir"_a);
  m.def(
      "run_sweep",
      [](const std::string& yaml, const std::string& out, const std::string& models, bool plots,
         unsigned jobs, const py::object& executor, const std::string& program) {
        const SweepSpec spec = spec_from(yaml, "sweep", "");
        std::unique_ptr<PointRunner> runner;
        if (executor.is_none() && runs_python(spec))
          runner = make_thread_runner(jobs, {program, "sweep-worker"});  // cli::kWorkerCommand
        else if (executor.is_none())
          runner = make_thread_runner(jobs);
        else
          runner = std::make_unique<ExecutorRunner>(executor);
        RunContext ctx;
        const ScopedRunContext scope(ctx);
        SweepOptions o;
        o.out_dir = out;
        o.plots = plots;
        if (!models.empty()) o.models = fs::path(models);
        o.stop = ctx.stop.get_token();
        o.progress = [](const SweepProgress&) {
          py::gil_scoped_acquire gil;
          if (PyErr_CheckSignals() != 0) interrupt_current_run(py::error_already_set());
        };
        SweepResult result;
        {
          py::gil_scoped_release release;
          try {
            result = run_sweep(spec, o, *runner);
          } catch (const std::invalid_argument& e) {
            throw py::value_error(e.what());
          }
          runner.reset();
        }
        if (ctx.pending) {
          py::error_already_set e = std::move(*ctx.pending);
          ctx.pending.reset();
          throw e;
        }
        py::list rows;
        for (const auto& r : result.rows) rows.append(row_dict(r));
        return py::dict("rows"_a = rows, "files"_a = result.files, "complete"_a = result.complete,
                        "summary"_a = format_summary(result.summary, {}));
      },
      "yaml"_a, "out"_a, "models"_a, "plots"_a, "jobs"_a, "executor"_a, "program"_a);
  m.def(
      "sweep_run_point",
      [](const std::string& yaml, std::size_t index, const std::string& models,
         const std::string& runs_dir, const std::string& keep, double diverged) {
        const SweepSpec spec = spec_from(yaml, "sweep", "");
        const std::vector<SweepPoint> points = expand(spec);
        if (index >= points.size() || points[index].index != index)
          throw py::value_error("sweep point " + std::to_string(index) + " is not in the spec");
        PointOptions po;
        if (!models.empty()) po.models = fs::path(models);
        po.runs_dir = runs_dir;
        po.keep = keep;
        po.diverged_position_error = diverged;
        SweepRow row;
        {
          py::gil_scoped_release release;
          row = run_point(spec, points[index], po);
        }
        return py::dict("status"_a = row.status, "error"_a = row.error, "metrics"_a = row.metrics);
      },
      "One point of a sweep, as a worker runs it.", "yaml"_a, "index"_a, "models"_a, "runs_dir"_a,
      "keep"_a, "diverged"_a);
}

}  // namespace tracklab::python
