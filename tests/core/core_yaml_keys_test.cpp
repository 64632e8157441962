// The duplicate-key check every YAML reader shares: yaml-cpp keeps both entries and answers
// with the first, so a second value would be silently ignored.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <stdexcept>
#include <string>

#include "sim/core/yaml_keys.hpp"

namespace {

std::string error_of(const std::string& text) {
  try {
    tracklab::check_unique_keys(YAML::Load(text), "f.yaml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(YamlKeys, TopLevelDuplicateNamesBothLines) {
  EXPECT_EQ(error_of("T: 0.1\nduration: 5\nT: 0.2\n"),
            "f.yaml:3: T: duplicate key (first at line 1)");
}

TEST(YamlKeys, NestedDuplicateNamesItsPath) {
  EXPECT_EQ(error_of("controller:\n  name: lacr\n  k_x: 1\n  k_x: 2\n"),
            "f.yaml:4: controller.k_x: duplicate key (first at line 3)");
  EXPECT_EQ(error_of("models:\n  linear: {k: 1, tau: 0.5, k: 2}\n"),
            "f.yaml:2: models.linear.k: duplicate key (first at line 2)");
  EXPECT_EQ(error_of("grid:\n  - {key: a, key: b}\n"),
            "f.yaml:2: grid[0].key: duplicate key (first at line 2)");
}

TEST(YamlKeys, SameKeyInSiblingMapsIsFine) {
  EXPECT_EQ(error_of("linear: {k: 1, tau: 0.5}\nangular: {k: 1, tau: 0.15}\n"), "");
  EXPECT_EQ(error_of(""), "");
  EXPECT_EQ(error_of("[1, 2, 1]\n"), "");
}
