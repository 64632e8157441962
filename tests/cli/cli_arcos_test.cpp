// The same controller, the same command line, the same logs on a robot behind ARCOS: `tracklab
// run --backend arcos --lockstep` drives `tracklab serve --lockstep` over loopback TCP through
// the paper's square, and `serve` itself: the port it bound, its deadlines, its signals.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/command.hpp"
#include "tests/support/process.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using tracklab::test::run_command;
using tracklab::test::slurp;
using tracklab::test::TempDir;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

// `tracklab serve ARGS` as a child process whose output the test reads line by line.
class Serve : public tracklab::test::Process {
 public:
  explicit Serve(const std::vector<std::string>& args) : Process(argv(args)) {}
  // The kernel-chosen ports, robot 0 first, from the "listening on HOST:PORT" lines.
  std::vector<int> ports(int robots) {
    std::vector<int> p;
    for (int i = 0; i < robots; ++i) {
      auto m = wait_for(std::regex("robot " + std::to_string(i) +
                                   " \\(port \\d+\\): listening on 127\\.0\\.0\\.1:(\\d+)"),
                        60s);
      if (m.empty()) return {};
      p.push_back(std::stoi(m[1]));
    }
    return p;
  }

 private:
  static std::vector<std::string> argv(const std::vector<std::string>& args) {
    std::vector<std::string> v{TRACKLAB_EXE, "serve"};
    v.insert(v.end(), args.begin(), args.end());
    return v;
  }
};

// ISE against odometry, the one source both backends have, from a metrics.json.
std::array<double, 4> odometry_ise(const fs::path& metrics) {
  const std::string text = slurp(metrics);
  const std::regex re(
      "\"ise\": \\{\"truth\": (?:null|\\{[^}]*\\}), \"odometry\": \\{\"e_x\": ([^,]+), \"e_y\": "
      "([^,]+), \"e_v\": ([^,]+), \"e_w\": ([^}]+)\\}");
  std::smatch m;
  if (!std::regex_search(text, m, re)) ADD_FAILURE() << "no odometry ISE in " << metrics;
  std::array<double, 4> out{};
  for (int i = 0; i < 4 && m.size() == 5; ++i) out[i] = std::stod(m[i + 1]);
  return out;
}

// A CSV's data rows (header dropped).
std::vector<std::string> rows(const std::string& csv) {
  std::vector<std::string> out;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

// The first n comma-separated fields of a row.
std::string head_columns(const std::string& row, int n) {
  std::size_t at = 0;
  for (int i = 0; i < n && at != std::string::npos; ++i) at = row.find(',', at + 1);
  return row.substr(0, at);
}

// Whether a log row's command (v_cmd, w_cmd: columns 11 and 12) is whole mm/s and deg/s, so
// VEL and RVEL carry it without rounding.
bool carried_exactly(const std::string& row) {
  std::vector<double> f;
  std::istringstream in(row);
  std::string x;
  while (std::getline(in, x, ',')) f.push_back(x.empty() ? 0 : std::stod(x));
  if (f.size() < 12) return false;
  const double mm = f[10] * 1000, deg = f[11] * 180 / M_PI;
  return std::abs(mm - std::round(mm)) < 1e-6 && std::abs(deg - std::round(deg)) < 1e-6;
}

const std::string kCommon = " --controller lacr --trajectory square --no-plots --out ";

// Runs lacr on the square through `serve --lockstep [serve_extra]` into dir/name, with run_extra
// on the run's command line; the exit code of the run.
int arcos_run(const fs::path& dir, const std::string& name, std::string* serve_output = nullptr,
              const std::vector<std::string>& serve_extra = {}, const std::string& run_extra = "") {
  // --speed caps the pace only: in lockstep the world waits for the client, whatever the pace.
  std::vector<std::string> args{"--listen", "127.0.0.1:0", "--lockstep", "--speed",
                                "1000",     "--duration",  "300"};
  args.insert(args.end(), serve_extra.begin(), serve_extra.end());
  Serve serve(args);
  const auto ports = serve.ports(1);
  if (ports.empty()) {
    ADD_FAILURE() << "serve printed no port:\n" << serve.output();
    return -1;
  }
  // No soft start, as the direct simulation has none (arcos's default ramps the caps over 1 s).
  const auto r = run_command(
      TRACKLAB_EXE, "run --backend arcos --lockstep --soft-start 0 --connect 127.0.0.1:" +
                        std::to_string(ports[0]) + run_extra + kCommon + (dir / name).string());
  EXPECT_EQ(serve.signal_and_wait(SIGINT), 0) << serve.output();
  if (serve_output) *serve_output = serve.output();
  if (r.rc != 0) ADD_FAILURE() << r.output;
  return r.rc;
}

// The served log against the direct one: the same number of rows, and the first 12 columns
// identical until the first command VEL or RVEL cannot carry exactly and for two more periods
// (the profile's command latency delays its effect). Returns that row's index.
std::size_t expect_identical_prefix(const std::string& arcos_log, const std::string& sim_log) {
  const auto sim_rows = rows(sim_log);
  const auto arcos_rows = rows(arcos_log);
  EXPECT_EQ(arcos_rows.size(), sim_rows.size());
  std::size_t first_rounded = 0;
  while (first_rounded < sim_rows.size() && carried_exactly(sim_rows[first_rounded]))
    ++first_rounded;
  EXPECT_LT(first_rounded + 2, std::min(sim_rows.size(), arcos_rows.size()));
  for (std::size_t k = 0;
       k <= first_rounded + 2 && k < std::min(sim_rows.size(), arcos_rows.size()); ++k)
    EXPECT_EQ(head_columns(arcos_rows[k], 12), head_columns(sim_rows[k], 12)) << "row " << k;
  return first_rounded;
}

TEST(Arcos, LockstepSquareThroughTheServerMatchesTheDirectSimulation) {
  const TempDir tmp("tracklab_arcos");
  const fs::path dir = tmp.path();
  std::string served;
  ASSERT_EQ(arcos_run(dir, "arcos", &served), 0);
  EXPECT_NE(served.find("lockstep: the world waits for this client's STEP"), std::string::npos)
      << served;
  ASSERT_EQ(run_command(TRACKLAB_EXE, "run" + kCommon + (dir / "sim").string()).rc, 0);

  // Same columns; the hardware log leaves the ground-truth columns empty.
  const std::string log = slurp(dir / "arcos/log.csv");
  const std::string header = log.substr(0, log.find('\n'));
  EXPECT_EQ(header, slurp(dir / "sim/log.csv").substr(0, header.size()));
  const std::size_t row_start = log.find('\n') + 1;
  const std::string second_row = log.substr(row_start, log.find('\n', row_start) - row_start);
  EXPECT_NE(second_row.find(",,,,"), std::string::npos) << second_row;

  // Lockstep is deterministic: a second run through a second server is the same, byte for byte.
  ASSERT_EQ(arcos_run(dir, "again"), 0);
  EXPECT_EQ(slurp(dir / "again/log.csv"), log);

  // Exactly aligned: the served world applies each command at the simulated instant of the
  // report it answers, as the direct run does; the client's t = 0 is the instant it opened
  // (STEP 0), where the robot was placed, as the direct run's; the floor is the same (the
  // scenario's default); and the direct run's reports are quantised as a SIP is (mm,
  // 2 pi/4096 rad, mm/s, ROTVEL's 0.1 deg/s). So the two logs are identical, column for column,
  // until the first command that VEL (whole mm/s) or RVEL (whole deg/s) cannot carry exactly,
  // and for two more periods after it: the profile's command latency delays its effect.
  expect_identical_prefix(log, slurp(dir / "sim/log.csv"));

  // After that the protocol's rounding is a perturbation of half a quantum per command, and
  // lacr's closed loop spreads it (its inner loop differentiates the 1 mm/s speed reports; one
  // flipped millimetre of x at 3.1 s is where the served run leaves the direct one). The ISE
  // here is a mean square (eq. 43 divided by t_f), so by the triangle inequality
  // |sqrt(ISE_a) - sqrt(ISE_s)| <= RMS(e_a - e_s): the question is how far the loop carries a
  // half-quantum perturbation. Measured on the direct simulation itself: started half a
  // position quantum (0.5 mm) off in x or y, or half an angle quantum (pi/4096 rad) off in
  // heading, each way. Once perturbed the runs decorrelate, so the served run, perturbed every
  // period, lands in the same spread: allowed twice the widest of the six.
  const auto a = odometry_ise(dir / "arcos/metrics.json");
  const auto s = odometry_ise(dir / "sim/metrics.json");
  std::array<double, 4> spread{};
  const char* offsets[] = {"x=0.0005",  "x=-0.0005",      "y=0.0005",
                           "y=-0.0005", "theta=0.000767", "theta=-0.000767"};
  for (const char* o : offsets) {
    const fs::path out = dir / ("perturbed-" + std::string(o));
    ASSERT_EQ(run_command(TRACKLAB_EXE,
                          "run --set initial_offset." + std::string(o) + kCommon + out.string())
                  .rc,
              0);
    const auto p = odometry_ise(out / "metrics.json");
    for (int i = 0; i < 4; ++i)
      spread[i] = std::max(spread[i], std::abs(std::sqrt(p[i]) - std::sqrt(s[i])));
  }
  const char* names[] = {"e_x", "e_y", "e_v", "e_w"};
  for (int i = 0; i < 4; ++i) {
    const double diff = std::abs(std::sqrt(a[i]) - std::sqrt(s[i]));
    std::printf("[ measured ] %s ISE: arcos %.5g, sim %.5g; |sqrt diff| %.3g, perturbed %.3g\n",
                names[i], a[i], s[i], diff, spread[i]);
    EXPECT_GT(spread[i], 0) << names[i];  // a perturbation that changes nothing tests nothing
    EXPECT_LE(diff, 2 * spread[i]) << names[i];
  }
}

// The same at 200 Hz physics (one step per servo tick; the profile's is 400 Hz), where the served
// run used to leave the direct one at row 2 (v 0.027 against 0.028 m/s: its run started 0.3 s
// after the robot was placed, on a 0.9 floor against run's 0.8). 5 s of the square: the prefix
// ends at row 13.
TEST(Arcos, LockstepMatchesTheDirectSimulationAtAnotherPhysicsRate) {
  const TempDir tmp("tracklab_arcos200");
  const fs::path dir = tmp.path();
  // The profile at 200 Hz, its URDF by absolute path (the copy lives in the temp folder).
  const fs::path src = fs::path(TRACKLAB_SOURCE_DIR) / "robots/pioneer3dx";
  std::string text = slurp(src / "profile.yaml");
  const std::string before = text;
  text = std::regex_replace(text, std::regex("\n  rate: [0-9.]+"), "\n  rate: 200.0");
  text = std::regex_replace(text, std::regex("\nurdf: *([^ #\n]+)"),
                            "\nurdf: " + src.string() + "/$1");
  ASSERT_EQ(before.find("\n  rate: 200.0"), std::string::npos);
  ASSERT_NE(text.find("\n  rate: 200.0"), std::string::npos);
  ASSERT_NE(text, before);
  const fs::path profile = dir / "p200.yaml";
  std::ofstream(profile) << text;
  const std::string duration = " --duration 5";
  ASSERT_EQ(arcos_run(dir, "arcos", nullptr, {"--profile", profile.string()}, duration), 0);
  ASSERT_EQ(run_command(TRACKLAB_EXE, "run --set robot.profile=" + profile.string() + duration +
                                          kCommon + (dir / "sim").string())
                .rc,
            0);
  // lacr asks for the 1 m/s limit, carried exactly, until row 11: rows 0-13 are compared.
  EXPECT_GE(expect_identical_prefix(slurp(dir / "arcos/log.csv"), slurp(dir / "sim/log.csv")), 10u);
}

// serve prints the port the kernel gave it, closes a silent client after --handshake-timeout,
// and stops on SIGHUP as on SIGINT, commanding the connected robot to stop first.
TEST(Arcos, ServeReportsItsPortFreesASilentRobotAndStopsOnHangup) {
  Serve serve({"--listen", "127.0.0.1:0", "--robots", "2", "--handshake-timeout", "0.3",
               "--idle-timeout", "0.5", "--physics", "firmware"});
  const auto ports = serve.ports(2);
  ASSERT_EQ(ports.size(), 2u) << serve.output();
  EXPECT_NE(ports[0], ports[1]);

  // A client that connects and says nothing is closed after 0.3 s.
  const std::string silent =
      "exec 3<>/dev/tcp/127.0.0.1/" + std::to_string(ports[0]) + "; cat <&3 >/dev/null";
  const auto t0 = Clock::now();
  const auto r = run_command("timeout 20 bash -c", "'" + silent + "'");
  const double took = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(r.rc, 0) << "the server never closed the silent client";
  EXPECT_GE(took, 0.3);
  EXPECT_LT(took, 5.0);
  EXPECT_FALSE(
      serve.wait_for(std::regex("closing connection: no handshake .* within 0.3 s"), 5s).empty())
      << serve.output();

  // A client that stays connected, open; then SIGHUP.
  const std::string open_client = "exec 3<>/dev/tcp/127.0.0.1/" + std::to_string(ports[1]) +
                                  "; printf '\\xfa\\xfb\\x03\\x00\\x00\\x00\\xfa\\xfb\\x03\\x01"
                                  "\\x00\\x01\\xfa\\xfb\\x03\\x02\\x00\\x02\\xfa\\xfb\\x03\\x01"
                                  "\\x00\\x01' >&3; while printf '\\xfa\\xfb\\x03\\x00\\x00\\x00'"
                                  " >&3 2>/dev/null; do sleep 0.1; done";
  FILE* client = popen(("bash -c \"" + open_client + "\" >/dev/null 2>&1").c_str(), "r");
  ASSERT_NE(client, nullptr);
  EXPECT_FALSE(serve.wait_for(std::regex("robot 1 .* client .* connected"), 10s).empty())
      << serve.output();
  EXPECT_EQ(serve.signal_and_wait(SIGHUP), 0) << serve.output();
  EXPECT_NE(serve.output().find("robot 1 (port " + std::to_string(ports[1]) +
                                "): commanded to stop: the server is shutting down"),
            std::string::npos)
      << serve.output();
  EXPECT_NE(serve.output().find("serve: stopped"), std::string::npos) << serve.output();
  pclose(client);  // its writes fail once the server is gone: the loop ends
}

TEST(Arcos, ServeHelpStatesTheDeadlines) {
  const auto r = run_command(TRACKLAB_EXE, "serve --help");
  EXPECT_EQ(r.rc, 0);
  EXPECT_NE(r.output.find("--handshake-timeout"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--idle-timeout"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--lockstep"), std::string::npos) << r.output;
  // The defaults, 5 s and 8 s, are printed with the flags.
  EXPECT_TRUE(std::regex_search(r.output, std::regex("--handshake-timeout[^\\n]*\\(default 5\\)")));
  EXPECT_TRUE(std::regex_search(r.output, std::regex("--idle-timeout[^\\n]*\\(default 8\\)")));
}

}  // namespace
