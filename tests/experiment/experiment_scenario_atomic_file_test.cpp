// Atomic output files: complete or absent, never half-written; errors name the path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sim/core/atomic_file.hpp"
#include "tests/support/temp_dir.hpp"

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

// Places no one can write to, root included (the suite runs as root, where permission bits do
// not stop it): a folder that is a regular file, a read-only /proc.
TEST_F(AtomicFileTest, UnwritablePlacesFailEvenForRoot) {
  std::ofstream(dir_ / "plain") << "a file, not a folder";
  const fs::path under_file = dir_ / "plain/out.csv";
  try {
    write_file_atomically(under_file, "x");
    ADD_FAILURE() << "wrote under a regular file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(under_file.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Not a directory"), std::string::npos) << e.what();
  }
  EXPECT_THROW(AtomicFile{under_file}, std::runtime_error);
  EXPECT_THROW(write_file_atomically("/proc/tracklab-out.csv", "x"), std::runtime_error);
  EXPECT_FALSE(fs::exists("/proc/tracklab-out.csv"));
}

// The temporary is written but cannot take the target's name (a folder is in the way): the
// error names both, and the temporary is kept, since it holds the only copy of the data.
TEST_F(AtomicFileTest, FailedRenameKeepsTheTemporaryAndNamesIt) {
  const fs::path target = dir_ / "log.csv";
  fs::create_directories(target / "occupied");  // rename(2) over a non-empty folder: EISDIR
  fs::path temp;
  try {
    AtomicFile f(target);
    temp = f.temp_path();
    f.write("t,x\n0,1\n");
    f.commit();
    ADD_FAILURE() << "renamed over a folder";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(target.string() + ": cannot rename into place"), std::string::npos) << m;
    EXPECT_NE(m.find(temp.filename().string()), std::string::npos) << m;
  }
  ASSERT_FALSE(temp.empty());
  EXPECT_EQ(read(temp), "t,x\n0,1\n");
  EXPECT_TRUE(fs::is_directory(target / "occupied"));
}

}  // namespace
}  // namespace tracklab
