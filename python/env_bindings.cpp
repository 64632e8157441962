// tracklab._core's step-by-step runs (tracklab.Env, tracklab.VectorEnv): the run loop of
// `tracklab run` on a thread of its own, whose controller is a hand-over point: compute() gives
// Python what it sees and waits for the action Python sends. The loop, the caps, the log and the
// outputs are the run's own, so a run driven this way with a plugin's actions is that run.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <condition_variable>
#include <cstdio>
#include <memory>
#include <mutex>
#include <stop_token>
#include <thread>
#include <vector>

#include "sim/session/run_session.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace tracklab::session;

namespace tracklab::python {

namespace {

// What compute() saw and what Python answers, between the run's thread and Python's.
struct HandOver {
  std::mutex m;
  std::condition_variable cv;
  bool has_input = false, has_action = false, ended = false, closed = false;
  tl_controller_input input{};
  double action[4] = {0, 0, 0, 0};
  const GroundTruth* truth = nullptr;  // the backend's, read on the run's thread in compute()
  double truth_row[5] = {0, 0, 0, 0, 0};
  bool has_truth = false;
  RunOutcome outcome;
};

void* create_none() {
  return nullptr;
}
void destroy_none(void*) {}
int configure_none(void*, const tl_controller_config*, char*, std::size_t) {
  return 0;
}
void reset_none(void*) {}

int compute_hand_over(void* self, const tl_controller_input* in, tl_controller_output* out, char*,
                      std::size_t) {
  auto& h = *static_cast<HandOver*>(self);
  std::unique_lock lock(h.m);
  h.input = *in;
  h.has_truth = h.truth != nullptr;
  if (h.truth) {
    const Pose2 p = h.truth->pose();
    const Twist2 t = h.truth->twist();
    const double row[5] = {p.x, p.y, p.theta, t.v, t.w};
    std::copy(row, row + 5, h.truth_row);
  }
  h.has_input = true;
  h.cv.notify_all();
  h.cv.wait(lock, [&] { return h.has_action || h.closed; });
  // Closed: a zero command while the loop honours the stop that close() requested (the run
  // ends interrupted, robot stopped, as on Ctrl-C).
  if (h.closed) {
    *out = tl_controller_output{};
    return 0;
  }
  h.has_action = false;
  *out = tl_controller_output{h.action[0], h.action[1], h.action[2], h.action[3]};
  return 0;
}

const tl_controller_plugin kHandOverTable = {TRACKLAB_CONTROLLER_ABI_VERSION,
                                             "env",
                                             "actions from tracklab.Env.step",
                                             0,
                                             nullptr,
                                             create_none,
                                             destroy_none,
                                             configure_none,
                                             reset_none,
                                             compute_hand_over};

// One episode at a time of one scenario.
class StepRun {
 public:
  StepRun(const Scenario& scenario, std::string out) : scenario_(scenario), out_(std::move(out)) {}
  ~StepRun() { close(); }

  // Ends the episode running, if any, and starts one: returns once compute() has its first
  // input (or the run has ended). Needs no GIL.
  void reset(const Scenario& scenario) {
    close();
    scenario_ = scenario;
    hand_ = std::make_shared<HandOver>();
    auto hand = hand_;
    prepared_ = std::make_unique<PreparedRun>(
        prepare_run(scenario_, std::nullopt, {}, true, [hand](const std::string&) {
          return Controller::from_table(&kHandOverTable, hand.get(), hand, "tracklab.Env");
        }));
    hand_->truth = prepared_->backend->ground_truth();
    limits_ = prepared_->config.limits;
    stop_ = std::stop_source();
    RunControl control;
    control.stop = stop_.get_token();
    thread_ = std::thread([this, hand, control] {
      RunOutcome o;
      try {
        prepare_output_dir(out_);
        o = execute_runs({prepared_.get()}, {out_}, nullptr, control).front();
      } catch (const std::exception& e) {
        o.status = RunStatus::failed;
        o.error = e.what();
      }
      const std::lock_guard lock(hand->m);
      hand->outcome = o;
      hand->ended = true;
      hand->cv.notify_all();
    });
    wait();
  }

  // Hands the action to the waiting compute(); wait() then gives the next input.
  void send(const double (&action)[4]) {
    const std::lock_guard lock(hand_->m);
    if (hand_->ended) return;
    std::copy(action, action + 4, hand_->action);
    hand_->has_input = false;
    hand_->has_action = true;
    hand_->cv.notify_all();
  }

  void wait() {
    std::unique_lock lock(hand_->m);
    hand_->cv.wait(lock, [&] { return hand_->has_input || hand_->ended; });
  }

  // Stops the episode (robot stopped, outputs written as interrupted) and joins its thread.
  void close() {
    if (!thread_.joinable()) return;
    stop_.request_stop();
    {
      const std::lock_guard lock(hand_->m);
      hand_->closed = true;
      hand_->cv.notify_all();
    }
    thread_.join();
    prepared_.reset();
  }

  bool started() const { return hand_ != nullptr; }
  HandOver& hand() { return *hand_; }
  const CommandLimits& limits() const { return limits_; }
  const Scenario& scenario() const { return scenario_; }
  const std::string& out() const { return out_; }

 private:
  Scenario scenario_;
  std::string out_;
  std::shared_ptr<HandOver> hand_;
  std::unique_ptr<PreparedRun> prepared_;
  CommandLimits limits_;
  std::stop_source stop_;
  std::thread thread_;
};

// The observation: t, x, y, theta, v, w, x_ref[0..H-1], y_ref[0..H-1] (what compute() sees).
constexpr std::size_t kObs = 6 + 2 * TRACKLAB_REF_HORIZON;

void write_obs(const tl_controller_input& in, double* o) {
  const double head[6] = {in.t, in.x, in.y, in.theta, in.v, in.w};
  std::copy(head, head + 6, o);
  std::copy(in.x_ref, in.x_ref + TRACKLAB_REF_HORIZON, o + 6);
  std::copy(in.y_ref, in.y_ref + TRACKLAB_REF_HORIZON, o + 6 + TRACKLAB_REF_HORIZON);
}

py::dict info_of(HandOver& h) {
  py::dict d;
  d["n"] = h.input.n;
  d["status"] = h.ended ? status_name(h.outcome.status) : "running";
  d["error"] = h.ended ? h.outcome.error : std::string();
  if (h.has_truth)
    d["truth"] =
        py::dict("x"_a = h.truth_row[0], "y"_a = h.truth_row[1], "theta"_a = h.truth_row[2],
                 "v"_a = h.truth_row[3], "w"_a = h.truth_row[4]);
  else
    d["truth"] = py::none();
  return d;
}

// N step runs stepped together; an ended one keeps its last observation and ignores actions.
class StepRuns {
 public:
  StepRuns(const std::vector<Scenario>& scenarios, const std::vector<std::string>& outs) {
    for (std::size_t i = 0; i < scenarios.size(); ++i)
      runs_.push_back(std::make_unique<StepRun>(scenarios[i], outs[i]));
  }

  void reset(const std::vector<Scenario>& scenarios) {
    if (scenarios.size() != runs_.size())
      throw py::value_error("reset: " + std::to_string(runs_.size()) + " scenarios expected");
    std::string error;
    {
      py::gil_scoped_release release;
      for (std::size_t i = 0; i < runs_.size() && error.empty(); ++i) try {
          runs_[i]->reset(scenarios[i]);
        } catch (const std::exception& e) {
          error = e.what();  // a scenario the run cannot be made of
        }
    }
    if (!error.empty()) throw py::value_error(error);
  }

  // actions: (N, 2) or (N, 4): v_cmd, w_cmd[, v_ref, w_ref].
  void step(py::array_t<double, py::array::c_style | py::array::forcecast> actions) {
    if (actions.ndim() != 2 || static_cast<std::size_t>(actions.shape(0)) != runs_.size() ||
        (actions.shape(1) != 2 && actions.shape(1) != 4))
      throw py::value_error("actions: expected shape (" + std::to_string(runs_.size()) +
                            ", 2) or (" + std::to_string(runs_.size()) + ", 4)");
    check_started();
    const auto a = actions.unchecked<2>();
    std::vector<std::array<double, 4>> rows(runs_.size());
    for (std::size_t i = 0; i < runs_.size(); ++i) {
      rows[i] = {a(i, 0), a(i, 1), a(i, 0), a(i, 1)};
      if (a.shape(1) == 4) rows[i][2] = a(i, 2), rows[i][3] = a(i, 3);
    }
    py::gil_scoped_release release;
    for (std::size_t i = 0; i < runs_.size(); ++i) {
      double r[4] = {rows[i][0], rows[i][1], rows[i][2], rows[i][3]};
      runs_[i]->send(r);
    }
    for (auto& r : runs_) r->wait();
  }

  // (obs (N, kObs), status names, infos)
  py::tuple observe() {
    check_started();
    py::array_t<double> obs({runs_.size(), kObs});
    auto o = obs.mutable_unchecked<2>();
    py::list infos;
    for (std::size_t i = 0; i < runs_.size(); ++i) {
      HandOver& h = runs_[i]->hand();
      const std::lock_guard lock(h.m);
      write_obs(h.input, o.mutable_data(i, 0));
      infos.append(info_of(h));
    }
    return py::make_tuple(obs, infos);
  }

  py::tuple limits(std::size_t i) const {
    const CommandLimits& l = runs_.at(i)->limits();
    return py::make_tuple(l.v_max, l.w_max);
  }

  void close() {
    py::gil_scoped_release release;
    for (auto& r : runs_) r->close();
  }

  bool started() const { return runs_.front()->started(); }

 private:
  void check_started() const {
    if (!started()) throw std::logic_error("reset() first: no episode has started");
  }

  std::vector<std::unique_ptr<StepRun>> runs_;
};

// A plugin hosted here, called with an observation: the actions it would compute in a run.
class HostedController {
 public:
  HostedController(const std::string& name, const ControllerParams& params, double T, double v_max,
                   double w_max)
      : c_(Controller::load(name)) {
    c_.configure(params, T, RobotLimits{v_max, w_max});
  }

  py::tuple compute(std::uint64_t n,
                    py::array_t<double, py::array::c_style | py::array::forcecast> obs) {
    if (obs.ndim() != 1 || static_cast<std::size_t>(obs.shape(0)) != kObs)
      throw py::value_error("obs: expected shape (" + std::to_string(kObs) + ",)");
    const double* o = obs.data();
    tl_controller_input in{};
    in.n = n;
    in.t = o[0], in.x = o[1], in.y = o[2], in.theta = o[3], in.v = o[4], in.w = o[5];
    std::copy(o + 6, o + 6 + TRACKLAB_REF_HORIZON, in.x_ref);
    std::copy(o + 6 + TRACKLAB_REF_HORIZON, o + kObs, in.y_ref);
    const tl_controller_output out = c_.compute(in);
    return py::make_tuple(out.v_cmd, out.w_cmd, out.v_ref, out.w_ref);
  }

 private:
  Controller c_;
};

}  // namespace

void bind_env(py::module_& m) {
  py::class_<HostedController>(m, "HostedController")
      .def(py::init<const std::string&, const ControllerParams&, double, double, double>(),
           "name"_a, "params"_a, "T"_a, "v_max"_a, "w_max"_a)
      .def("compute", &HostedController::compute, "n"_a, "obs"_a);
  m.attr("OBS_SIZE") = kObs;
  m.attr("REF_HORIZON") = TRACKLAB_REF_HORIZON;
  py::class_<StepRuns>(m, "StepRuns")
      .def(py::init<const std::vector<Scenario>&, const std::vector<std::string>&>(), "scenarios"_a,
           "outs"_a)
      .def("reset", &StepRuns::reset, "scenarios"_a)
      .def("step", &StepRuns::step, "actions"_a)
      .def("observe", &StepRuns::observe)
      .def("limits", &StepRuns::limits, "i"_a)
      .def("close", &StepRuns::close)
      .def_property_readonly("started", &StepRuns::started);
}

}  // namespace tracklab::python
