// Sweep specs: flags and spec files parsed, refused with the key or line named, written back
// bit for bit, and expanded in a stated order with draws that depend on nothing but
// (seed, sample, key): every grid point and controller meets the same random robots. Expected
// values are worked by hand in the comments.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "sim/batch/sweep_spec.hpp"

namespace tracklab::session {
namespace {

namespace fs = std::filesystem;
using Values = std::vector<std::string>;

// The message of what `f` throws as E, or a failure when it throws nothing.
template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "nothing thrown";
  return "";
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

double number(const std::string& s) {
  return std::stod(s);
}

class SweepSpecFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ = (fs::temp_directory_path() / "tracklab_sweep_XXXXXX").string();
    ASSERT_NE(::mkdtemp(templ.data()), nullptr);
    dir_ = templ;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& text, const std::string& name = "sweep.yaml") {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return dir_ / name;
  }
  std::string load_error(const std::string& text) {
    const fs::path p = write(text);
    return error_of<std::runtime_error>([&] { load_sweep_spec(p); });
  }
  fs::path dir_;
};

// ---- Grid flags ------------------------------------------------------------------------------

TEST(ParseGrid, RangeGivesNEvenlySpacedValuesInclusive) {
  // LO + k (HI - LO) / (N - 1), k = 0..4: step 0.25.
  EXPECT_EQ(parse_grid("controller.k_x=0:1:5"),
            (GridAxis{"controller.k_x", {"0", "0.25", "0.5", "0.75", "1"}}));
  // Step 0.1: k / 10 rounded once is the double nearest 0.k, written as "0.k".
  EXPECT_EQ(parse_grid("k=0:1:11").values,
            (Values{"0", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9", "1"}));
  EXPECT_EQ(parse_grid("k=-1:1:3").values, (Values{"-1", "0", "1"}));
  // 0.2 + 0.8 * 2 / 4 computes 0.6000000000000001, one ulp from 0.6: written as 0.6.
  EXPECT_EQ(parse_grid("k=0.2:1:5").values, (Values{"0.2", "0.4", "0.6", "0.8", "1"}));
  // -1 + 2 * 11 / 20 computes 0.10000000000000009 (the rounding of -1 + 1.1): written as 0.1;
  // and -0.1 + (0.2 - -0.1) / 3 leaves 1.4e-17 where 0 was meant.
  EXPECT_EQ(parse_grid("k=-1:1:21").values[11], "0.1");
  EXPECT_EQ(parse_grid("k=-0.1:0.2:4").values, (Values{"-0.1", "0", "0.1", "0.2"}));
  // No decimal of <= 12 digits within 4 ulps: 1/3 and 2/3 keep every digit.
  EXPECT_EQ(parse_grid("k=0:1:4").values,
            (Values{"0", "0.3333333333333333", "0.6666666666666666", "1"}));
  EXPECT_EQ(parse_grid(" k = 0.5 : 2.5 : 2 ").values, (Values{"0.5", "2.5"}));
  EXPECT_EQ(parse_grid("k=2:2:1").values, (Values{"2"}));  // N = 1 gives LO
  EXPECT_EQ(parse_grid("k=0:5:1").values, (Values{"0"}));
}

TEST(ParseGrid, ListKeepsTextAndWritesNumbersShortest) {
  EXPECT_EQ(parse_grid("trajectory.name=square,circle"),
            (GridAxis{"trajectory.name", {"square", "circle"}}));
  EXPECT_EQ(parse_grid("k=0.50, 1e0 ,+2,-0.125").values, (Values{"0.5", "1", "2", "-0.125"}));
  EXPECT_EQ(parse_grid("T=0.1").values, (Values{"0.1"}));
  // Not a range: its first field is no number.
  EXPECT_EQ(parse_grid("trajectory.name=csv:/data/a:b.csv").values, (Values{"csv:/data/a:b.csv"}));
}

TEST(ParseGrid, RefusesBadRangesNamingTheFlag) {
  EXPECT_EQ(error_of<std::invalid_argument>([] { parse_grid("controller.k_x=1:0:5"); }),
            "--grid controller.k_x=1:0:5: reversed range (1 > 0)");
  EXPECT_EQ(error_of<std::invalid_argument>([] { parse_grid("k=0:1:0"); }),
            "--grid k=0:1:0: empty range (N = 0)");
  for (const char* bad : {"k=0:1:2.5", "k=0:1:-3", "k=0:1:"})
    EXPECT_NE(error_of<std::invalid_argument>([&] { parse_grid(bad); }).find("N must be a whole"),
              std::string::npos)
        << bad;
  EXPECT_NE(error_of<std::invalid_argument>([] {
              parse_grid("k=0:inf:3");
            }).find("HI must be a finite number"),
            std::string::npos);
  EXPECT_NE(
      error_of<std::invalid_argument>([] { parse_grid("k=0:x:3"); }).find("HI must be a number"),
      std::string::npos);
  EXPECT_NE(error_of<std::invalid_argument>([] { parse_grid("k=1:1:3"); }).find("LO = HI"),
            std::string::npos);
}

TEST(ParseGrid, RefusesBadListsAndKeys) {
  const auto message = [](const char* text) {
    return error_of<std::invalid_argument>([&] { parse_grid(text); });
  };
  EXPECT_NE(message("k=1,nan").find("'nan' is not a finite number"), std::string::npos);
  EXPECT_NE(message("k=1,.inf").find("not a finite number"), std::string::npos);
  EXPECT_NE(message("k=1,1e999").find("out of range"), std::string::npos);
  EXPECT_NE(message("k=1,,2").find("empty value"), std::string::npos);
  EXPECT_NE(message("k=").find("expected LO:HI:N"), std::string::npos);
  EXPECT_NE(message("k=1,1.0").find("'1' is listed twice"), std::string::npos);
  EXPECT_NE(message("k0:1:5").find("expected KEY=LO:HI:N"), std::string::npos);
  EXPECT_NE(message("=0:1:5").find("KEY is missing"), std::string::npos);
  EXPECT_NE(message("a..b=1").find("malformed key 'a..b'"), std::string::npos);
  EXPECT_NE(message("controller.name=lacr,pi").find("`controllers`"), std::string::npos);
}

// ---- Random flags ----------------------------------------------------------------------------

TEST(ParseRandom, ReadsTheThreeDistributions) {
  EXPECT_EQ(parse_random("world.floor_friction=uniform(0.5, 1.1)"),
            (RandomAxis{"world.floor_friction", RandomAxis::Dist::uniform, 0.5, 1.1}));
  EXPECT_EQ(parse_random("k=normal(0,0.1)"), (RandomAxis{"k", RandomAxis::Dist::normal, 0, 0.1}));
  EXPECT_EQ(parse_random("k=lognormal(-1,2e-1)"),
            (RandomAxis{"k", RandomAxis::Dist::lognormal, -1, 0.2}));
  EXPECT_EQ(describe(parse_random("k=uniform(0.50,1)")), "uniform(0.5,1)");
}

TEST(ParseRandom, RefusesBadDistributions) {
  const auto message = [](const char* text) {
    return error_of<std::invalid_argument>([&] { parse_random(text); });
  };
  EXPECT_EQ(message("k=gauss(0,1)"),
            "--random k=gauss(0,1): unknown distribution 'gauss' (expected uniform, normal or "
            "lognormal)");
  EXPECT_EQ(message("k=normal(0,-1)"), "--random k=normal(0,-1): sigma must be > 0, got -1");
  EXPECT_NE(message("k=normal(0,0)").find("sigma must be > 0"), std::string::npos);
  EXPECT_NE(message("k=lognormal(0,0)").find("sigma must be > 0"), std::string::npos);
  EXPECT_NE(message("k=uniform(1,1)").find("empty interval"), std::string::npos);
  EXPECT_NE(message("k=uniform(2,1)").find("empty interval"), std::string::npos);
  EXPECT_NE(message("k=uniform(0,nan)").find("b must be a finite number"), std::string::npos);
  EXPECT_NE(message("k=uniform(0,1").find("expected uniform(a,b)"), std::string::npos);
  EXPECT_NE(message("k=uniform(0,1,2)").find("takes two numbers, got 3"), std::string::npos);
  EXPECT_NE(message("k=normal(x,1)").find("mu must be a number"), std::string::npos);
}

// ---- Whole specs -----------------------------------------------------------------------------

TEST(Validate, RefusesWhatFlagsCanStillGetWrong) {
  SweepSpec spec;
  spec.grid = {parse_grid("controller.k_x=0:1:3")};
  spec.random = {parse_random("world.floor_friction=uniform(0.5,1)")};
  EXPECT_NO_THROW(validate(spec));
  const auto message = [](SweepSpec s) {
    return error_of<std::invalid_argument>([&] { validate(s); });
  };
  SweepSpec s = spec;
  s.samples = 0;
  EXPECT_NE(message(s).find("--samples 0"), std::string::npos);
  s = spec;
  s.keep = "some";
  EXPECT_NE(message(s).find("expected all, failed or none"), std::string::npos);
  s = spec;
  s.random.push_back(parse_random("controller.k_x=normal(0,1)"));
  EXPECT_NE(message(s).find("controller.k_x varies twice"), std::string::npos);
  s = spec;
  s.set = {"world.floor_friction=0.3"};
  EXPECT_NE(message(s).find("is both fixed and varied"), std::string::npos);
  s = spec;
  s.set = {"no_value="};
  EXPECT_NE(message(s).find("expected a value after '='"), std::string::npos);
  s = spec;
  s.set = {"controller.name=pi"};  // fine alone: every run uses pi
  EXPECT_NO_THROW(validate(s));
  s.controllers = {"lacr", "pi"};
  EXPECT_NE(message(s).find("controller.name is fixed but --controllers lists several"),
            std::string::npos);
  s = spec;
  s.controllers = {"lacr", "pi", "lacr"};
  EXPECT_NE(message(s).find("'lacr' is listed twice"), std::string::npos);
  s = spec;
  s.grid = {parse_grid("a=0:1:1000"), parse_grid("b=0:1:1000"), parse_grid("c=0:1:1000")};
  EXPECT_NE(message(s).find("more than 10000000 runs"), std::string::npos);
}

TEST_F(SweepSpecFileTest, ReadsEveryKey) {
  write("", "square.yaml");
  const fs::path p = write(
      "config: square.yaml\n"
      "controllers: [lacr, lacr-kinematic, pi]\n"
      "grid:\n"
      "  controller:\n"
      "    k_x: \"0.2:1:5\"\n"
      "  trajectory.name: [square, circle]\n"
      "random:\n"
      "  world.floor_friction: uniform(0.5,1.1)\n"
      "  robot:\n"
      "    mass_scale: normal(1, 0.05)\n"
      "samples: 20\n"
      "seed: 18446744073709551615\n"
      "set: [T=0.1, \"initial_offset.y=0.05\"]\n"
      "keep: none\n");
  const SweepSpec spec = load_sweep_spec(p);
  EXPECT_EQ(spec.config, fs::absolute(dir_ / "square.yaml"));  // resolved beside the spec
  EXPECT_EQ(spec.controllers, (Values{"lacr", "lacr-kinematic", "pi"}));
  ASSERT_EQ(spec.grid.size(), 2u);
  EXPECT_EQ(spec.grid[0], (GridAxis{"controller.k_x", {"0.2", "0.4", "0.6", "0.8", "1"}}));
  EXPECT_EQ(spec.grid[1], (GridAxis{"trajectory.name", {"square", "circle"}}));
  ASSERT_EQ(spec.random.size(), 2u);
  EXPECT_EQ(spec.random[0],
            (RandomAxis{"world.floor_friction", RandomAxis::Dist::uniform, 0.5, 1.1}));
  EXPECT_EQ(spec.random[1], (RandomAxis{"robot.mass_scale", RandomAxis::Dist::normal, 1, 0.05}));
  EXPECT_EQ(spec.samples, 20u);
  EXPECT_EQ(spec.seed, 18446744073709551615u);
  EXPECT_EQ(spec.set, (Values{"T=0.1", "initial_offset.y=0.05"}));
  EXPECT_EQ(spec.keep, "none");
  EXPECT_EQ(run_count(spec), 3u * 10u * 20u);
}

TEST_F(SweepSpecFileTest, DefaultsAndAConfigNotBesideTheSpec) {
  const SweepSpec spec = load_sweep_spec(write("config: worlds/paper-square.yaml\n"));
  EXPECT_EQ(spec.config, fs::path("worlds/paper-square.yaml"));  // left to the scenario loader
  EXPECT_TRUE(spec.controllers.empty() && spec.grid.empty() && spec.random.empty());
  EXPECT_EQ(spec.samples, 1u);
  EXPECT_EQ(spec.seed, 1u);
  EXPECT_EQ(spec.keep, "failed");
  EXPECT_EQ(load_sweep_spec(write("")), SweepSpec{});
}

TEST_F(SweepSpecFileTest, ErrorsNameTheFileLineAndKey) {
  // Line 4 holds k_x; the message reads FILE:LINE: grid.KEY: "TEXT": what.
  EXPECT_PRED2(ends_with,
               load_error("config: x.yaml\n"
                          "grid:\n"
                          "  controller:\n"
                          "    k_x: \"1:0:5\"\n"),
               "sweep.yaml:4: grid.controller.k_x: \"1:0:5\": reversed range (1 > 0)");
  EXPECT_PRED2(ends_with, load_error("grid:\n  k: 0:1:0\n"),
               "sweep.yaml:2: grid.k: \"0:1:0\": empty range (N = 0)");
  EXPECT_PRED2(ends_with, load_error("seed: 3\nsampels: 4\n"),
               "sweep.yaml:2: sampels: unknown key (expected config, controllers, grid, random, "
               "samples, seed, set or keep)");
  EXPECT_PRED2(ends_with, load_error("samples: 0\n"),
               "sweep.yaml:1: samples: expected a whole number >= 1, got '0'");
  EXPECT_PRED2(ends_with, load_error("\n\nrandom:\n  k: normal(0,-0.5)\n"),
               "sweep.yaml:4: random.k: \"normal(0,-0.5)\": sigma must be > 0, got -0.5");
  EXPECT_PRED2(ends_with, load_error("random:\n  k: weibull(1,2)\n"),
               "sweep.yaml:2: random.k: \"weibull(1,2)\": unknown distribution 'weibull' "
               "(expected uniform, normal or lognormal)");
  EXPECT_PRED2(ends_with, load_error("random:\n  k: lognormal(0,0)\n"),
               "sweep.yaml:2: random.k: \"lognormal(0,0)\": sigma must be > 0, got 0");
  EXPECT_PRED2(
      ends_with, load_error("random:\n  k: uniform(1,0.5)\n"),
      "sweep.yaml:2: random.k: \"uniform(1,0.5)\": empty interval: b (0.5) must be > a (1)");
  EXPECT_PRED2(ends_with, load_error("keep: some\n"),
               "sweep.yaml:1: keep: expected all, failed or none, got 'some'");
  EXPECT_PRED2(ends_with, load_error("seed: -1\n"),
               "sweep.yaml:1: seed: expected a whole number from 0 to 2^64-1, got '-1'");
  EXPECT_PRED2(ends_with, load_error("grid:\n  k: [1, .nan]\n"),
               "sweep.yaml:2: grid.k[1]: '.nan' is not a finite number");

  std::string dup =
      load_error("grid:\n  controller.k_x: 0:1:3\nrandom:\n  controller:\n    k_x: uniform(0,1)\n");
  EXPECT_NE(dup.find("sweep.yaml:5: random.controller.k_x: duplicate axis key (first at "),
            std::string::npos)
      << dup;
  EXPECT_NE(dup.find("sweep.yaml:2: grid.controller.k_x)"), std::string::npos) << dup;
  EXPECT_NE(load_error("seed: 1\nseed: 2\n").find("sweep.yaml:2: seed: duplicate key"),
            std::string::npos);
  EXPECT_NE(load_error("grid:\n  k: [1, 2]\nset: [k=3]\n")
                .find("sweep.yaml:3: set[0]: k is both fixed here and varied"),
            std::string::npos);
  EXPECT_NE(load_error("controllers: lacr\n").find("sweep.yaml:1: controllers: expected a list"),
            std::string::npos);
  EXPECT_NE(load_error("grid: [1, 2\n").find("YAML syntax error"), std::string::npos);
  EXPECT_NE(error_of<std::runtime_error>([&] {
              load_sweep_spec(dir_ / "absent.yaml");
            }).find("absent.yaml: cannot open sweep spec"),
            std::string::npos);
}

TEST_F(SweepSpecFileTest, ToYamlReadsBackBitForBit) {
  SweepSpec spec;
  spec.config = "/abs/worlds/paper square.yaml";
  spec.controllers = {"lacr", "/plugins/my: controller.so"};
  // Numbers that need all 17 digits, a subnormal, and text YAML would otherwise read as
  // null, a boolean, a map or a comment.
  const GridAxis gains =
      parse_grid("controller.k_x=0.30000000000000004,0.3333333333333333,5e-324,-1e+300");
  spec.grid = {gains,
               GridAxis{"trajectory.name", {"null", "~", "yes", "a: b", "say \"x\\y\"", "#h"}}};
  spec.random = {RandomAxis{"robot.a", RandomAxis::Dist::uniform, 0.1 + 0.2, 1.0 / 3.0},
                 RandomAxis{"robot.b", RandomAxis::Dist::lognormal, -1e-310, 0.7 * 3}};
  spec.samples = 7;
  spec.seed = 18446744073709551557u;
  spec.set = {"T=0.05", "trajectory.size=2"};
  spec.keep = "all";
  const fs::path p = dir_ / "resolved.yaml";
  std::ofstream(p) << to_yaml(spec);
  const SweepSpec back = load_sweep_spec(p);
  EXPECT_EQ(back, spec) << to_yaml(spec);
  ASSERT_EQ(back.random.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(std::memcmp(&back.random[i].a, &spec.random[i].a, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&back.random[i].b, &spec.random[i].b, sizeof(double)), 0);
  }
  EXPECT_EQ(to_yaml(back), to_yaml(spec));
  EXPECT_EQ(parse_sweep_spec(to_yaml(SweepSpec{}), "default"), SweepSpec{});
}

// ---- Expansion -------------------------------------------------------------------------------

TEST(Expand, GridOrderFirstAxisSlowest) {
  SweepSpec spec;
  spec.grid = {parse_grid("a=1,2,3"), parse_grid("b=x,y")};
  const auto points = expand(spec);
  ASSERT_EQ(points.size(), 6u);  // 3 x 2
  const std::vector<std::pair<std::string, std::string>> expected[] = {
      {{"a", "1"}, {"b", "x"}}, {{"a", "1"}, {"b", "y"}}, {{"a", "2"}, {"b", "x"}},
      {{"a", "2"}, {"b", "y"}}, {{"a", "3"}, {"b", "x"}}, {{"a", "3"}, {"b", "y"}}};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(points[i].index, i);
    EXPECT_EQ(points[i].grid_point, i);
    EXPECT_EQ(points[i].sample, 0u);
    EXPECT_EQ(points[i].controller, "");
    EXPECT_EQ(points[i].values, expected[i]);
  }
  EXPECT_EQ(overrides(spec, points[3]), (Values{"a=2", "b=y"}));
}

TEST(Expand, ControllersThenGridThenSamples) {
  SweepSpec spec;
  spec.controllers = {"lacr", "pi"};
  spec.grid = {parse_grid("controller.k_x=0:1:3")};
  spec.random = {parse_random("world.floor_friction=uniform(0.5,1)")};
  spec.samples = 4;
  spec.set = {"T=0.1"};
  const auto points = expand(spec);
  ASSERT_EQ(points.size(), 2u * 3u * 4u);
  EXPECT_EQ(run_count(spec), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const SweepPoint& p = points[i];
    EXPECT_EQ(p.index, i);
    EXPECT_EQ(p.controller, i < 12 ? "lacr" : "pi");
    EXPECT_EQ(p.grid_point, (i % 12) / 4);
    EXPECT_EQ(p.sample, i % 4);
    ASSERT_EQ(p.values.size(), 2u);
    EXPECT_EQ(p.values[0],
              std::make_pair(std::string("controller.k_x"), Values{"0", "0.5", "1"}[p.grid_point]));
    EXPECT_EQ(p.values[1].first, "world.floor_friction");
  }
  EXPECT_EQ(overrides(spec, points[13]),
            (Values{"T=0.1", "controller.name=pi", "controller.k_x=0",
                    "world.floor_friction=" + points[13].values[1].second}));
}

TEST(Expand, ControllersMeetTheSameRandomRobots) {
  SweepSpec spec;
  spec.controllers = {"lacr", "lacr-kinematic", "pi"};
  spec.grid = {parse_grid("controller.k_x=0.5,1")};
  spec.random = {parse_random("robot.mass_scale=normal(1,0.1)"),
                 parse_random("world.floor_friction=uniform(0.4,1)")};
  spec.samples = 5;
  const auto points = expand(spec);
  const std::size_t per_controller = 2 * 5;
  for (std::size_t i = 0; i < per_controller; ++i)
    for (std::size_t c = 1; c < 3; ++c) {
      EXPECT_EQ(points[i].values, points[c * per_controller + i].values);
      EXPECT_EQ(points[i].seed, points[c * per_controller + i].seed);
    }
  // Different samples draw different robots.
  EXPECT_NE(points[0].values[1], points[1].values[1]);
  EXPECT_NE(points[0].seed, points[1].seed);
}

TEST(Expand, GridPointsMeetTheSameRandomRobots) {
  // Common random numbers: sample s draws the same robot at every grid point, so two gains are
  // compared on identical robots. Grid point g, sample s is index g * 4 + s.
  SweepSpec spec;
  spec.grid = {parse_grid("controller.k3=0.5:0.9:3"), parse_grid("controller.k4=0.2,0.6")};
  spec.random = {parse_random("world.floor_friction=uniform(0.4,1)")};
  spec.samples = 4;
  const auto points = expand(spec);
  ASSERT_EQ(points.size(), 3u * 2u * 4u);
  for (std::size_t g = 1; g < 6; ++g)
    for (std::size_t s = 0; s < 4; ++s) {
      const SweepPoint& p = points[g * 4 + s];
      EXPECT_EQ(p.grid_point, g);
      EXPECT_EQ(p.values[2], points[s].values[2]);
      EXPECT_EQ(p.seed, points[s].seed);
      EXPECT_NE(p.values[0].second + p.values[1].second,
                points[s].values[0].second + points[s].values[1].second);
    }
  // Within one grid point the samples differ.
  EXPECT_NE(points[0].values[2], points[1].values[2]);
  EXPECT_NE(points[0].values[2], points[3].values[2]);
}

TEST(Expand, DrawsDependOnlyOnSeedSampleAndKey) {
  SweepSpec spec;
  spec.grid = {parse_grid("controller.k_x=0.5,1")};
  spec.random = {parse_random("world.floor_friction=uniform(0.4,1)")};
  spec.samples = 3;
  const auto base = expand(spec);
  EXPECT_EQ(expand(spec)[4].values, base[4].values);  // no hidden state

  // More samples: the draws already made stay, so a study can be extended.
  SweepSpec more = spec;
  more.samples = 10;
  const auto grown = expand(more);
  for (std::size_t g = 0; g < 2; ++g)
    for (std::size_t s = 0; s < 3; ++s) EXPECT_EQ(grown[g * 10 + s].values, base[g * 3 + s].values);

  // Another random axis, another controller list: this axis's values do not move.
  SweepSpec wider = spec;
  wider.random.insert(wider.random.begin(), parse_random("robot.mass_scale=normal(1,0.1)"));
  wider.controllers = {"pi"};
  const auto widened = expand(wider);
  for (std::size_t i = 0; i < base.size(); ++i) EXPECT_EQ(widened[i].values[2], base[i].values[1]);

  // Another seed, other draws.
  SweepSpec reseeded = spec;
  reseeded.seed = 2;
  EXPECT_NE(expand(reseeded)[0].values[1], base[0].values[1]);
}

// 20000 draws of one axis, as numbers, with the values' strings checked to round-trip.
std::vector<double> draws(const std::string& random_flag) {
  SweepSpec spec;
  spec.random = {parse_random(random_flag)};
  spec.samples = 20000;
  std::vector<double> out;
  for (const SweepPoint& p : expand(spec)) out.push_back(number(p.values[0].second));
  return out;
}

void mean_sd(const std::vector<double>& x, double& mean, double& sd) {
  mean = 0;
  for (double v : x) mean += v;
  mean /= x.size();
  double ss = 0;
  for (double v : x) ss += (v - mean) * (v - mean);
  sd = std::sqrt(ss / (x.size() - 1));
}

TEST(Expand, UniformDrawsLieInTheIntervalWithTheRightMean) {
  const auto x = draws("k=uniform(2,5)");
  for (double v : x) {
    ASSERT_GE(v, 2);
    ASSERT_LT(v, 5);
  }
  double mean = 0, sd = 0;
  mean_sd(x, mean, sd);
  // sd of U(2,5) is 3 / sqrt(12); the mean of n draws is within 4 standard errors of 3.5 but
  // for 6e-5 of seeds. For n = 20000 that is 4 * 0.866 / 141.4 = 0.0245.
  EXPECT_NEAR(mean, 3.5, 4 * (3 / std::sqrt(12.0)) / std::sqrt(20000.0));
  // The sample variance of U has relative standard error sqrt(0.8 / n) (kurtosis 1.8): 0.63 %,
  // so the sd's is half that; 4 of them is 1.3 %.
  EXPECT_NEAR(sd, 3 / std::sqrt(12.0), 0.013 * 3 / std::sqrt(12.0));
}

TEST(Expand, NormalAndLognormalDrawsHaveTheirMoments) {
  const double n = 20000;
  double mean = 0, sd = 0;
  // Normal(1, 0.5): SE of the mean sigma / sqrt(n) = 0.00354, of the sd sigma / sqrt(2 (n-1)) =
  // 0.0025; 4 of each.
  mean_sd(draws("k=normal(1,0.5)"), mean, sd);
  EXPECT_NEAR(mean, 1, 4 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.5, 4 * 0.5 / std::sqrt(2 * (n - 1)));
  // Lognormal(mu, sigma): its log is Normal(mu, sigma), the same tests on the logs; every draw > 0.
  std::vector<double> logs;
  for (double v : draws("k=lognormal(-0.3,0.2)")) {
    ASSERT_GT(v, 0);
    logs.push_back(std::log(v));
  }
  mean_sd(logs, mean, sd);
  EXPECT_NEAR(mean, -0.3, 4 * 0.2 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.2, 4 * 0.2 / std::sqrt(2 * (n - 1)));
}

TEST(Expand, NormalTailsAreThere) {
  // P(|Z| > 2) = 0.0455: 910 of 20000 expected, binomial sd sqrt(20000 * 0.0455 * 0.9545) = 29.5.
  std::size_t beyond = 0;
  for (double v : draws("k=normal(0,1)")) beyond += std::abs(v) > 2;
  EXPECT_NEAR(static_cast<double>(beyond), 910, 4 * 29.5);
}

}  // namespace
}  // namespace tracklab::session
