// Which tracklab and which libraries made an output, for run.yaml and the report page.
#pragma once

#include <string>

namespace tracklab::session {

// The project version and `git describe` of the tree it was configured from, e.g.
// "0.1.0 (git 05d8396-dirty)"; the project version alone when built outside git.
const char* tracklab_version();

// "Bullet 3.24, FFmpeg 5.1.6 (libavcodec 59.37.100)": the libraries that shape results and videos.
std::string library_versions();

}  // namespace tracklab::session
