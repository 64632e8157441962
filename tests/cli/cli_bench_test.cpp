// `tracklab bench` as a user runs it: one controller under two names on a one-task suite of
// 2 s runs gives "No significant difference" first in leaderboard.md and index.html, a tuned
// entry takes its gains from --params, and bad flags or suites are refused naming the flag or
// the file and line, with no output folder left behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/cli.hpp"

namespace fs = std::filesystem;
using tracklab::test::slurp;
using tracklab::test::TempDir;

namespace {

using tracklab::test::tracklab;

// One task, 3 robots (their mass drawn), 2 s runs.
fs::path tiny_suite(const fs::path& dir) {
  const fs::path f = dir / "tiny.yaml";
  std::ofstream(f) << "suite: tiny\nversion: 2\ntasks:\n  - name: square\n    config: "
                   << tracklab::test::world("paper-square.yaml")
                   << "\n    samples: 3\n    set: [duration=2]\n"
                      "    random: {robot.mass_scale: \"normal(1,0.03)\"}\n";
  return f;
}

TEST(CliBench, OneControllerUnderTwoNamesIsNoDifferentAndTheVerdictComesFirst) {
  TempDir tmp("cli_bench");
  const fs::path out = tmp.path() / "o";
  std::ofstream(tmp.path() / "tuned.yaml") << "controller:\n  name: lacr\n  k_x: 0.95\n";
  const auto r = tracklab("bench --suite " + tiny_suite(tmp.path()).string() +
                          " --controllers lacr@a,lacr@b,lacr@tuned --params lacr@tuned=" +
                          (tmp.path() / "tuned.yaml").string() + " --jobs 2 --out " + out.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::string md = slurp(out / "leaderboard.md");
  EXPECT_EQ(md.rfind("Suite `tiny` version 2, 1 tasks, seed 1, baseline `lacr@a`.\n\n", 0), 0u)
      << md;
  // lacr@b runs what lacr@a runs: rank 1 together, whatever lacr@tuned does.
  EXPECT_NE(md.find("| 1 | lacr@b | 1.000 [1.000, 1.000] | 0 | 0 | 3 | 0 |"), std::string::npos)
      << md;
  // Three runs cannot reach 5 % (the exact two-sided p is at least 2/8): nothing is significant.
  EXPECT_NE(md.find("No significant difference"), std::string::npos) << md;
  const std::string html = slurp(out / "index.html");
  ASSERT_NE(html.find("No significant difference"), std::string::npos);
  EXPECT_LT(html.find("No significant difference"), html.find("Leaderboard"));
  // The tuned entry's gain is part of the benchmark's record.
  EXPECT_NE(slurp(out / "bench.yaml").find("controller.k_x=0.95"), std::string::npos);
  // 9 runs and a header.
  const std::string runs = slurp(out / "runs.csv");
  EXPECT_EQ(std::count(runs.begin(), runs.end(), '\n'), 10);
}

TEST(CliBench, BadFlagsAndSuitesAreRefusedWithNothingWritten) {
  TempDir tmp("cli_bench");
  const std::string suite = tiny_suite(tmp.path()).string();
  const fs::path out = tmp.path() / "o";
  auto r = tracklab("bench --suite " + suite + " --controllers lacr --params pi=x.yaml --out " +
                    out.string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("--params pi=x.yaml: pi is not one of --controllers"), std::string::npos)
      << r.output;
  r = tracklab("bench --suite " + suite + " --controllers lacr,pi --baseline zz --out " +
               out.string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("--baseline zz: not one of the controllers"), std::string::npos)
      << r.output;
  r = tracklab("bench --suite " + suite + " --controllers lacr,lacr --out " + out.string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("lacr is given twice"), std::string::npos) << r.output;
  const fs::path bad = tmp.path() / "bad.yaml";
  std::ofstream(bad) << "suite: b\nversion: 1\ntasks:\n  - name: a\n    seed: 3\n";
  r = tracklab("bench --suite " + bad.string() + " --controllers lacr --out " + out.string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find(bad.string() + ":5: tasks[0].seed: not a task key"), std::string::npos)
      << r.output;
  // A task whose scenario key is misspelt: refused before any run, naming the task.
  std::ofstream(bad) << "suite: b\nversion: 1\ntasks:\n  - name: a\n    set: [durashun=2]\n";
  r = tracklab("bench --suite " + bad.string() + " --controllers lacr --out " + out.string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("task a, lacr: "), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
