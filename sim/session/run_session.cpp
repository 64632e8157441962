#include "sim/session/run_session.hpp"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "sim/core/angle.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/core/format.hpp"
#include "sim/core/yaml_keys.hpp"
#include "sim/robot/profile.hpp"
#include "sim/session/backends.hpp"
#include "sim/session/recording.hpp"
#include "sim/session/run_notes.hpp"

namespace tracklab::session {

namespace fs = std::filesystem;

namespace {

// The FOPDT models a controller may declare as parameters, from an identify YAML or the profile,
// and the profile's acceleration limits (accel_v, accel_w).
void fill_models(Scenario& s, const Controller& controller,
                 const std::optional<fs::path>& models_file) {
  const auto [lin, ang] = load_models(s, models_file);
  const FirmwareParams fw = load_robot_profile(s).firmware;  // lacr's rate_limit: its accels
  const std::pair<const char*, double> values[] = {{"k_v", lin.k},
                                                   {"tau_v", lin.tau},
                                                   {"t0_v", lin.t0},
                                                   {"k_w", ang.k},
                                                   {"tau_w", ang.tau},
                                                   {"t0_w", ang.t0},
                                                   {"accel_v", fw.trans_accel},
                                                   {"accel_w", fw.rot_accel}};
  for (const auto& [name, value] : values) {
    bool declared = false;
    for (const auto& p : controller.params()) declared |= p.name == name;
    // An explicit controller.<name> in the scenario wins over the model file and the profile.
    if (declared && !s.controller.params.count(name))
      s.controller.params[name] = format_number(value);
  }
}

// The caps, the fence and the deadline of a run, each at its backend's default unless set.
// Checked against the connected robot before its motors are enabled.
void configure_safety(PreparedRun& run, const SafetyOptions& o) {
  const Scenario& s = run.scenario;
  const bool real = backend_kind(s.backend).real_robot;
  CommandLimits caps = s.limits;
  caps.soft_start = o.soft_start.value_or(real ? 1.0 : 0.0);
  check_limits(caps, run.backend->limits());
  run.config.limits = effective_limits(caps, run.backend->limits());
  if (o.fence && o.no_fence) throw std::runtime_error("--fence: a box or none, not both");
  if (o.fence)
    run.config.fence = o.fence;
  else if (real && !o.no_fence)
    run.config.fence = fence_around(*run.reference, s.duration, s.T, 1.0);
  if (run.config.fence &&
      !run.config.fence->contains(run.config.start_pose.x, run.config.start_pose.y))
    throw std::runtime_error("--fence " + format_fence(*run.config.fence) +
                             ": the robot starts outside it, at (" +
                             format_number(run.config.start_pose.x) + ", " +
                             format_number(run.config.start_pose.y) + ")");
  if (o.deadline && !(*o.deadline > 0))
    throw std::runtime_error("--deadline: expected a number > 0 s");
  if (o.deadline_misses < 1) throw std::runtime_error("--deadline-misses: expected at least 1");
  run.config.deadline = o.deadline.value_or(s.T);
  run.config.deadline_misses = o.deadline_misses;
  run.config.deadline_stops = o.deadline_stops.value_or(real);
}

}  // namespace

std::pair<RobotProfile::Fopdt, RobotProfile::Fopdt> load_models(
    const Scenario& s, const std::optional<fs::path>& models_file) {
  RobotProfile::Fopdt lin, ang;
  if (models_file) {
    const std::optional<std::string> text = read_yaml_file(*models_file);
    if (!text) throw std::runtime_error(models_file->string() + ": cannot read the models file");
    YAML::Node root;
    try {
      root = load_yaml(*text, models_file->string());
    } catch (const YAML::Exception& e) {
      throw std::runtime_error(models_file->string() + ": " + e.what());
    }
    auto read = [&](const char* channel, RobotProfile::Fopdt& m) {
      const YAML::Node n = root[channel];
      if (!n || !n.IsMap())
        throw std::runtime_error(models_file->string() + ": " + channel +
                                 ": expected a map {k, tau, t0}");
      for (auto [key, dst] : {std::pair{"k", &m.k}, {"tau", &m.tau}, {"t0", &m.t0}}) {
        try {
          *dst = n[key].as<double>();
        } catch (const YAML::Exception&) {
          throw std::runtime_error(models_file->string() + ": " + channel + "." + key +
                                   ": expected a number");
        }
      }
    };
    read("linear", lin);
    read("angular", ang);
  } else {
    const RobotProfile profile = load_robot_profile(s);  // with robot.models.* overrides
    lin = profile.linear, ang = profile.angular;
  }
  return {lin, ang};
}

std::string set_number(const std::string& key, double value) {
  return key + "=" + format_number(value);
}

PreparedRun prepare_run(const Scenario& scenario, const std::optional<fs::path>& models,
                        const BackendOptions& backend_options, bool drop_undeclared,
                        const ControllerFactory& factory) {
  PreparedRun run;
  run.scenario = scenario;
  Scenario& s = run.scenario;
  run.reference = make_trajectory(s.trajectory.name, s.trajectory.params);
  run.controller = std::make_unique<Controller>(factory ? factory(s.controller.name)
                                                        : Controller::load(s.controller.name));
  if (drop_undeclared)
    std::erase_if(s.controller.params, [&](const auto& kv) {
      for (const auto& p : run.controller->params())
        if (p.name == kv.first) return false;
      return true;
    });
  fill_models(s, *run.controller, models);

  // The robot starts on the first reference point, facing along the reference, unless offset.
  const Eigen::Vector2d p0 = run.reference->position(0);
  run.config.start_pose =
      compose({p0.x(), p0.y(), run.reference->initial_heading()}, s.initial_offset);
  run.config.T = s.T;
  run.config.duration = s.duration;
  run.config.horizon = s.controller.horizon;
  run.config.pose_source = s.pose_source;

  // What needs no robot is checked before one is connected (and its motors enabled).
  run.controller->resolve(s.controller.params);
  if (s.pose_source == PoseSource::truth && !backend_kind(s.backend).ground_truth)
    throw std::runtime_error("pose_source: truth needs the simulated backend; '" + s.backend +
                             "' has no ground truth");
  BackendOptions plant = backend_options;  // --models FILE is the model backend's plant too
  if (!plant.models) plant.models = models;
  run.backend = make_backend(s, run.config.start_pose, plant);
  check_period(*run.backend, s.T);
  configure_safety(run, backend_options.safety);
  run.controller->configure(s.controller.params, s.T,
                            capped(run.backend->limits(), run.config.limits));
  run.provenance = provenance_yaml(run, backend_options);
  s.controller.params.clear();
  for (const auto& [name, value] : run.controller->resolved_params())
    s.controller.params[name] = value;
  return run;
}

FolderLock prepare_output_dir(const fs::path& out_dir) {
  std::error_code ec;
  // A link would put the outputs (and a rerun's deletions) in a folder that is not the one named:
  // `--out` on a link to /etc wrote /etc/log.csv.
  std::string named = out_dir.string();
  while (named.size() > 1 && named.back() == '/') named.pop_back();
  if (fs::is_symlink(fs::symlink_status(named, ec)))
    throw std::runtime_error(out_dir.string() + ": the output folder is a symbolic link (to " +
                             fs::read_symlink(named, ec).string() + "); give the folder itself");
  fs::create_directories(out_dir, ec);
  if (ec)
    throw std::runtime_error(out_dir.string() +
                             ": cannot create the output folder: " + ec.message());
  if (!fs::is_directory(out_dir)) throw std::runtime_error(out_dir.string() + ": not a folder");
  if (::access(out_dir.c_str(), W_OK) != 0)
    throw std::runtime_error(out_dir.string() + ": the output folder is not writable");
  return FolderLock(out_dir);
}

std::vector<RunOutcome> execute_runs(const std::vector<PreparedRun*>& runs,
                                     const std::vector<fs::path>& out_dirs, Recording* recording,
                                     const RunControl& control) {
  std::vector<FolderLock> locks;  // until every file is in place
  for (const fs::path& dir : out_dirs)
    if (!dir.empty()) locks.push_back(prepare_output_dir(dir));
  std::vector<std::unique_ptr<TrackingRun>> loops;
  for (PreparedRun* r : runs)
    loops.push_back(
        std::make_unique<TrackingRun>(*r->backend, *r->controller, *r->reference, r->config));
  // Every check has passed (the run's in prepare_run, the folders' and the loops' here): the
  // motors are enabled last, just before the logs open and the first period. A robot that
  // cannot be enabled leaves every other one stopped.
  try {
    for (PreparedRun* r : runs) r->backend->activate();
  } catch (const std::exception& e) {
    std::string why = e.what();
    for (PreparedRun* r : runs) {
      r->backend->stop();
      if (!r->backend->stop_error().empty()) why += " (" + r->backend->stop_error() + ")";
    }
    throw std::runtime_error(why);
  }
  std::vector<RunOutcome> outcomes(runs.size());
  std::vector<std::unique_ptr<AtomicFile>> logs(runs.size());
  for (std::size_t i = 0; i < runs.size() && i < out_dirs.size(); ++i) {
    if (out_dirs[i].empty()) continue;
    logs[i] = std::make_unique<AtomicFile>(out_dirs[i] / "log.csv");
    logs[i]->write(log_csv_header());
    logs[i]->write("\n");
  }
  const bool shared_advance = recording && recording->captures();
  {
    const double total = runs.empty() ? 0 : runs.front()->config.duration;
    auto running = [&] {
      for (const auto& l : loops)
        if (!l->done()) return true;
      return false;
    };
    // Anything thrown here (a full disk, the recorder) ends every run the same way a backend
    // error would: robots stopped, logs kept.
    auto fail_all = [&](const std::string& why) {
      for (auto& l : loops)
        if (!l->done()) l->fail(why);
    };
    while (running()) try {
        if (control.stop.stop_requested()) {
          for (auto& l : loops) l->interrupt();
          if (control.honoured) control.honoured();
          break;
        }
        for (std::size_t i = 0; i < loops.size(); ++i) {
          if (loops[i]->done()) continue;
          if (auto row = loops[i]->step()) {
            outcomes[i].last_t = row->t;
            if (logs[i]) logs[i]->write(format_log_row(*row) + "\n");
            if (recording) recording->on_row(i, *row);
            if (control.progress) control.progress(row->t, total);
          }
        }
        if (!shared_advance) {
          for (auto& l : loops) l->advance();
          continue;
        }
        if (!running()) break;  // the last period ends the run: no time passes after it
        recording->advance(runs.front()->config.T);
      } catch (const std::exception& e) {
        fail_all(e.what());
      }
  }
  std::string write_errors;  // one run's files failing must not cost the others theirs
  for (std::size_t i = 0; i < runs.size(); ++i) {
    outcomes[i].status = loops[i]->status();
    outcomes[i].error = loops[i]->error();
    outcomes[i].metrics = loops[i]->metrics();
    outcomes[i].stop_error = runs[i]->backend->stop_error();
    if (!logs[i]) continue;
    try {
      logs[i]->commit();
      write_file_atomically(out_dirs[i] / "metrics.json", metrics_to_json(outcomes[i].metrics));
      write_file_atomically(out_dirs[i] / "run.yaml",
                            to_yaml(runs[i]->scenario) + runs[i]->provenance);
    } catch (const std::exception& e) {
      write_errors += std::string(write_errors.empty() ? "" : "; ") + e.what();
    }
  }
  if (!write_errors.empty()) throw OutputError(write_errors, std::move(outcomes));
  return outcomes;
}

}  // namespace tracklab::session
