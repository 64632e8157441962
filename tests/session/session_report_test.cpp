// The report page (session/report): escaping, relative links, missing files left out, the
// comparison's table beside the paper's, written atomically.
#include "sim/session/report.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "tests/support/command.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace tracklab;
using namespace tracklab::session;
using tracklab::test::slurp;

namespace {

void touch(const fs::path& f, const std::string& text = "x") {
  fs::create_directories(f.parent_path());
  std::ofstream(f) << text;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(Report, EscapesEveryHtmlSpecialCharacter) {
  EXPECT_EQ(html_escape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
  EXPECT_EQ(html_escape("plain"), "plain");
}

TEST(Report, TitleWithMarkupIsTextNotTags) {
  test::TempDir dir("tracklab_report");
  Report r;
  r.title = "x <&> y";
  r.summary = "<script>alert(1)</script>";
  ReportSection s;
  s.title = "<b>bold?</b>";
  s.tables.push_back({"cap <1>", {"", "a&b"}, {{"e_x", "<0.5>"}}});
  s.scenarios.emplace_back("run.yaml", "name: </pre><i>");
  r.sections.push_back(s);
  const fs::path file = write_report(dir.path(), r);
  EXPECT_EQ(file, dir / "index.html");
  const std::string html = slurp(file);
  EXPECT_NE(html.find("<title>x &lt;&amp;&gt; y</title>"), std::string::npos) << html;
  EXPECT_NE(html.find("<h1>x &lt;&amp;&gt; y</h1>"), std::string::npos);
  // No markup from the text survives as markup: the only <script>, <b>, <i> would be ours.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<b>"), std::string::npos);
  EXPECT_EQ(html.find("<i>"), std::string::npos);
  EXPECT_NE(html.find("&lt;/pre&gt;&lt;i&gt;"), std::string::npos);
  EXPECT_NE(html.find("<th>a&amp;b</th>"), std::string::npos);
  EXPECT_NE(html.find("<td>&lt;0.5&gt;</td>"), std::string::npos);
  // Written atomically: no temporary left beside it.
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename(), "index.html") << e.path();
}

TEST(Report, LinksAreRelativeEncodedAndOnlyToFilesThatExist) {
  test::TempDir dir("tracklab_report");
  touch(dir / "xy.png");
  touch(dir / "xy.svg");
  touch(dir / "a b#1" / "speeds.png");
  touch(dir / "race.mp4");
  ReportSection s;
  s.title = "t";
  s.figures = {dir / "xy.png", dir / "xy.svg", dir / "a b#1" / "speeds.png", dir / "gone.png"};
  s.video = dir / "race.mp4";
  s.links = {{"present", dir / "xy.svg"}, {"absent", dir / "nope.csv"}};
  const std::string html = slurp(write_report(dir.path(), {"t", "", {s}}));
  EXPECT_NE(html.find("<img src=\"xy.png\""), std::string::npos) << html;
  EXPECT_NE(html.find("<a href=\"xy.svg\">SVG</a>"), std::string::npos);
  // The SVG twin is linked beside its PNG, not shown a second time.
  EXPECT_EQ(count(html, "<img "), 2u);
  EXPECT_NE(html.find("<img src=\"a%20b%231/speeds.png\""), std::string::npos);
  EXPECT_EQ(html.find("gone.png"), std::string::npos);
  EXPECT_NE(html.find("<video controls muted preload=\"auto\" src=\"race.mp4\">"),
            std::string::npos);
  EXPECT_NE(html.find(">present</a>"), std::string::npos);
  EXPECT_EQ(html.find("nope.csv"), std::string::npos);
  // Nothing absolute, nothing from the network, no script.
  EXPECT_EQ(html.find(dir.path().string()), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_NE(html.find("<h2>Versions</h2>"), std::string::npos);
}

TEST(Report, ComparisonSectionPutsThePaperBesideOurColumns) {
  test::TempDir dir("tracklab_report");
  Comparison c;
  c.title = "Table 1";
  for (const char* name : {"lacr", "pi"}) {
    ComparisonColumn col;
    col.controller = name;
    col.dir = dir / name;
    col.outcome.status = RunStatus::complete;
    col.outcome.metrics.odometry.ise = {0.125, 0.25, 0.5, 1.0};
    c.columns.push_back(col);
    touch(dir / name / "run.yaml", std::string("controller:\n  name: ") + name + "\n");
  }
  c.columns[1].outcome.status = RunStatus::failed;
  c.columns[1].outcome.error = "pi blew up";
  touch(dir / "xy.png");
  touch(dir / "lacr" / "xy.png");
  c.files = {(dir / "xy.png").string(), (dir / "lacr" / "xy.png").string()};
  const std::vector<ErrorComponents> paper = {{0.1157, 0.09316, 0.0993, 0.2551},
                                              {0.1297, 0.0933, 0.1021, 0.2523}};
  const ReportSection s = comparison_section(c, dir.path(), &paper);
  ASSERT_EQ(s.tables.size(), 1u);  // no ground truth in these metrics: the odometry table only
  const ReportTable& t = s.tables[0];
  EXPECT_EQ(t.header,
            (std::vector<std::string>{"", "unit", "lacr", "pi", "paper lacr", "paper pi"}));
  ASSERT_EQ(t.rows.size(), 4u);
  // e_x: ours 0.125 to four decimals, then the paper's 0.1157 and 0.1297.
  EXPECT_EQ(t.rows[0],
            (std::vector<std::string>{"e_x", "m^2", "0.1250", "0.1250", "0.1157", "0.1297"}));
  EXPECT_EQ(t.rows[3][1], "rad^2/s^2");
  // The comparison's own figure, not a run's; the failure said; each run's scenario.
  EXPECT_EQ(s.figures, (std::vector<fs::path>{dir / "xy.png"}));
  EXPECT_NE(s.text.find("pi: failed: pi blew up"), std::string::npos) << s.text;
  ASSERT_EQ(s.scenarios.size(), 2u);
  EXPECT_EQ(s.scenarios[1].second, "controller:\n  name: pi\n");
}

}  // namespace
