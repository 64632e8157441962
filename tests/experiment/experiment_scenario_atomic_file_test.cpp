// Atomic output files: complete or absent, never half-written; errors name the path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/temp_dir.hpp"
#include "core/atomic_file.hpp"

namespace tracklab {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  static std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  test::TempDir tmp_{"tracklab_atomic"};
  fs::path dir_ = tmp_.path();
};

TEST_F(AtomicFileTest, WritesAndReplaces) {
  fs::path p = dir_ / "metrics.json";
  write_file_atomically(p, "first");
  EXPECT_EQ(read(p), "first");
  write_file_atomically(p, "second, longer");
  EXPECT_EQ(read(p), "second, longer");
  EXPECT_FALSE(fs::exists(dir_ / "metrics.json.tmp"));
}

TEST_F(AtomicFileTest, StreamsLargeContentAndAppearsOnlyOnCommit) {
  fs::path p = dir_ / "log.csv";
  std::string expected;
  {
    AtomicFile f(p);
    EXPECT_EQ(f.temp_path().parent_path(), dir_);  // a name of its own beside the target
    EXPECT_TRUE(is_temporary_of(f.temp_path().filename().string(), "log.csv"));
    for (int i = 0; i < 20000; ++i) {  // ~250 kB: several buffer flushes
      std::string row = std::to_string(i) + ",0.1,0.2\n";
      f.write(row);
      expected += row;
    }
    f.write(std::string(200000, 'x'));  // one write larger than the buffer
    expected += std::string(200000, 'x');
    EXPECT_FALSE(fs::exists(p)) << "visible before commit";
    EXPECT_TRUE(fs::exists(f.temp_path()));
    f.commit();
    EXPECT_TRUE(f.committed());
    EXPECT_THROW(f.write("more"), std::runtime_error);
    EXPECT_THROW(f.commit(), std::runtime_error);
  }
  EXPECT_EQ(read(p), expected);
  EXPECT_FALSE(fs::exists(dir_ / "log.csv.tmp"));
}

TEST_F(AtomicFileTest, WithoutCommitLeavesNothingAndKeepsTheOldFile) {
  fs::path p = dir_ / "run.yaml";
  write_file_atomically(p, "old");
  {
    AtomicFile f(p);
    f.write("new but unfinished");
  }  // e.g. an exception unwound the run
  EXPECT_EQ(read(p), "old");
  EXPECT_FALSE(fs::exists(dir_ / "run.yaml.tmp"));
}

TEST_F(AtomicFileTest, ErrorsNameThePath) {
  fs::path missing = dir_ / "no/such/dir/out.csv";
  try {
    write_file_atomically(missing, "x");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
  }
  if (::geteuid() != 0) {  // root writes anywhere: the permission case needs a normal user
    fs::permissions(dir_, fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_THROW(write_file_atomically(dir_ / "ro.csv", "x"), std::runtime_error);
  }
}

}  // namespace
}  // namespace tracklab
