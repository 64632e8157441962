// Atomic outputs under concurrency and hostile folders: two writers of one path never share a
// temporary (the file ends whole, from one writer), a planted PATH.tmp symlink is not followed,
// and a failed rename keeps the data and names where it is.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sim/core/atomic_file.hpp"
#include "tests/support/files.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using tracklab::AtomicFile;

namespace {

using tracklab::test::slurp;

}  // namespace

TEST(AtomicFileConcurrency, TwoWritersOfOnePathDoNotMix) {
  tracklab::test::TempDir dir("tracklab_atomic");
  const fs::path p = dir.path() / "log.csv";
  const std::string a(300000, 'a'), b(200000, 'b');  // several buffer flushes each
  AtomicFile first(p), second(p);
  EXPECT_NE(first.temp_path(), second.temp_path());
  // Interleaved as two processes would: with one shared O_TRUNC temporary, b's writes would land
  // in a's file (and the first rename would take the second's data).
  for (int i = 0; i < 3; ++i) {
    first.write(a.substr(0, 100000));
    second.write(b.substr(0, 200000 / 3 + (i == 2 ? 200000 % 3 : 0)));
  }
  first.commit();
  EXPECT_EQ(slurp(p), a) << "the first writer's file, whole";
  second.commit();
  EXPECT_EQ(slurp(p), b) << "replaced whole by the second";
  EXPECT_FALSE(fs::exists(first.temp_path()));
  EXPECT_FALSE(fs::exists(second.temp_path()));
}

TEST(AtomicFileConcurrency, PlantedTmpSymlinkIsNotFollowed) {
  tracklab::test::TempDir dir("tracklab_atomic");
  const fs::path victim = dir.path() / "victim.txt";
  std::ofstream(victim) << "precious";
  fs::create_symlink(victim, dir.path() / "log.csv.tmp");
  tracklab::write_file_atomically(dir.path() / "log.csv", "rows");
  EXPECT_EQ(slurp(victim), "precious");
  EXPECT_EQ(slurp(dir.path() / "log.csv"), "rows");
}

TEST(AtomicFileConcurrency, FailedRenameKeepsTheTemporaryAndNamesIt) {
  tracklab::test::TempDir dir("tracklab_atomic");
  const fs::path p = dir.path() / "log.csv";
  fs::create_directories(p / "occupied");  // a non-empty folder cannot be renamed over
  fs::path temp;
  std::string message;
  {
    AtomicFile f(p);
    temp = f.temp_path();
    f.write("the only copy");
    try {
      f.commit();
    } catch (const std::runtime_error& e) {
      message = e.what();
    }
  }  // destroyed uncommitted: must not delete the data
  EXPECT_NE(message.find("cannot rename"), std::string::npos) << message;
  EXPECT_NE(message.find(temp.string()), std::string::npos) << message;
  EXPECT_EQ(slurp(temp), "the only copy");
}

TEST(AtomicFileConcurrency, TemporaryNamesAreRecognised) {
  tracklab::test::TempDir dir("tracklab_atomic");
  AtomicFile f(dir.path() / "log.csv");
  EXPECT_TRUE(tracklab::is_temporary_of(f.temp_path().filename().string(), "log.csv"));
  EXPECT_FALSE(tracklab::is_temporary_of("log.csv", "log.csv"));
  EXPECT_FALSE(tracklab::is_temporary_of("log.csv.tmp", "log.csv"));
  EXPECT_FALSE(tracklab::is_temporary_of("metrics.json.1-2.tmp", "log.csv"));
  EXPECT_FALSE(tracklab::is_temporary_of("log.csv.x-2.tmp", "log.csv"));
}
