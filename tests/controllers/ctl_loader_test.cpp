// The host loader: finding plugins, checking them, resolving parameters, guarding every call.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "sim/experiment/controller_plugin.hpp"
#include "tests/support/expect_error.hpp"

namespace tracklab {
namespace {

const std::string kTestDir = CTL_TEST_PLUGIN_DIR;
const RobotLimits kLimits{1.2, 5.0};

std::string plugin(const std::string& name) {
  return kTestDir + "/libtracklab_" + name + ".so";
}

// Asserts that f throws a ControllerError whose message contains every one of `parts`.
template <class F>
void expect_error(F&& f, std::initializer_list<std::string> parts) {
  test::expect_error<ControllerError>(std::forward<F>(f), parts);
}

class Loader : public ::testing::Test {
 protected:
  void SetUp() override { unsetenv("TRACKLAB_PLUGIN_PATH"); }
  void TearDown() override { unsetenv("TRACKLAB_PLUGIN_PATH"); }
};

TEST_F(Loader, SearchPathPutsTheEnvironmentFirstThenTheInstallThenTheBuild) {
  // An installed program must load its own plugins even when a build tree is still around.
  setenv("TRACKLAB_PLUGIN_PATH", "/a:/b/c::", 1);
  const auto dirs = controller_search_path();
  ASSERT_GE(dirs.size(), 4u);
  EXPECT_EQ(dirs[0], "/a");
  EXPECT_EQ(dirs[1], "/b/c");
  EXPECT_EQ(dirs[2].filename(), "plugins");
  EXPECT_EQ(dirs[2].parent_path().filename(), "tracklab");
  EXPECT_EQ(dirs[2].parent_path().parent_path().filename(), "lib");
  EXPECT_EQ(dirs[3], std::filesystem::path(TRACKLAB_BUILD_PLUGIN_DIR).lexically_normal());
}

TEST_F(Loader, LoadsTheBuiltInsByNameFromTheBuildFolder) {
  for (const char* name : {"lacr", "lacr-kinematic", "pi"}) {
    Controller c = Controller::load(name);
    EXPECT_EQ(c.name(), name);
    EXPECT_EQ(c.path().parent_path(),
              std::filesystem::path(TRACKLAB_BUILD_PLUGIN_DIR).lexically_normal());
    EXPECT_FALSE(c.summary().empty());
  }
}

TEST_F(Loader, EnvironmentFolderWinsAndLoadsByName) {
  setenv("TRACKLAB_PLUGIN_PATH", kTestDir.c_str(), 1);
  Controller c = Controller::load("empty");
  EXPECT_EQ(c.path(), plugin("empty"));
}

TEST_F(Loader, NotFoundListsEveryFolderItLookedIn) {
  setenv("TRACKLAB_PLUGIN_PATH", "/nowhere/one:/nowhere/two", 1);
  expect_error([] { Controller::load("no-such-controller"); },
               {"'no-such-controller' not found", "libtracklab_no-such-controller.so",
                "/nowhere/one", "/nowhere/two", TRACKLAB_BUILD_PLUGIN_DIR});
}

TEST_F(Loader, MissingFileByPath) {
  expect_error([] { Controller::load("/nowhere/libtracklab_x.so"); },
               {"'/nowhere/libtracklab_x.so'", "no such file"});
}

TEST_F(Loader, NotASharedLibrary) {
  expect_error([] { Controller::load(plugin("not_elf")); }, {plugin("not_elf"), "cannot load"});
}

TEST_F(Loader, WrongAbiVersion) {
  const std::string expected =
      "wrong ABI version " + std::to_string(TRACKLAB_CONTROLLER_ABI_VERSION + 7) +
      ", this host loads versions " + std::to_string(TRACKLAB_CONTROLLER_ABI_OLDEST) + " to " +
      std::to_string(TRACKLAB_CONTROLLER_ABI_VERSION);
  expect_error([] { Controller::load(plugin("bad_abi")); }, {plugin("bad_abi"), expected});
}

// A plugin of ABI version 2 (built from that header) loads and computes from a version-3 input:
// the fields it knows are where they were. Numbers chosen so each field counts once.
TEST_F(Loader, AVersionTwoPluginRunsUnchanged) {
  Controller c = Controller::load(plugin("abi_v2"));
  EXPECT_EQ(c.abi_version(), 2u);
  c.configure({}, 0.1, RobotLimits{1, 2});
  tl_reference_point ref[6]{};
  tl_controller_input in{};
  in.n = 3, in.t = 0.3;
  for (int k = 0; k < TRACKLAB_REF_HORIZON; ++k) in.x_ref[k] = 10 + k, in.y_ref[k] = 20 + k;
  in.x = 1, in.y = 2, in.theta = 0.25, in.v = 0.5, in.w = 0.125;
  in.horizon = 6, in.ref = ref;
  const tl_controller_output out = c.compute(in);
  EXPECT_EQ(out.v_cmd, 13 - 1 + 0.5);                 // x_ref[3] - x + v
  EXPECT_EQ(out.w_cmd, 22 - 2 + 0.25 + 0.125 + 0.3);  // y_ref[2] - y + theta + w + t
}

TEST_F(Loader, MissingEntrySymbol) {
  expect_error([] { Controller::load(plugin("no_entry")); },
               {plugin("no_entry"), "missing symbol 'tracklab_controller_plugin'"});
}

TEST_F(Loader, NullFunctionInTable) {
  expect_error([] { Controller::load(plugin("no_compute")); },
               {"controller 'no_compute'", "missing function(s) in its table: compute"});
}

TEST_F(Loader, DefaultOutsideItsOwnRange) {
  expect_error([] { Controller::load(plugin("bad_default")); },
               {"'bad_default'", "parameter 'gain'", "default 2 is outside [0, 1]"});
}

TEST_F(Loader, NameMustMatchTheFileWhenLoadedByName) {
  setenv("TRACKLAB_PLUGIN_PATH", kTestDir.c_str(), 1);
  expect_error([] { Controller::load("misnamed"); },
               {"found as 'misnamed'", "declares the name 'someone-else'"});
  EXPECT_EQ(Controller::load(plugin("misnamed")).name(), "someone-else");  // a path is trusted
}

TEST_F(Loader, ComputeBeforeConfigureIsAnError) {
  Controller c = Controller::load(plugin("empty"));
  expect_error([&] { c.compute({}); }, {"'empty'", "compute before configure"});
}

TEST_F(Loader, LifecycleCallsReachThePlugin) {
  Controller c = Controller::load(plugin("empty"));
  c.configure({}, 0.1, kLimits);  // configure resets once
  tl_controller_input in{};
  in.v = 0.25;
  auto out = c.compute(in);
  EXPECT_EQ(out.v_cmd, 0.25);       // the plugin echoes v
  const double resets = out.w_cmd;  // and counts its resets (a shared counter: only differences)
  c.reset();
  EXPECT_EQ(c.compute(in).w_cmd, resets + 1);
}

struct Fault {
  const char* mode;
  std::initializer_list<std::string> parts;
};

TEST_F(Loader, EveryFaultInComputeBecomesAnErrorNamingThePlugin) {
  const Fault faults[] = {
      {"throw", {"controller 'faulty'", "compute threw: compute exploded"}},
      {"throw_other", {"controller 'faulty'", "compute threw an unknown exception"}},
      {"nan", {"controller 'faulty'", "w_cmd = nan", "n = 5"}},
      {"inf", {"controller 'faulty'", "v_ref = inf"}},
      {"fail", {"controller 'faulty'", "compute failed at n = 5: lost track on purpose"}},
  };
  for (const Fault& f : faults) {
    SCOPED_TRACE(f.mode);
    Controller c = Controller::load(plugin("faulty"));
    c.configure({{"mode", f.mode}}, 0.1, kLimits);
    tl_controller_input in{};
    in.n = 5;
    expect_error([&] { c.compute(in); }, f.parts);
  }
}

TEST_F(Loader, ConfigureFailuresNameThePlugin) {
  Controller c = Controller::load(plugin("faulty"));
  expect_error(
      [&] {
        c.configure({{"mode", "configure_fail"}}, 0.1, kLimits);
      },
      {"controller 'faulty'", "configure failed: refusing on purpose"});
  expect_error([&] { c.compute({}); }, {"compute before configure"});
  expect_error(
      [&] {
        c.configure({{"mode", "configure_throw"}}, 0.1, kLimits);
      },
      {"controller 'faulty'", "configure threw: configure exploded"});
  expect_error([&] { c.configure({}, 0.0, kLimits); }, {"'faulty'", "T must be positive"});
  expect_error([&] { c.configure({}, 0.1, {0.0, 1.0}); }, {"'faulty'", "limits"});
}

TEST_F(Loader, ParameterErrorsNameTheParameterAndWhatWasExpected) {
  Controller c = Controller::load(plugin("faulty"));
  expect_error(
      [&] {
        c.resolve({{"y", "1"}});
      },
      {"controller 'faulty'", "unknown parameter 'y'", "mode, x"});
  expect_error(
      [&] {
        c.resolve({{"x", "0"}});
      },  // the range is (0, 10]: 0 itself is out
      {"parameter 'x' = 0 is outside (0, 10] m/s"});
  expect_error([&] { c.resolve({{"x", "10.5"}}); }, {"parameter 'x' = 10.5 is outside (0, 10]"});
  expect_error([&] { c.resolve({{"x", "fast"}}); }, {"parameter 'x'", "'fast' is not a finite"});
  expect_error([&] { c.resolve({{"x", "1.5m"}}); }, {"parameter 'x'", "'1.5m'"});
  expect_error([&] { c.resolve({{"x", "nan"}}); }, {"parameter 'x'", "'nan'"});
  expect_error(
      [&] {
        c.resolve({{"mode", "sideways"}});
      },
      {"parameter 'mode'", "'sideways' is not one of ok|throw|"});
  EXPECT_EQ(c.resolve({{"x", "10"}}), (std::vector<double>{0, 10}));  // the closed end is in
  EXPECT_EQ(c.resolve({{"x", " +2.5 "}, {"mode", "inf"}}), (std::vector<double>{4, 2.5}));
}

TEST_F(Loader, ResolvedParametersListEveryOneAndReadBackIdentically) {
  Controller c = Controller::load("pi");
  c.configure({{"rule", "simc"}, {"k_x", "0.1"}}, 0.1, kLimits);
  const auto resolved = c.resolved_params();
  ASSERT_EQ(resolved.size(), c.params().size());
  ControllerParams back;
  for (const auto& [name, text] : resolved) back[name] = text;
  EXPECT_EQ(back.at("rule"), "simc");
  EXPECT_EQ(back.at("k_x"), "0.1");
  EXPECT_EQ(back.at("theta_ez_estimate"), "16");
  EXPECT_EQ(back.at("t0_w"), "0.32");
  EXPECT_EQ(c.resolve(back), c.param_values());
}

TEST_F(Loader, ListsPluginsOnceEachFromTheFirstFolderAndShowsBrokenOnes) {
  setenv("TRACKLAB_PLUGIN_PATH", kTestDir.c_str(), 1);
  const auto all = list_controllers();
  auto find = [&](const std::string& name) -> const ControllerInfo* {
    for (const auto& i : all)
      if (i.name == name) return &i;
    return nullptr;
  };
  for (const char* name : {"lacr", "lacr-kinematic", "pi", "empty", "faulty"}) {
    const ControllerInfo* i = find(name);
    ASSERT_NE(i, nullptr) << name;
    EXPECT_TRUE(i->error.empty()) << i->error;
  }
  EXPECT_EQ(find("lacr")->params.front().name, "k_x");
  EXPECT_EQ(find("lacr")->params.front().range(), "(0, 1)");
  const ControllerInfo* bad = find("bad_abi");
  ASSERT_NE(bad, nullptr);
  EXPECT_NE(bad->error.find("wrong ABI version"), std::string::npos);
  int lacr_count = 0;
  for (const auto& i : all) lacr_count += i.name == "lacr";
  EXPECT_EQ(lacr_count, 1);
}

}  // namespace
}  // namespace tracklab
