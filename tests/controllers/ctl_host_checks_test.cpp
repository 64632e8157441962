// The plugin host's checks of a description, through Controller::from_table (the in-process way
// in, as a Python controller comes): every malformed parameter table and function table is
// refused naming the controller and what is wrong, and the guards hold around calls that throw.
// The entry point's own faults (it throws, it returns NULL) need a loaded file: test plugins.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "sim/experiment/controller_plugin.hpp"
#include "tests/support/expect_error.hpp"

namespace tracklab {
namespace {

const std::string kTestDir = CTL_TEST_PLUGIN_DIR;

template <class F>
void expect_error(F&& f, std::initializer_list<std::string> parts) {
  test::expect_error<ControllerError>(std::forward<F>(f), parts);
}

int g_destroyed = 0;
bool g_destroy_throws = false;

void* create() {
  return &g_destroyed;
}
void destroy(void*) {
  ++g_destroyed;
  if (g_destroy_throws) throw std::runtime_error("destroy exploded");
}
int configure(void*, const tl_controller_config*, char*, size_t) {
  return 0;
}
void reset(void*) {}
int compute(void*, const tl_controller_input* in, tl_controller_output* out, char*, size_t) {
  if (in->n == 7) throw std::logic_error("compute exploded at 7");
  out->v_cmd = in->v;
  out->w_ref = in->n == 9 ? std::numeric_limits<double>::infinity() : 0;
  return 0;
}

// A correct table with `params`; tests break one field at a time.
tl_controller_plugin table(const tl_param_info* params, size_t n) {
  return {TRACKLAB_CONTROLLER_ABI_VERSION,
          "inproc",
          "in-process test table",
          n,
          params,
          create,
          destroy,
          configure,
          reset,
          compute};
}

Controller make(const tl_controller_plugin& t) {
  return Controller::from_table(&t, &g_destroyed, nullptr, "/in/process");
}

TEST(HostChecks, ATableOrInstanceMissingIsRefused) {
  expect_error([] { Controller::from_table(nullptr, &g_destroyed, nullptr, "/in/process"); },
               {"controller /in/process", "no function table"});
  const tl_controller_plugin t = table(nullptr, 0);
  expect_error([&] { Controller::from_table(&t, nullptr, nullptr, "/in/process"); },
               {"controller 'inproc' (/in/process)", "no instance"});
  tl_controller_plugin unnamed = t;
  unnamed.name = "";
  expect_error([&] { make(unnamed); }, {"/in/process", "the plugin declares no name"});
  tl_controller_plugin no_reset = t;
  no_reset.reset = nullptr;
  no_reset.destroy = nullptr;
  expect_error([&] { make(no_reset); },
               {"controller 'inproc'", "missing function(s) in its table: destroy, reset"});
}

TEST(HostChecks, EveryMalformedParameterIsNamed) {
  struct Case {
    const char* what;
    tl_param_info p[2];
    size_t n;
    std::initializer_list<std::string> parts;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Case cases[] = {
      {"no name", {{"", 0, 0, 1, "1", "", nullptr, 0}}, 1, {"parameter 0 has no name"}},
      {"declared twice",
       {{"k", 0.5, 0, 1, "1", "", nullptr, 0}, {"k", 0.5, 0, 1, "1", "", nullptr, 0}},
       2,
       {"parameter 'k' is declared twice"}},
      {"empty choice",
       {{"rule", 0, 0, 0, "1", "", "zn||simc", 0}},
       1,
       {"parameter 'rule' has an empty choice in zn||simc"}},
      {"choice default past the end",
       {{"rule", 2, 0, 0, "1", "", "zn|simc", 0}},
       1,
       {"parameter 'rule': default 2 is not an index into zn|simc"}},
      {"choice default not whole",
       {{"rule", 0.5, 0, 0, "1", "", "zn|simc", 0}},
       1,
       {"parameter 'rule': default 0.5 is not an index into zn|simc"}},
      {"range upside down",
       {{"k", 1.5, 2, 1, "1", "", nullptr, 0}},
       1,
       {"parameter 'k': invalid range [2, 1]"}},
      {"range NaN", {{"k", 0, nan, 1, "1", "", nullptr, 0}}, 1, {"parameter 'k': invalid range"}},
      {"default on an open end",
       {{"k", 0, 0, 1, "1", "", nullptr, TL_PARAM_MIN_OPEN}},
       1,
       {"parameter 'k': default 0 is outside (0, 1]"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const tl_controller_plugin t = table(c.p, c.n);
    std::vector<std::string> parts{"controller 'inproc' (/in/process)"};
    parts.insert(parts.end(), c.parts.begin(), c.parts.end());
    try {
      make(t);
      ADD_FAILURE() << "accepted";
    } catch (const ControllerError& e) {
      for (const auto& part : parts)
        EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  }
  // Parameters declared but no table to read them from.
  const tl_controller_plugin none = table(nullptr, 2);
  expect_error([&] { make(none); }, {"'inproc'", "declares 2 parameters but no table"});
}

// An in-process controller goes through the same guards as a loaded one; its destroy() runs
// when the Controller goes, and a destroy() that throws does not take the host down.
TEST(HostChecks, InProcessControllersAreGuardedAndDestroyed) {
  const tl_param_info p[] = {{"rule", 1, 0, 0, "1", "", "zn|simc", 0}};
  const tl_controller_plugin t = table(p, 1);
  const int destroyed = g_destroyed;
  {
    Controller c = make(t);
    EXPECT_EQ(c.name(), "inproc");
    EXPECT_EQ(c.summary(), "in-process test table");
    EXPECT_TRUE(c.sha256().empty());  // no file behind it
    c.configure({}, 0.1, {1.0, 1.0});
    EXPECT_EQ(c.resolved_params(),
              (std::vector<std::pair<std::string, std::string>>{{"rule", "simc"}}));
    tl_controller_input in{};
    in.v = 0.25;
    EXPECT_EQ(c.compute(in).v_cmd, 0.25);
    in.n = 7;
    expect_error([&] { c.compute(in); },
                 {"controller 'inproc' (/in/process)", "compute threw: compute exploded at 7"});
    in.n = 9;
    expect_error([&] { c.compute(in); }, {"w_ref = inf", "n = 9"});
  }
  EXPECT_EQ(g_destroyed, destroyed + 1);
  g_destroy_throws = true;
  EXPECT_NO_THROW({ Controller c = make(t); });
  g_destroy_throws = false;
  EXPECT_EQ(g_destroyed, destroyed + 2);
}

// The entry point itself misbehaving, in a loaded file: it throws (a std::exception or anything
// else) or returns NULL. Each is an error naming the file, never a crash.
TEST(HostChecks, AnEntryPointThatThrowsOrReturnsNullIsAnError) {
  const auto file = [](const std::string& name) {
    return kTestDir + "/libtracklab_" + name + ".so";
  };
  expect_error([&] { Controller::load(file("entry_throws")); },
               {file("entry_throws"), "tracklab_controller_plugin() threw: entry exploded"});
  expect_error(
      [&] { Controller::load(file("entry_throws_other")); },
      {file("entry_throws_other"), "tracklab_controller_plugin() threw an unknown exception"});
  expect_error([&] { Controller::load(file("entry_null")); },
               {file("entry_null"), "tracklab_controller_plugin() returned NULL"});
}

}  // namespace
}  // namespace tracklab
