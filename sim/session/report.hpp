// The page a person opens after reproduce, compare or sweep: DIR/index.html with the tables, the
// figures, the race video, the scenarios and the versions. One self-contained folder that opens
// from disk: relative links only, inline CSS, no script, nothing from the network.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sim/experiment/metrics.hpp"
#include "sim/session/comparison.hpp"

namespace tracklab::session {

// A table of text cells; the first column is a row heading.
struct ReportTable {
  std::string caption;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

// One part of the page, shown in order: tables, text, figures, video, scenarios, links.
struct ReportSection {
  std::string title;
  std::vector<ReportTable> tables;
  std::string text;                            // preformatted (checks, a summary), may be empty
  std::vector<std::filesystem::path> figures;  // PNG shown (its SVG twin linked); others linked
  std::filesystem::path video;                 // an MP4 shown in a <video>; empty for none
  // (label, YAML text) shown folded: the scenario each run ran, as its run.yaml says.
  std::vector<std::pair<std::string, std::string>> scenarios;
  // (label, file) linked: the CSV and JSON tables, run folders' files.
  std::vector<std::pair<std::string, std::filesystem::path>> links;
};

struct Report {
  std::string title;    // the page's heading and <title>
  std::string summary;  // a paragraph under it, may be empty
  std::vector<ReportSection> sections;
};

// A comparison as a section: its ISE table against odometry (and ground truth when the runs have
// it), `paper` beside it (one column per controller, same order) when given, its figures and
// race video, each run's run.yaml and the links to ise.csv / ise.json and the runs' files.
ReportSection comparison_section(const Comparison& c, const std::filesystem::path& out_dir,
                                 const std::vector<ErrorComponents>* paper = nullptr);

// The whole text of a file ("" when it cannot be read), for a section's scenarios.
std::string read_text_file(const std::filesystem::path& file);

// Writes dir/index.html atomically and returns its path. Files are linked relative to dir
// (percent-encoded); a figure or video that does not exist is left out rather than linked
// broken. A "Versions" section (tracklab, Bullet, FFmpeg) closes the page.
std::filesystem::path write_report(const std::filesystem::path& dir, const Report& report);

// The page of a comparison written into `out_dir` (`tracklab compare`, tracklab.compare):
// `controllers` and `trajectory` name it in the title.
Report comparison_report(const Comparison& c, const std::string& controllers,
                         const std::string& trajectory, const std::filesystem::path& out_dir);

// Text made safe inside HTML elements and quoted attributes: & < > " ' escaped.
std::string html_escape(std::string_view text);

}  // namespace tracklab::session
