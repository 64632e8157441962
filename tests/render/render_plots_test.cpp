// The figures from log.csv: the CSV reader's errors, the run label, and PNG / SVG files that are
// real (PNG decodes and is not blank, SVG carries the axis labels).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>

#include "render/plots.hpp"
#include "render/image.hpp"

namespace tr = tracklab::render;
namespace fs = std::filesystem;

namespace {

const char* kHeader =
    "t,x_ref,y_ref,x,y,theta,v,w,v_ref,w_ref,v_cmd,w_cmd,x_true,y_true,theta_true,v_true,w_true\n";

fs::path dir(const std::string& name) {
  const fs::path d = fs::path(TRACKLAB_BINARY_DIR) / "render_test_plots" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A circle of radius 2 at 0.3 m/s, tracked with a decaying radial offset; truth optional.
void write_run(const fs::path& file, bool truth, double offset) {
  std::ofstream f(file);
  f << kHeader;
  const double r = 2, v = 0.3, w = v / r;
  for (int k = 0; k <= 400; ++k) {
    const double t = 0.1 * k, a = w * t, e = offset * std::exp(-t / 5);
    const double xr = r * std::sin(a), yr = r * (1 - std::cos(a));
    const double x = (r + e) * std::sin(a), y = r - (r + e) * std::cos(a);
    // Measured speeds a little off the references, by an amount of the run's own: two runs'
    // speed curves do not lie on top of each other.
    const double vm = v * (1 + 0.2 * offset), wm = w * (1 + 0.2 * offset);
    f << t << ',' << xr << ',' << yr << ',' << x << ',' << y << ',' << a << ',' << vm << ',' << wm
      << ',' << v << ',' << w << ',' << v * 1.01 << ',' << w;
    if (truth) {
      f << ',' << x + 0.01 << ',' << y << ',' << a << ',' << vm << ',' << wm << '\n';
    } else {
      f << ",,,,,\n";
    }
  }
}

// The SVG's character data as an XML reader sees it: PLplot's svg driver writes every character
// of a text as a reference (&#x78;), so references are decoded (to UTF-8) before searching.
std::string decode_references(const std::string& svg) {
  std::string out;
  for (std::size_t i = 0; i < svg.size();) {
    if (svg.compare(i, 3, "&#x") == 0) {
      const auto end = svg.find(';', i);
      const unsigned long cp = std::stoul(svg.substr(i + 3, end - i - 3), nullptr, 16);
      if (cp < 0x80) {
        out += char(cp);
      } else if (cp < 0x800) {
        out += char(0xC0 | (cp >> 6)), out += char(0x80 | (cp & 0x3F));
      } else {
        out += char(0xE0 | (cp >> 12)), out += char(0x80 | ((cp >> 6) & 0x3F)),
            out += char(0x80 | (cp & 0x3F));
      }
      i = end + 1;
    } else {
      out += svg[i++];
    }
  }
  return out;
}

// How many image columns hold a pixel within 24 per channel of `rgb` (anti-aliased edges
// blend into the background; the middle of a 2 px line keeps its colour).
int colour_columns(const tr::Image& img, const std::array<int, 3>& rgb) {
  int n = 0;
  for (int x = 0; x < img.width; ++x) {
    for (int y = 0; y < img.height; ++y) {
      const std::size_t i = 4 * (static_cast<std::size_t>(y) * img.width + x);
      if (std::abs(img.rgba[i] - rgb[0]) < 24 && std::abs(img.rgba[i + 1] - rgb[1]) < 24 &&
          std::abs(img.rgba[i + 2] - rgb[2]) < 24) {
        ++n;
        break;
      }
    }
  }
  return n;
}

std::string error_of(const fs::path& file) {
  try {
    tr::read_log_csv(file);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Plots, CsvReaderReadsColumnsAndTruth) {
  const fs::path d = dir("reader");
  write_run(d / "sim.csv", true, 0.5);
  write_run(d / "hw.csv", false, 0.5);
  const tr::RunLog sim = tr::read_log_csv(d / "sim.csv");
  ASSERT_EQ(sim.t.size(), 401u);
  EXPECT_TRUE(sim.has_truth);
  EXPECT_NEAR(sim.t[10], 1.0, 1e-12);
  EXPECT_NEAR(sim.v_cmd[0], 0.303, 1e-12);
  EXPECT_NEAR(sim.x_true[0] - sim.x[0], 0.01, 1e-9);
  const tr::RunLog hw = tr::read_log_csv(d / "hw.csv");
  EXPECT_FALSE(hw.has_truth);
  EXPECT_TRUE(std::isnan(hw.x_true[5]));
}

TEST(Plots, CsvErrorsNameFileAndLine) {
  const fs::path d = dir("errors");
  std::ofstream(d / "nocol.csv") << "t,x_ref,y_ref,x,y\n0,0,0,0,0\n";
  std::ofstream(d / "badnum.csv") << kHeader << "0,0,0,0,0,0,0,0,0,0,0,0,,,,,\n"
                                  << "0.1,0,0,zero,0,0,0,0,0,0,0,0,,,,,\n";
  std::ofstream(d / "short.csv") << kHeader << "0,0,0\n";
  std::ofstream(d / "empty.csv") << "";
  std::string m = error_of(d / "nocol.csv");
  EXPECT_NE(m.find((d / "nocol.csv").string() + ":1:"), std::string::npos) << m;
  EXPECT_NE(m.find("theta"), std::string::npos) << m;
  m = error_of(d / "badnum.csv");
  EXPECT_NE(m.find("badnum.csv:3:"), std::string::npos) << m;
  EXPECT_NE(m.find("'zero'"), std::string::npos) << m;
  m = error_of(d / "short.csv");
  EXPECT_NE(m.find("short.csv:2:"), std::string::npos) << m;
  EXPECT_NE(error_of(d / "empty.csv").find("empty"), std::string::npos);
  EXPECT_NE(error_of(d / "missing.csv").find("missing.csv"), std::string::npos);
}

// A value no axis can span (1e308 overflowed the range and PLplot drew a blank figure, with exit
// 0) is refused naming the line and the column; 1e12 is the largest drawn.
TEST(Plots, ValuesBeyondWhatAFigureCanShowAreRefused) {
  const fs::path d = dir("huge");
  std::ofstream(d / "huge.csv") << kHeader << "0,0,0,0,0,0,0,0,0,0,0,0,,,,,\n"
                                << "0.1,0,0,1e308,0,0,0,0,0,0,0,0,,,,,\n";
  std::ofstream(d / "edge.csv") << kHeader << "0,0,0,0,0,0,0,0,0,0,0,0,,,,,\n"
                                << "0.1,0,0,1e12,0,0,0,0,0,0,0,-1e12,,,,,\n";
  const std::string m = error_of(d / "huge.csv");
  EXPECT_NE(m.find("huge.csv:3: column 'x': 1e308 is beyond +-1e12"), std::string::npos) << m;
  EXPECT_EQ(error_of(d / "edge.csv"), "");
}

TEST(Plots, RunLabelComesFromRunYamlOrTheFolder) {
  const fs::path a = dir("lacr-run");
  std::ofstream(a / "run.yaml") << "T: 0.1\ncontroller:\n  name: pi\n  kp_v: 1.0\n";
  EXPECT_EQ(tr::run_label(a), "pi");
  const fs::path b = dir("lacr-kinematic");
  EXPECT_EQ(tr::run_label(b), "lacr-kinematic");
}

TEST(Plots, FiguresAreWrittenAndNotBlank) {
  const fs::path d = dir("figures");
  write_run(d / "a.csv", true, 0.5);
  write_run(d / "b.csv", false, -0.3);
  std::vector<tr::RunLog> runs{tr::read_log_csv(d / "a.csv"), tr::read_log_csv(d / "b.csv")};
  runs[0].label = "lacr";
  runs[1].label = "pi";
  const auto files = tr::write_figures(runs, d / "out");
  ASSERT_EQ(files.size(), 6u);
  for (const auto& f : files) {
    ASSERT_TRUE(fs::exists(f)) << f;
    if (f.extension() == ".png") {
      const tr::Image img = tr::read_png(f);
      EXPECT_EQ(img.width, 1200);
      EXPECT_EQ(img.height, 800);
      std::set<std::uint32_t> colours;
      for (std::size_t i = 0; i < img.rgba.size(); i += 4) {
        colours.insert(img.rgba[i] << 16 | img.rgba[i + 1] << 8 | img.rgba[i + 2]);
      }
      // White background, black axes and text, and each run's own colour at least.
      EXPECT_GT(colours.size(), 3u) << f;
      // Each run's data is drawn, not only its legend: the runs' colours (the first two of the
      // palette, 31,119,180 and 214,39,40) reach across the plot. Every series spans its axis
      // (t over 0..40 s; the circle over x = -0.1..2.1 m with the 5 % margins), so its curve
      // covers well over a quarter of the 1200 image columns, while a legend's sample line is
      // a few percent of the width.
      for (const auto& rgb : {std::array<int, 3>{31, 119, 180}, std::array<int, 3>{214, 39, 40}}) {
        const int columns = colour_columns(img, rgb);
        EXPECT_GT(columns, img.width / 4)
            << f << ": the run drawn in " << rgb[0] << "," << rgb[1] << "," << rgb[2]
            << " reaches only " << columns << " columns";
      }
    } else {
      std::ifstream in(f);
      const std::string svg = decode_references({std::istreambuf_iterator<char>(in), {}});
      EXPECT_NE(svg.find("<svg"), std::string::npos) << f;
      const bool xy = f.stem() == "xy";
      for (const char* text : {xy ? "x (m)" : "t (s)", "lacr", "pi"}) {
        EXPECT_NE(svg.find(text), std::string::npos) << f << " lacks '" << text << "'";
      }
    }
  }
}

TEST(Plots, UnwritableOutputIsAnError) {
  const fs::path d = dir("unwritable");
  write_run(d / "a.csv", true, 0.5);
  const std::vector<tr::RunLog> runs{tr::read_log_csv(d / "a.csv")};
  EXPECT_THROW(tr::write_figures(runs, "/proc/no-such-dir/plots"), std::runtime_error);
  EXPECT_THROW(tr::write_figures({}, d), std::runtime_error);
}
