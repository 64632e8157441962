// The duplicate-key check every YAML reader shares: yaml-cpp keeps both entries and answers
// with the first, so a second value would be silently ignored.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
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

namespace {

// Ten levels of `aN: &aN [*aN-1 x10]`: 520 bytes that expand to 10^10 nodes.
std::string alias_bomb() {
  std::string text = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 10; ++i) {
    const std::string prev = "*a" + std::to_string(i - 1);
    text += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) text += (k ? ", " : "") + prev;
    text += "]\n";
  }
  return text;
}

std::string load_error(const std::string& text) {
  try {
    tracklab::load_yaml(text, "bomb.yaml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// The duplicate-key walk visits a node shared by aliases once: ten levels of ten aliases each
// would otherwise be 10^10 visits. The check stays correct on the shared node itself.
TEST(YamlKeys, SharedAliasNodesAreWalkedOnce) {
  const YAML::Node root = YAML::Load(alias_bomb());
  EXPECT_NO_THROW(tracklab::check_unique_keys(root, "bomb.yaml"));
  EXPECT_EQ(error_of("base: &b {k: 1, k: 2}\nuse: [*b, *b]\n"),
            "f.yaml:1: base.k: duplicate key (first at line 1)");
}

// The loader refuses a document whose aliases expand past the node limit, naming the file:
// every reader walks the expanded tree.
TEST(YamlKeys, LoaderRefusesAnAliasBombNamingTheFile) {
  const std::string e = load_error(alias_bomb());
  EXPECT_NE(e.find("bomb.yaml: "), std::string::npos) << e;
  EXPECT_NE(e.find("expands to more than " + std::to_string(tracklab::kYamlMaxNodes) + " nodes"),
            std::string::npos)
      << e;
  // Just under the limit loads: 10 x 10 x ... 5 levels is 10^5 leaves plus the lists.
  std::string small = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 4; ++i) {
    small += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) small += (k ? ", *a" : "*a") + std::to_string(i - 1);
    small += "]\n";
  }
  EXPECT_EQ(load_error(small), "");
}

TEST(YamlKeys, LoaderRefusesTextOverTheSizeLimit) {
  const std::string big(tracklab::kYamlMaxBytes + 1, '#');  // a comment: parses to nothing
  const std::string e = load_error(big);
  EXPECT_EQ(e.rfind("bomb.yaml: ", 0), 0u) << e;
  EXPECT_NE(e.find("over the limit"), std::string::npos) << e;
}

// A file is refused by its size before any of it is read or parsed: a sparse file of a gigabyte
// costs nothing to make and would take minutes and gigabytes to parse.
TEST(YamlKeys, FileOverTheSizeLimitIsRefusedBeforeReading) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "yaml_size";
  std::filesystem::create_directories(dir);
  const auto file = dir / "huge.yaml";
  { std::ofstream(file) << "a: 1\n"; }
  std::filesystem::resize_file(file, std::uintmax_t{1} << 30);
  try {
    tracklab::read_yaml_file(file);
    ADD_FAILURE() << "a 1 GiB YAML was read";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(file.string() + ": ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("over the limit"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(tracklab::read_yaml_file(dir / "missing.yaml").has_value());
  { std::ofstream(dir / "ok.yaml") << "a: 1\n"; }
  EXPECT_EQ(tracklab::read_yaml_file(dir / "ok.yaml").value(), "a: 1\n");
  std::filesystem::remove_all(dir);
}

// An alias inside the node it names is an endless tree: refused, not walked forever.
TEST(YamlKeys, LoaderRefusesAnAliasInsideItsOwnNode) {
  const std::string e = load_error("a: &a [1, *a]\n");
  EXPECT_NE(e.find("bomb.yaml:1: an alias names the node that contains it"), std::string::npos)
      << e;
}
