// The report page as a person sees it: `tracklab compare --video` writes index.html, and headless
// Chromium opens it from disk. Every image must load, the race video must be playable (H.264 in
// MP4: Debian's chromium decodes it with its bundled FFmpeg), and a screenshot must show a page,
// not a blank one. Skips only when chromium is not installed (scripts/install-deps --test adds it).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>

#include "render/image.hpp"
#include "tests/support/command.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using tracklab::test::Result;
using tracklab::test::run_command;
using tracklab::test::TempDir;

namespace {

std::string chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (fs::exists(p)) return p;
  return "";
}

// Root needs --no-sandbox; no GPU in CI. The rest keeps a headless run quiet and local.
std::string chromium_args() {
  return " --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run "
         "--disable-extensions --disable-background-networking --mute-audio ";
}

// The test's own page, beside the report, that opens it in an iframe and writes what it found
// into its own DOM for --dump-dom. The product page itself carries no script.
// --allow-file-access-from-files makes the two file:// pages one origin, so the wrapper may read
// the iframe's document.
constexpr const char* kWrapper = R"(<!DOCTYPE html>
<html><body>
<pre id="result">pending</pre>
<iframe id="page" src="c/index.html" width="1280" height="2000"></iframe>
<script>
const out = document.getElementById('result');
const frame = document.getElementById('page');
const started = Date.now();
function check() {
  const doc = frame.contentDocument;
  if (!doc || doc.readyState !== 'complete') return setTimeout(check, 100);
  const imgs = Array.from(doc.images);
  const vids = Array.from(doc.querySelectorAll('video'));
  const loaded = imgs.filter(i => i.complete && i.naturalWidth > 0).length;
  const settled = vids.every(v => v.readyState >= 2 || v.error);
  if (!settled && Date.now() - started < 20000) return setTimeout(check, 100);
  const states = vids.map(v => v.readyState + (v.error ? ':error' + v.error.code : '')).join(',');
  const h264 = doc.createElement('video').canPlayType('video/mp4; codecs="avc1.64001f"');
  out.textContent = 'images=' + imgs.length + ' loaded=' + loaded + ' videos=' + vids.length +
      ' states=' + states + ' h264=' + (h264 || 'no') + ' done';
}
frame.addEventListener('load', check);
</script>
</body></html>
)";

TEST(ReportInBrowser, ImagesLoadVideoPlaysScreenshotIsNotBlank) {
  const std::string browser = chromium();
  if (browser.empty()) GTEST_SKIP() << "chromium is not installed (scripts/install-deps --test)";
  TempDir tmp("tracklab_browser");
  const fs::path dir = tmp.path();
  // Two controllers for 3 s at 5 frames/s: a 15-frame race, a second or two to write.
  const std::string c = (dir / "c").string();
  const Result run = run_command(
      TRACKLAB_EXE, "compare --controllers lacr,pi --config " TRACKLAB_SOURCE_DIR
                    "/worlds/paper-square.yaml --duration 3 --fps 5 --resolution 320x240 "
                    "--video " +
                        c + "/race.mp4 --out " + c);
  ASSERT_EQ(run.rc, 0) << run.output;
  ASSERT_TRUE(fs::exists(dir / "c/index.html"));
  { std::ofstream(dir / "check.html") << kWrapper; }

  // Virtual time runs the page's timers without waiting for the wall clock; the budget bounds it.
  const Result dom = run_command(
      "timeout 120 " + browser,
      chromium_args() + "--allow-file-access-from-files --virtual-time-budget=30000 --dump-dom " +
          "file://" + (dir / "check.html").string(),
      "");
  std::smatch m;
  const std::regex re("images=(\\d+) loaded=(\\d+) videos=(\\d+) states=([^ ]*) h264=(\\S+) done");
  ASSERT_TRUE(std::regex_search(dom.output, m, re)) << dom.output;
  std::printf("chromium saw: %s\n", m[0].str().c_str());
  const int images = std::stoi(m[1]), loaded = std::stoi(m[2]), videos = std::stoi(m[3]);
  // The comparison's three figures (xy, speeds, errors), each one <img>.
  EXPECT_EQ(images, 3) << m[0];
  EXPECT_EQ(loaded, images) << "an image did not load: " << m[0];
  ASSERT_EQ(videos, 1) << m[0];
  // HAVE_CURRENT_DATA (2) or better: the first frame is decoded, so it plays.
  EXPECT_EQ(m[5], "probably") << "this chromium cannot decode H.264 in MP4: " << m[0];
  EXPECT_GE(std::stoi(m[4]), 2) << "the race video did not load: " << m[0];

  // The page itself, as a person sees it.
  const fs::path shot = dir / "shot.png";
  const Result s = run_command("timeout 120 " + browser,
                               chromium_args() + "--window-size=1280,1600 " +
                                   "--virtual-time-budget=10000 --screenshot=" + shot.string() +
                                   " file://" + (dir / "c/index.html").string());
  ASSERT_TRUE(fs::exists(shot)) << s.output;
  const tracklab::render::Image img = tracklab::render::read_png(shot);
  ASSERT_EQ(img.width, 1280);
  std::set<std::uint32_t> colours;
  std::size_t non_white = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.pixel(x, y);
      colours.insert(std::uint32_t(p[0]) << 16 | std::uint32_t(p[1]) << 8 | p[2]);
      non_white += !(p[0] > 245 && p[1] > 245 && p[2] > 245);
    }
  // A blank or unstyled-error page has a handful of colours; tables, anti-aliased text, plots
  // and a video frame have thousands. The figures alone cover well over 5 % of the window.
  EXPECT_GT(colours.size(), 500u);
  EXPECT_GT(double(non_white) / (double(img.width) * img.height), 0.05);
  // Kept for a person to look at when TRACKLAB_KEEP_SCREENSHOT names a file.
  if (const char* keep = std::getenv("TRACKLAB_KEEP_SCREENSHOT"))
    fs::copy_file(shot, keep, fs::copy_options::overwrite_existing);
}

}  // namespace
