// tracklab tune's library: the objective parser, the penalty, and the search over a stand-in
// runner whose metrics are a known function of the gains (the minimum is where the equations put
// it), then over the Bullet robot on short runs.
#include "sim/batch/tune.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "sim/experiment/controller_plugin.hpp"
#include "sim/session/params_file.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab::session {
namespace {

namespace fs = std::filesystem;

const fs::path kSquare = fs::path(TRACKLAB_SOURCE_DIR) / "worlds" / "paper-square.yaml";

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Metrics from the point's controller.* values: ise.truth.e_x = (k3 - 0.4)^2 + (k4 - 0.6)^2 +
// 0.01 (+ the sample's world.floor_friction - 0.8, so random draws shift it); fails when
// k3 > fail_above. Counts the points it is given.
class FakeRunner : public PointRunner {
 public:
  double fail_above = 2;
  std::size_t points = 0, batches = 0;
  void run(const SweepSpec&, const std::vector<SweepPoint>& pts, const PointOptions&,
           const std::function<void(const SweepRow&)>& done) override {
    ++batches;
    for (const SweepPoint& p : pts) {
      ++points;
      double k3 = NAN, k4 = NAN, friction = 0.8;
      for (const auto& [k, v] : p.values) {
        if (k == "controller.k3") k3 = std::stod(v);
        if (k == "controller.k4") k4 = std::stod(v);
        if (k == "world.floor_friction") friction = std::stod(v);
      }
      SweepRow row;
      row.point = p;
      if (k3 > fail_above) {
        row.status = "failed";
        row.error = "diverged";
      } else {
        row.status = "complete";
        Metrics m;
        m.truth = ErrorIndices{};
        m.truth->ise.e_x = (k3 - 0.4) * (k3 - 0.4) + (k4 - 0.6) * (k4 - 0.6) + 0.01;
        m.truth->ise.e_y = friction - 0.8;
        row.metrics = flatten_metrics(m);
      }
      done(row);
    }
  }
};

TuneSpec quadratic_spec() {
  TuneSpec spec;
  spec.scenarios = {kSquare};
  spec.controller = "lacr";
  spec.params = {"k3", "k4"};
  spec.objective = "ise.truth.e_x";
  spec.budget = 20;
  return spec;
}

TEST(TuneObjective, ParsesWeightedSums) {
  const Objective o = parse_objective("ise.truth.e_x + ise.truth.e_y + 0.1*ise.truth.e_w");
  ASSERT_EQ(o.terms.size(), 3u);
  EXPECT_EQ(o.terms[0], (ObjectiveTerm{1, "ise.truth.e_x"}));
  EXPECT_EQ(o.terms[1], (ObjectiveTerm{1, "ise.truth.e_y"}));
  EXPECT_EQ(o.terms[2], (ObjectiveTerm{0.1, "ise.truth.e_w"}));
  const Objective n = parse_objective(" -2 * a.b - c +1e-3*d_e ");
  ASSERT_EQ(n.terms.size(), 3u);
  EXPECT_EQ(n.terms[0], (ObjectiveTerm{-2, "a.b"}));
  EXPECT_EQ(n.terms[1], (ObjectiveTerm{-1, "c"}));
  EXPECT_EQ(n.terms[2], (ObjectiveTerm{1e-3, "d_e"}));
  // -2*1 - 1*3 + 0.001*4 = -4.996; a missing name gives NaN.
  EXPECT_DOUBLE_EQ(evaluate(n, {{"a.b", 1}, {"c", 3}, {"d_e", 4}}), -2.0 * 1 - 3 + 1e-3 * 4);
  EXPECT_TRUE(std::isnan(evaluate(n, {{"a.b", 1}})));
}

TEST(TuneObjective, RefusesMalformedExpressions) {
  for (const char* bad :
       {"", "  ", "a +", "a b", "0.1 x", "2*", "a..b.", "+", "a + * b", "3", "a * 2", "nan*a"}) {
    EXPECT_THROW(parse_objective(bad), std::invalid_argument) << bad;
  }
}

TEST(TuneObjective, UnknownMetricListsTheValidOnes) {
  try {
    check_objective(parse_objective("ise.truth.e_x + ise.truth.e_z"));
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'ise.truth.e_z'"), std::string::npos) << m;
    EXPECT_NE(m.find("ise.odometry.e_w"), std::string::npos) << m;
  }
  EXPECT_NO_THROW(check_objective(parse_objective("ise.truth.e_x + 0.1*ise.odometry.e_w")));
}

TEST(TunePenalty, TenTimesTheWorstCompleteOne) {
  std::vector<Evaluation> h(3);
  h[0].objective = 1, h[0].status = "complete";
  h[1].objective = 3, h[1].status = "complete";
  h[2].objective = 1e6, h[2].status = "failed";  // penalties do not compound
  EXPECT_DOUBLE_EQ(failure_penalty(h), 30);
  EXPECT_DOUBLE_EQ(failure_penalty({}), 1e6);
  h.resize(1);
  h[0].objective = -2;
  EXPECT_DOUBLE_EQ(failure_penalty(h), 18);  // still above every complete value
}

TEST(Tune, FindsTheQuadraticsMinimumWithinBounds) {
  // BOBYQA's model is quadratic: on a quadratic it converges in a few steps past its 2n+1 = 5
  // interpolation points. Minimum 0.01 at (0.4, 0.6); the start (0.7, 0.3) gives 0.19.
  FakeRunner runner;
  const TuneResult r = tune(quadratic_spec(), {}, runner);
  ASSERT_FALSE(r.history.empty());
  EXPECT_LE(r.history.size(), 20u);
  EXPECT_EQ(runner.points, r.history.size());                       // no point run twice
  EXPECT_EQ(r.history[0].values, (std::vector<double>{0.7, 0.3}));  // the plugin's defaults
  EXPECT_NEAR(r.history[0].objective, 0.19, 1e-12);
  EXPECT_LT(r.history[r.best].objective, 0.01 + 1e-4);
  EXPECT_NEAR(r.history[r.best].values[0], 0.4, 0.01);
  EXPECT_NEAR(r.history[r.best].values[1], 0.6, 0.01);
  for (const Evaluation& e : r.history)
    for (double v : e.values) {
      EXPECT_GT(v, 0);  // (0, 1) open at both ends
      EXPECT_LT(v, 1);
    }
}

TEST(Tune, GlobalMethodsStayInBoundsAndImprove) {
  for (const char* algorithm : {"direct-l", "crs2", "isres", "sbplx", "direct-l+bobyqa"}) {
    FakeRunner runner;
    TuneSpec spec = quadratic_spec();
    spec.algorithm = algorithm;
    spec.budget = 40;
    const TuneResult r = tune(spec, {}, runner);
    EXPECT_LE(r.history.size(), 40u) << algorithm;
    // Every method, given 40 points in a 2-D box, gets within a tenth of the start's excess.
    EXPECT_LT(r.history[r.best].objective, 0.01 + 0.018) << algorithm;
    for (const Evaluation& e : r.history)
      for (std::size_t i = 0; i < e.values.size(); ++i) {
        EXPECT_GE(e.values[i], r.params[i].lo) << algorithm;
        EXPECT_LE(e.values[i], r.params[i].hi) << algorithm;
        EXPECT_GT(e.values[i], 0) << algorithm;
        EXPECT_LT(e.values[i], 1) << algorithm;
      }
  }
}

TEST(Tune, StochasticMethodsRepeatForOneSeed) {
  // CRS2 and ISRES draw from NLopt's generator, seeded from spec.seed before each search.
  for (const char* algorithm : {"crs2", "isres"}) {
    TuneSpec spec = quadratic_spec();
    spec.algorithm = algorithm;
    spec.budget = 25;
    FakeRunner r1, r2, r3;
    const TuneResult a = tune(spec, {}, r1), b = tune(spec, {}, r2);
    ASSERT_EQ(a.history.size(), b.history.size()) << algorithm;
    for (std::size_t i = 0; i < a.history.size(); ++i)
      EXPECT_EQ(a.history[i].values, b.history[i].values) << algorithm << " evaluation " << i;
    spec.seed = 2;  // another seed, another search
    const TuneResult c = tune(spec, {}, r3);
    bool differs = false;
    for (std::size_t i = 1; i < std::min(a.history.size(), c.history.size()); ++i)
      differs = differs || a.history[i].values != c.history[i].values;
    EXPECT_TRUE(differs) << algorithm;
  }
}

TEST(Tune, FailedEvaluationsArePenalisedNotFatal) {
  FakeRunner runner;
  runner.fail_above = 0.75;  // just above the start's k3 = 0.7: the search will step over it
  TuneSpec spec = quadratic_spec();
  spec.algorithm = "direct-l";  // samples the whole box, so it meets the failing region
  spec.budget = 25;
  const TuneResult r = tune(spec, {}, runner);
  EXPECT_EQ(r.history.size(), 25u);
  std::size_t failed = 0;
  for (const Evaluation& e : r.history) {
    if (e.status != "failed") continue;
    ++failed;
    EXPECT_EQ(e.error, "diverged");
    EXPECT_GT(e.objective, 0.19);  // at least 10x the worst complete one, which is > 0.01
  }
  EXPECT_GT(failed, 0u);
  EXPECT_EQ(r.history[r.best].status, "complete");
  EXPECT_LE(r.history[r.best].values[0], 0.75);
}

TEST(Tune, RobustnessSamplesAggregateByMeanOrMax) {
  // Friction drawn uniform in [0.7, 0.9): e_y = friction - 0.8 per sample; the objective
  // e_x + e_y averages the draws (mean) or takes the worst (max), at the same draws every time.
  for (Aggregate aggregate : {Aggregate::mean, Aggregate::max}) {
    FakeRunner runner;
    TuneSpec spec = quadratic_spec();
    spec.objective = "ise.truth.e_x + ise.truth.e_y";
    spec.random = {RandomAxis{"world.floor_friction", RandomAxis::Dist::uniform, 0.7, 0.9}};
    spec.samples = 4;
    spec.budget = 3;
    spec.aggregate = aggregate;
    const TuneResult r = tune(spec, {}, runner);
    ASSERT_EQ(r.history.size(), 3u);
    EXPECT_EQ(runner.batches, 3u);  // one batch of 4 points per evaluation
    EXPECT_EQ(runner.points, 12u);
    SweepSpec robust;
    robust.random = spec.random;
    robust.samples = 4;
    double mean = 0, worst = -1;
    for (const SweepPoint& p : expand(robust)) {
      const double d = std::stod(p.values.at(0).second) - 0.8;
      mean += d / 4, worst = std::max(worst, d);
    }
    const double start = 0.19 + (aggregate == Aggregate::mean ? mean : worst);
    EXPECT_NEAR(r.history[0].objective, start, 1e-12);
  }
}

TEST(Tune, RefusesBadInputBeforeAnyRun) {
  const auto refused = [](TuneSpec spec, const std::string& needle) {
    FakeRunner runner;
    try {
      tune(spec, {}, runner);
      ADD_FAILURE() << "no throw for " << needle;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
    EXPECT_EQ(runner.points, 0u) << needle;
  };
  TuneSpec s = quadratic_spec();
  s.params = {"k3", "k9"};
  refused(s, "no parameter 'k9'");
  s.params = {"k3", "ref_estimate"};
  refused(s, "ref_estimate is a choice");
  s = quadratic_spec();
  s.algorithm = "newton";
  refused(s, "--algorithm newton");
  s = quadratic_spec();
  s.budget = 0;
  refused(s, "--budget 0");
  s = quadratic_spec();
  s.objective = "ise.truth.e_x + ise.truth.e_q";
  refused(s, "unknown metric 'ise.truth.e_q'");
  s = quadratic_spec();
  s.params = {"k3", "k3"};
  refused(s, "given twice");
}

TEST(Tune, WritesTunedYamlThatParamsReadsBackExactly) {
  test::TempDir dir("tune");
  FakeRunner runner;
  TuneOptions options;
  options.out_dir = dir.path();
  const TuneResult r = tune(quadratic_spec(), options, runner);
  EXPECT_TRUE(fs::exists(dir / "history.csv"));
  EXPECT_TRUE(fs::exists(dir / "convergence.png"));
  EXPECT_TRUE(fs::exists(dir / "convergence.svg"));
  const ParamsFile p = load_params_file(dir / "tuned.yaml");
  EXPECT_EQ(p.controller, "lacr");
  ASSERT_EQ(p.values.size(), 2u);
  EXPECT_EQ(p.values[0].first, "k3");
  EXPECT_EQ(std::stod(p.values[0].second), r.history[r.best].values[0]);  // bit for bit
  EXPECT_EQ(std::stod(p.values[1].second), r.history[r.best].values[1]);
  // history.csv: a header and one row per evaluation.
  const std::string h = read(dir / "history.csv");
  EXPECT_EQ(h.substr(0, h.find('\n')), "index,k3,k4,objective,status,error,ise.truth.e_x");
  EXPECT_EQ(std::count(h.begin(), h.end(), '\n'), static_cast<long>(r.history.size() + 1));
}

TEST(TuneOnTheRobot, ImprovesOnTheDefaultsDeterministically) {
  // The first 15 s of the paper's square (~0.2 s a run): a side and the first corner, so the
  // heading and angular gains matter as well as k_x (on a straight side alone they do not).
  TuneSpec spec;
  spec.scenarios = {kSquare};
  spec.set = {"duration=15"};
  spec.controller = "lacr";
  spec.params = {"k_x", "k_theta", "k3", "k4"};
  spec.objective = "ise.truth.e_x + ise.truth.e_y + 0.1*ise.truth.e_w";
  spec.budget = 11;
  test::TempDir a("tune_a"), b("tune_b");
  const auto run = [&](const fs::path& out, unsigned jobs) {
    TuneOptions options;
    options.out_dir = out;
    options.plots = false;
    const auto runner = make_thread_runner(jobs);
    return tune(spec, options, *runner);
  };
  const TuneResult r = run(a.path(), 1);
  ASSERT_EQ(r.history[0].status, "complete") << r.history[0].error;
  // The first evaluation is the plugin's defaults: k_x = k_theta = 0.9 (the shared kinematic
  // layer), k3 0.7, k4 0.3.
  EXPECT_EQ(r.history[0].values, (std::vector<double>{0.9, 0.9, 0.7, 0.3}));
  EXPECT_LT(r.history[r.best].objective, r.history[0].objective);
  for (const Evaluation& e : r.history)
    for (std::size_t i = 0; i < e.values.size(); ++i) {
      EXPECT_GE(e.values[i], r.params[i].lo);
      EXPECT_LE(e.values[i], r.params[i].hi);
    }
  // The same seed, another thread count: the same function, the same search.
  run(b.path(), 2);
  EXPECT_EQ(read(a / "history.csv"), read(b / "history.csv"));
  EXPECT_EQ(read(a / "tuned.yaml"), read(b / "tuned.yaml"));
}

TEST(ParamsFile, ReadsNestedAndDottedAndRefusesOtherKeys) {
  test::TempDir dir("params");
  std::ofstream(dir / "a.yaml") << "controller:\n  name: lacr\n  k3: 0.71\ntune:\n  value: 1\n";
  const ParamsFile a = load_params_file(dir / "a.yaml");
  EXPECT_EQ(a.controller, "lacr");
  EXPECT_EQ(params_overrides(a), (std::vector<std::string>{"controller.k3=0.71"}));
  EXPECT_NO_THROW(check_params_controller(a, "lacr"));
  EXPECT_THROW(check_params_controller(a, "pi"), std::runtime_error);
  std::ofstream(dir / "b.yaml") << "controller.name: pi\ncontroller.k_x: 0.8\n";
  EXPECT_EQ(params_overrides(load_params_file(dir / "b.yaml")),
            (std::vector<std::string>{"controller.k_x=0.8"}));
  std::ofstream(dir / "c.yaml") << "controller:\n  k3: 0.7\n";
  EXPECT_THROW(load_params_file(dir / "c.yaml"), std::runtime_error);  // no name
  std::ofstream(dir / "d.yaml") << "controller:\n  name: lacr\nT: 0.2\n";
  try {
    load_params_file(dir / "d.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("d.yaml:3: T: unknown key"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace tracklab::session
