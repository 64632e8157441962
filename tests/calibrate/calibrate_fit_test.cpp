// The fit against "real" robots: `serve --lockstep` in-process with a perturbed copy of the
// shipped profile, recorded through the ARCOS client; calibrate is given the nominal profile.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "sim/calibrate/fit.hpp"
#include "sim/calibrate/plan.hpp"
#include "sim/calibrate/replay.hpp"
#include "tests/calibrate/served_robot.hpp"
#include "tests/support/expect_error.hpp"
#include "tests/support/profile_copy.hpp"

namespace tracklab::calibrate {
namespace {

// About 20 s: linear and turn-in-place steps, a stop-and-go burst and an arc: every firmware
// channel the tests perturb, each moved and rested.
const char* kShortPlan = R"(name: short
period: 0.1
segments:
  - {type: rest, duration: 0.5}
  - {type: step, v: 0.3, hold: 2, rest: 1}
  - {type: step, w: 1.0, hold: 1.5, rest: 1}
  - {type: stop_and_go, v: 0.4, go: 1.0, stop: 1.0, repeat: 1}
  - {type: arc, v: 0.2, w: 0.6, hold: 2, rest: 1}
)";

// Held out: a small square and steps of other amplitudes, never in the fit.
const char* kValidationPlan = R"(name: validation
period: 0.1
segments:
  - {type: square, side: 0.4, v: 0.25, w: 0.8, direction: ccw, rest: 0.3}
  - {type: step, v: 0.15, hold: 1.5, rest: 1}
  - {type: step, w: -0.7, hold: 1.5, rest: 1}
)";

// Straight lines only: nothing turns, so nothing tells the rotational channel.
const char* kLinearPlan = R"(name: linear
period: 0.1
segments:
  - {type: step, v: 0.3, hold: 2, rest: 1}
  - {type: stop_and_go, v: 0.4, go: 1.0, stop: 1.0, repeat: 1}
)";

std::vector<ParamSpec> specs(const std::vector<std::string>& keys) {
  std::string list;
  for (const auto& k : keys) list += (list.empty() ? "" : ",") + k;
  return parse_params(list);
}

const std::vector<std::string> kFirmwareKeys = {"firmware.trans_latency", "firmware.rot_latency",
                                                "firmware.trans_accel",   "firmware.trans_decel",
                                                "firmware.rot_accel",     "firmware.rot_decel"};

// The shipped profile with each (key, value) of `changes` set: the "real" robot's profile.
std::filesystem::path perturbed(test::ProfileCopy& copy,
                                const std::vector<std::pair<std::string, std::string>>& changes) {
  std::string text = test::ProfileCopy::shipped();
  for (const auto& [key, value] : changes) {
    const auto at = text.find("  " + key + ": ");
    if (at == std::string::npos) throw std::runtime_error("no key " + key);
    const auto start = at + key.size() + 4;
    const auto end = text.find_first_of(" \n", start);
    text.replace(start, end - start, value);
  }
  return copy.write(text);
}

double number_of(const RobotProfile& p, const std::string& key) {
  if (key == "firmware.trans_latency") return p.firmware.trans_latency;
  if (key == "firmware.rot_latency") return p.firmware.rot_latency;
  if (key == "firmware.trans_accel") return p.firmware.trans_accel;
  if (key == "firmware.trans_decel") return p.firmware.trans_decel;
  if (key == "firmware.rot_accel") return p.firmware.rot_accel;
  if (key == "firmware.rot_decel") return p.firmware.rot_decel;
  throw std::runtime_error("no key " + key);
}

const ParamResult& result(const FitResult& r, const std::string& key) {
  for (const ParamResult& p : r.params)
    if (p.spec.key == key) return p;
  throw std::runtime_error("no result for " + key);
}

// Fits the firmware keys of the nominal profile to a short log of the robot `changes` makes,
// validates on a held-out log, and checks each parameter against the robot's true value: the
// stated tolerances (latencies within 10 ms, accelerations within 5 %), and the validation
// gap at least 3x smaller than the nominal profile's.
void expect_recovered(const std::vector<std::pair<std::string, std::string>>& changes) {
  test::ProfileCopy copy("tracklab_calib");
  const RobotProfile truth = load_profile(perturbed(copy, changes));
  const RobotProfile nominal = load_profile(test::kShippedProfile);
  std::vector<CommandLog> fit_logs, held_out;
  {
    test::ServedRobot robot(truth.file);
    fit_logs.push_back(robot.record(parse_plan(kShortPlan, "short")));
    held_out.push_back(robot.record(parse_plan(kValidationPlan, "validation")));
  }
  FitOptions o;
  o.params = specs(kFirmwareKeys);
  o.bullet_evaluations = 15;
  const FitResult r = fit(nominal, fit_logs, held_out, o);
  for (const std::string& key : kFirmwareKeys) {
    const ParamResult& p = result(r, key);
    const double want = number_of(truth, key);
    EXPECT_TRUE(p.identifiable) << key << ": " << p.why;
    if (p.spec.unit == std::string("s"))
      EXPECT_NEAR(p.fitted, want, 0.010) << key;
    else
      EXPECT_NEAR(p.fitted / want, 1, 0.05) << key;
    EXPECT_GT(p.se, 0) << key;
    std::printf("%-24s nominal %.4f truth %.4f fitted %.4f SE %.2g\n", key.c_str(), p.nominal, want,
                p.fitted, p.se);
  }
  ASSERT_EQ(r.logs.size(), 2u);
  const LogFit& v = r.logs[1];
  EXPECT_TRUE(v.validation);
  std::printf(
      "validation gap: position %.4f -> %.4f m, heading %.4f -> %.4f rad, v %.4f -> %.4f, "
      "w %.4f -> %.4f\n",
      v.before.position, v.after.position, v.before.heading, v.after.heading, v.before.v, v.after.v,
      v.before.w, v.after.w);
  EXPECT_LE(3 * v.after.position, v.before.position);
  EXPECT_LE(3 * v.after.heading, v.before.heading);
  EXPECT_LE(3 * v.after.v, v.before.v);
  EXPECT_LE(3 * v.after.w, v.before.w);
  // The fit log's own gap shrinks as much.
  EXPECT_LE(3 * r.logs[0].after.position, r.logs[0].before.position);
  EXPECT_LE(3 * r.logs[0].after.w, r.logs[0].before.w);
}

TEST(CalibrateFit, SlowerLinearLinkFasterTurnsAndSofterBrakesAreRecovered) {
  expect_recovered({{"trans_latency", "0.09"},
                    {"rot_latency", "0.17"},
                    {"trans_accel", "0.36"},
                    {"rot_decel", "1.4"}});
}

TEST(CalibrateFit, AnotherFirmwaresLatenciesAndAccelerationsAreRecovered) {
  expect_recovered({{"trans_latency", "0.02"},
                    {"rot_latency", "0.28"},
                    {"trans_decel", "0.24"},
                    {"rot_accel", "2.2"}});
}

TEST(CalibrateFit, AChannelThePlanDoesNotExciteIsReportedUnidentifiableAndLeftAtItsPrior) {
  test::ProfileCopy copy("tracklab_calib");
  const RobotProfile truth =
      load_profile(perturbed(copy, {{"trans_latency", "0.09"}, {"rot_latency", "0.1"}}));
  const RobotProfile nominal = load_profile(test::kShippedProfile);
  std::vector<CommandLog> logs;
  {
    test::ServedRobot robot(truth.file);
    logs.push_back(robot.record(parse_plan(kLinearPlan, "linear")));
  }
  FitOptions o;
  o.params = specs({"firmware.trans_latency", "firmware.rot_latency", "firmware.rot_accel"});
  o.bullet_stage = false;
  const FitResult r = fit(nominal, logs, {}, o);
  // Nothing in a straight line depends on the rotational channel: its keys are not fitted.
  for (const char* key : {"firmware.rot_latency", "firmware.rot_accel"}) {
    const ParamResult& p = result(r, key);
    EXPECT_FALSE(p.identifiable) << key;
    EXPECT_NE(p.why.find("not excited"), std::string::npos) << p.why;
    EXPECT_EQ(p.fitted, p.nominal) << key;
  }
  EXPECT_EQ(r.profile.firmware.rot_latency, nominal.firmware.rot_latency);
  EXPECT_EQ(r.profile.firmware.rot_accel, nominal.firmware.rot_accel);
  const ParamResult& t = result(r, "firmware.trans_latency");
  EXPECT_TRUE(t.identifiable) << t.why;
  EXPECT_NEAR(t.fitted, 0.09, 0.010);
}

TEST(CalibrateFit, TheFitIsTheSameToTheBitOnOneThreadOrThree) {
  test::ProfileCopy copy("tracklab_calib");
  const RobotProfile truth =
      load_profile(perturbed(copy, {{"trans_latency", "0.09"}, {"trans_decel", "0.24"}}));
  const RobotProfile nominal = load_profile(test::kShippedProfile);
  std::vector<CommandLog> logs;
  {
    test::ServedRobot robot(truth.file);
    logs.push_back(robot.record(parse_plan(kLinearPlan, "linear")));
  }
  FitOptions o;
  o.params = specs({"firmware.trans_latency", "firmware.trans_accel", "firmware.trans_decel"});
  o.firmware_evaluations = 60;
  o.bullet_evaluations = 8;
  o.jobs = 1;
  const FitResult one = fit(nominal, logs, {}, o);
  o.jobs = 3;
  const FitResult three = fit(nominal, logs, {}, o);
  ASSERT_EQ(one.params.size(), three.params.size());
  for (std::size_t i = 0; i < one.params.size(); ++i) {
    EXPECT_EQ(one.params[i].fitted, three.params[i].fitted) << one.params[i].spec.key;
    EXPECT_EQ(one.params[i].se, three.params[i].se) << one.params[i].spec.key;
  }
  EXPECT_EQ(one.evaluations_firmware, three.evaluations_firmware);
  EXPECT_EQ(one.evaluations_bullet, three.evaluations_bullet);
  EXPECT_EQ(one.correlation, three.correlation);
  EXPECT_EQ(one.logs[0].after.position, three.logs[0].after.position);
  EXPECT_EQ(one.logs[0].rms_after, three.logs[0].rms_after);
}

TEST(CalibrateFit, ALogOfTheRobotAtRestIsRefused) {
  const RobotProfile nominal = load_profile(test::kShippedProfile);
  std::vector<CommandLog> logs;
  {
    test::ServedRobot robot(nominal.file);
    logs.push_back(robot.record(
        parse_plan("name: rest\nperiod: 0.1\nsegments:\n  - {type: rest, duration: 3}\n", "rest")));
  }
  logs[0].file = "rest/excite.csv";
  FitOptions o;
  o.params = parse_params("default");
  test::expect_error([&] { fit(nominal, logs, {}, o); },
                     {"rest/excite.csv", "the robot is at rest in this log"});
}

TEST(CalibrateFit, AReplayOfTheNominalRobotReproducesItsServedLog) {
  test::ProfileCopy copy("tracklab_calib");
  const auto file = copy.write(test::ProfileCopy::shipped());
  test::ServedRobot robot(file);
  const CommandLog log = robot.record(parse_plan(kShortPlan, "short"));
  const RobotProfile p = load_profile(file);
  // The served robot in lockstep is the direct simulation, and the log holds the commands as the
  // wire carried them: the replay is the recording, to the bit.
  const Gap g = sim_to_real_gap(log, replay(p, log, Plant::bullet));
  EXPECT_EQ(g.position, 0);
  EXPECT_EQ(g.heading, 0);
  EXPECT_EQ(g.v, 0);
  EXPECT_EQ(g.w, 0);
  // The fast plant (no body, no slip) stays within a few report steps of it.
  const Gap f = sim_to_real_gap(log, replay(p, log, Plant::firmware));
  EXPECT_LT(f.position, 0.005);
  EXPECT_LT(f.v, 0.005);
  EXPECT_LT(f.w, 0.01);
  EXPECT_GT(f.position + f.v + f.w, 0);  // and it is another plant
}

}  // namespace
}  // namespace tracklab::calibrate
