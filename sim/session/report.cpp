#include "sim/session/report.hpp"

#include <LinearMath/btScalar.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "render/video.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/session/version.hpp"

namespace tracklab::session {

namespace fs = std::filesystem;

std::string library_versions() {
  // Bullet has no version string: 324 is 3.24.
  return "Bullet " + std::to_string(BT_BULLET_VERSION / 100) + "." +
         std::to_string(BT_BULLET_VERSION % 100) + ", FFmpeg " + render::ffmpeg_version();
}

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {

fs::path normal(const fs::path& p) {
  std::error_code ec;
  const fs::path a = fs::absolute(p, ec);
  return (ec ? p : a).lexically_normal();
}

// `file` as a link from a page in `dir`: relative, each byte outside RFC 3986's unreserved set
// percent-encoded (a space or '#' in a run name must not break the link), '/' kept.
std::string link(const fs::path& dir, const fs::path& file) {
  const std::string rel = normal(file).lexically_relative(normal(dir)).generic_string();
  std::string out;
  char buf[4];
  for (unsigned char c : rel) {
    if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      out += char(c);
    } else {
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      out += buf;
    }
  }
  return html_escape(out);
}

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// Inline, so the folder needs nothing else; plain enough for any browser and for print.
constexpr const char* kStyle = R"(
body{font-family:sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;color:#222;background:#fff}
h1{font-size:1.6em;border-bottom:2px solid #36c;padding-bottom:.2em}
h2{font-size:1.25em;margin-top:1.6em;color:#247}
table{border-collapse:collapse;margin:.6em 0}
caption{text-align:left;font-weight:bold;padding:.2em 0;white-space:nowrap}
th,td{border:1px solid #bbb;padding:.25em .6em;text-align:right;font-variant-numeric:tabular-nums}
th{background:#e8eef8}
td:first-child,th:first-child{text-align:left}
pre{background:#f4f4f4;border:1px solid #ddd;padding:.6em;overflow-x:auto}
figure{display:inline-block;margin:.4em;vertical-align:top}
figure img{max-width:560px;border:1px solid #ccc}
figcaption{font-size:.85em;color:#555}
video{max-width:100%;border:1px solid #ccc;background:#000}
details{margin:.3em 0}
.versions{font-size:.9em;color:#444}
)";

void write_table(std::ostringstream& o, const ReportTable& t) {
  o << "<table>\n";
  if (!t.caption.empty()) o << "<caption>" << html_escape(t.caption) << "</caption>\n";
  if (!t.header.empty()) {
    o << "<tr>";
    for (const auto& h : t.header) o << "<th>" << html_escape(h) << "</th>";
    o << "</tr>\n";
  }
  for (const auto& row : t.rows) {
    o << "<tr>";
    for (std::size_t i = 0; i < row.size(); ++i)
      o << (i == 0 ? "<th>" : "<td>") << html_escape(row[i]) << (i == 0 ? "</th>" : "</td>");
    o << "</tr>\n";
  }
  o << "</table>\n";
}

void write_section(std::ostringstream& o, const fs::path& dir, const ReportSection& s) {
  o << "<section>\n<h2>" << html_escape(s.title) << "</h2>\n";
  for (const auto& t : s.tables) write_table(o, t);
  if (!s.text.empty()) o << "<pre>" << html_escape(s.text) << "</pre>\n";
  for (const fs::path& f : s.figures) {
    if (!is_file(f)) continue;
    const std::string name = f.filename().string();
    if (f.extension() == ".png") {
      fs::path svg = f;
      svg.replace_extension(".svg");
      o << "<figure><img src=\"" << link(dir, f) << "\" alt=\"" << html_escape(name)
        << "\"><figcaption>" << html_escape(name);
      if (is_file(svg)) o << " (<a href=\"" << link(dir, svg) << "\">SVG</a>)";
      o << "</figcaption></figure>\n";
    } else if (f.extension() == ".svg") {
      fs::path png = f;
      png.replace_extension(".png");
      if (std::find(s.figures.begin(), s.figures.end(), png) != s.figures.end() && is_file(png))
        continue;  // linked beside its PNG
      o << "<figure><img src=\"" << link(dir, f) << "\" alt=\"" << html_escape(name)
        << "\"><figcaption>" << html_escape(name) << "</figcaption></figure>\n";
    } else {
      o << "<p><a href=\"" << link(dir, f) << "\">" << html_escape(name) << "</a></p>\n";
    }
  }
  if (!s.video.empty() && is_file(s.video))
    o << "<p><video controls muted preload=\"auto\" src=\"" << link(dir, s.video)
      << "\"></video><br><a href=\"" << link(dir, s.video) << "\">"
      << html_escape(s.video.filename().string()) << "</a></p>\n";
  for (const auto& [label, yaml] : s.scenarios)
    o << "<details><summary>" << html_escape(label) << "</summary><pre>" << html_escape(yaml)
      << "</pre></details>\n";
  bool first = true;
  for (const auto& [label, file] : s.links) {
    if (!is_file(file)) continue;
    o << (first ? "<p>Files: " : " &middot; ") << "<a href=\"" << link(dir, file) << "\">"
      << html_escape(label) << "</a>";
    first = false;
  }
  if (!first) o << "</p>\n";
  o << "</section>\n";
}

std::string fixed4(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return buf;
}

ReportTable ise_table(const Comparison& c, bool truth, const std::vector<ErrorComponents>* paper) {
  ReportTable t;
  t.caption = std::string("ISE (paper eq. 43) against ") + (truth ? "ground truth" : "odometry");
  t.header = {"", "unit"};
  for (const auto& col : c.columns) t.header.push_back(col.controller);
  if (paper)
    for (const auto& col : c.columns) t.header.push_back("paper " + col.controller);
  for (const IseRow& r : kIseRows) {
    std::vector<std::string> row = {r.name, r.unit};
    for (const auto& col : c.columns)
      row.push_back(truth && !col.outcome.metrics.truth
                        ? "n/a"
                        : fixed4(ise_of(col.outcome.metrics, truth).*r.field));
    if (paper)
      for (const auto& p : *paper) row.push_back(fixed4(p.*r.field));
    t.rows.push_back(std::move(row));
  }
  return t;
}

}  // namespace

ReportSection comparison_section(const Comparison& c, const fs::path& out_dir,
                                 const std::vector<ErrorComponents>* paper) {
  ReportSection s;
  s.title = c.title;
  s.tables.push_back(ise_table(c, false, paper));
  bool truth = false;
  for (const auto& col : c.columns) truth |= col.outcome.metrics.truth.has_value();
  if (truth) s.tables.push_back(ise_table(c, true, nullptr));
  for (const auto& col : c.columns)
    if (col.outcome.status != RunStatus::complete)
      s.text += col.controller + ": " + status_name(col.outcome.status) +
                (col.outcome.error.empty() ? "" : ": " + col.outcome.error) + "\n";
  // The comparison's own figures (every curve together) and its video; each run's folder has
  // its own figures too, linked below with its files.
  for (const std::string& f : c.files) {
    const fs::path p = f;
    if (p.extension() == ".mp4")
      s.video = p;
    else if (normal(p).parent_path() == normal(out_dir))
      s.figures.push_back(p);
  }
  for (const auto& col : c.columns) {
    const std::string yaml = read_text_file(col.dir / "run.yaml");
    if (!yaml.empty()) s.scenarios.emplace_back(col.controller + ": run.yaml", yaml);
  }
  s.links.emplace_back("ise.csv", out_dir / "ise.csv");
  s.links.emplace_back("ise.json", out_dir / "ise.json");
  for (const auto& col : c.columns)
    for (const char* f : {"log.csv", "metrics.json", "run.yaml", "xy.png", "speeds.png"})
      s.links.emplace_back(col.controller + "/" + f, col.dir / f);
  return s;
}

std::string read_text_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return in ? s.str() : std::string();
}

fs::path write_report(const fs::path& dir, const Report& r) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
    << "<title>" << html_escape(r.title) << "</title>\n<style>" << kStyle << "</style>\n"
    << "</head>\n<body>\n<h1>" << html_escape(r.title) << "</h1>\n";
  if (!r.summary.empty()) o << "<p>" << html_escape(r.summary) << "</p>\n";
  for (const ReportSection& s : r.sections) write_section(o, dir, s);
  o << "<section class=\"versions\">\n<h2>Versions</h2>\n<p>tracklab "
    << html_escape(tracklab_version()) << "<br>" << html_escape(library_versions())
    << "</p>\n</section>\n</body>\n</html>\n";
  const fs::path file = dir / "index.html";
  write_file_atomically(file, o.str());
  return file;
}

Report comparison_report(const Comparison& c, const std::string& controllers,
                         const std::string& trajectory, const fs::path& out_dir) {
  Report report;
  report.title = "tracklab compare: " + controllers + " on " + trajectory;
  report.summary =
      "ISE (paper eq. 43) of each controller on the same scenario, " +
      std::string(c.complete() ? "every run to its end." : "NOT every run to its end.");
  report.sections.push_back(comparison_section(c, out_dir));
  return report;
}

}  // namespace tracklab::session
