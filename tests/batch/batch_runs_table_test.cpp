// runs.csv: whole rows only after a kill, a torn row cut off on resume, RFC 4180 quoting, and a
// final file sorted by index whatever order the rows arrived in.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sim/batch/runs_table.hpp"

namespace tracklab::session {
namespace {

namespace fs = std::filesystem;

class RunsTableTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ = (fs::temp_directory_path() / "tracklab_runs_XXXXXX").string();
    ASSERT_NE(::mkdtemp(templ.data()), nullptr);
    dir_ = templ;
  }
  void TearDown() override { fs::remove_all(dir_); }
  static std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  static void write(const fs::path& p, const std::string& s) {
    std::ofstream(p, std::ios::binary) << s;
  }
  fs::path dir_;
  const std::vector<std::string> header_{"index", "seed", "status", "error"};
};

TEST(CsvField, QuotesPerRfc4180) {
  EXPECT_EQ(csv_field("plain"), "plain");
  EXPECT_EQ(csv_field(""), "");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(csv_field("cr\r"), "\"cr\r\"");
  EXPECT_EQ(csv_line({"1", "x,y", ""}), "1,\"x,y\",\n");
}

TEST_F(RunsTableTest, CreatesWithHeaderAndAppendsWholeRows) {
  const fs::path p = dir_ / "runs.csv.partial";
  {
    RunsTable table(p, header_);
    EXPECT_EQ(read(p), "index,seed,status,error\n");
    table.append({"2", "7", "ok", ""});
    table.append({"0", "5", "failed", "controller: k_x, out of range"});
    EXPECT_TRUE(table.has(2));
    EXPECT_FALSE(table.has(1));
  }
  EXPECT_EQ(read(p),
            "index,seed,status,error\n"
            "2,7,ok,\n"
            "0,5,failed,\"controller: k_x, out of range\"\n");
  EXPECT_EQ(read_completed(p), (std::set<std::size_t>{0, 2}));
}

TEST_F(RunsTableTest, RefusesBadRows) {
  RunsTable table(dir_ / "runs.csv.partial", header_);
  EXPECT_THROW(table.append({"1", "2", "ok"}), std::invalid_argument);       // 3 fields of 4
  EXPECT_THROW(table.append({"-1", "2", "ok", ""}), std::invalid_argument);  // not an index
  table.append({"1", "2", "ok", ""});
  EXPECT_THROW(table.append({"1", "2", "ok", ""}), std::invalid_argument);  // repeated
}

TEST_F(RunsTableTest, TornLastRowIsIgnoredThenCutOffOnResume) {
  const fs::path p = dir_ / "runs.csv.partial";
  const std::string whole =
      "index,seed,status,error\n"
      "3,1,ok,\n"
      "1,1,failed,\"multi\nline, quoted\"\n";
  // What a kill mid-write can leave: a row without its "\n", or stopped inside a quoted field.
  for (const std::string torn : {"0,1,o", "0,1,failed,\"half\n", "0,1,ok,", "0,1,ok,\"\""}) {
    SCOPED_TRACE(torn);
    write(p, whole + torn);
    EXPECT_EQ(read_completed(p), (std::set<std::size_t>{1, 3}));
    EXPECT_EQ(read_runs(p).complete_bytes, whole.size());
    {
      RunsTable table(p, header_);  // resume
      EXPECT_EQ(table.completed(), (std::set<std::size_t>{1, 3}));
      EXPECT_EQ(read(p), whole) << "torn row not cut off";
      table.append({"0", "1", "ok", ""});
    }
    EXPECT_EQ(read(p), whole + "0,1,ok,\n");
  }
}

TEST_F(RunsTableTest, CompleteLastRowWithWrongFieldCountCountsAsTorn) {
  const fs::path p = dir_ / "runs.csv.partial";
  write(p, "index,seed,status,error\n4,1,ok,\n5,1\n");
  EXPECT_EQ(read_completed(p), (std::set<std::size_t>{4}));
  // The same row with more after it is not a torn tail but corruption, named by its line.
  write(p, "index,seed,status,error\n4,1,ok,\n5,1\n6,1,ok,\n");
  try {
    read_completed(p);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("runs.csv.partial:3: row has 2 fields, the header 4"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(RunsTableTest, ResumeRefusesAnotherSweepsFile) {
  const fs::path p = dir_ / "runs.csv.partial";
  { RunsTable table(p, header_); }
  EXPECT_THROW(RunsTable(p, {"index", "seed", "status", "error", "ise.truth.e_x"}),
               std::runtime_error);
}

TEST_F(RunsTableTest, FinalFileSortedAndIdenticalWhateverTheArrivalOrder) {
  std::vector<std::vector<std::string>> rows;
  for (int i = 0; i < 12; ++i)
    rows.push_back({std::to_string(i), std::to_string(1000 + i), i % 5 ? "ok" : "failed",
                    i % 5 ? "" : "diverged, \"e_x\" > 10 m"});
  const auto sweep = [&](const std::string& name, std::vector<std::size_t> order) {
    const fs::path partial = dir_ / (name + ".partial"), out = dir_ / name;
    RunsTable table(partial, header_);
    for (std::size_t i : order) table.append(rows[i]);
    write_sorted(partial, out);
    EXPECT_FALSE(fs::exists(dir_ / (name + ".tmp")));
    return read(out);
  };
  const std::string forward = sweep("a.csv", {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11});
  const std::string shuffled = sweep("b.csv", {7, 11, 0, 3, 10, 1, 5, 9, 2, 8, 4, 6});
  EXPECT_EQ(forward, shuffled);
  std::string expected = "index,seed,status,error\n";
  for (const auto& r : rows) expected += csv_line(r);
  EXPECT_EQ(forward, expected);  // numeric order: 10 and 11 after 9
}

TEST_F(RunsTableTest, ConcurrentAppendsKeepRowsWhole) {
  const fs::path p = dir_ / "runs.csv.partial";
  {
    RunsTable table(p, header_);
    std::vector<std::thread> workers;
    for (int w = 0; w < 4; ++w)
      workers.emplace_back([&, w] {
        for (int i = w; i < 200; i += 4)
          table.append({std::to_string(i), "1", "ok", std::string(100, 'a' + w)});
      });
    for (auto& t : workers) t.join();
  }
  const RunsFile file = read_runs(p);
  ASSERT_EQ(file.rows.size(), 200u);
  EXPECT_EQ(file.complete_bytes, fs::file_size(p));
  for (const auto& [index, row] : file.rows)
    EXPECT_EQ(row, csv_line({std::to_string(index), "1", "ok",
                             std::string(100, static_cast<char>('a' + index % 4))}));
}

TEST_F(RunsTableTest, SigkillMidSweepLeavesWholeRowsAndResumeCompletesThem) {
  const fs::path p = dir_ / "runs.csv.partial";
  const auto row = [](std::size_t i) {
    return std::vector<std::string>{std::to_string(i), "1", "ok", std::string(3000, 'x')};
  };
  { RunsTable table(p, header_); }  // created before the child starts, so it only appends
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {  // never returns into the test runner, whatever happens
    try {
      RunsTable table(p, header_);
      for (std::size_t i = 0;; ++i) table.append(row(i));
    } catch (...) {
    }
    ::_exit(1);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));

  const RunsFile file = read_runs(p);
  ASSERT_GT(file.rows.size(), 0u) << "the child wrote nothing in 100 ms";
  std::size_t expected_index = 0;
  for (const auto& [index, line] : file.rows) {
    EXPECT_EQ(index, expected_index++);
    EXPECT_EQ(line, csv_line(row(index)));
  }
  RunsTable table(p, header_);
  EXPECT_EQ(fs::file_size(p), file.complete_bytes);
  for (std::size_t i = 0; i < file.rows.size() + 3; ++i)
    if (!table.has(i)) table.append(row(i));
  EXPECT_EQ(read_completed(p).size(), file.rows.size() + 3);
}

TEST_F(RunsTableTest, MissingFileAndHeader) {
  EXPECT_TRUE(read_completed(dir_ / "absent.csv").empty());
  EXPECT_THROW(read_runs(dir_ / "absent.csv"), std::runtime_error);
  write(dir_ / "empty.csv", "");
  EXPECT_THROW(read_runs(dir_ / "empty.csv"), std::runtime_error);
}

}  // namespace
}  // namespace tracklab::session
