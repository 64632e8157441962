// What a run records about where it came from (run.yaml's provenance: the tracklab version, the
// plugin binary, the robot it drove), and what its user should hear before it starts (a replay
// with another plugin binary, a duration rounded to whole periods, a reference the robot cannot
// follow). Returned as text; the caller prints it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace tracklab::session {

struct PreparedRun;
struct BackendOptions;

// The `provenance:` YAML block appended to run.yaml (load_scenario skips it: it records, it does
// not configure): tracklab version, the plugin's resolved path, SHA-256 and ABI version, and for
// --backend arcos the --connect / --serial given and the robot's SYNC2 name, type and subtype.
std::string provenance_yaml(const PreparedRun& run, const BackendOptions& backend_options);

// When `config` (a replayed run.yaml) records a plugin SHA-256 other than the one `run` loaded:
// a warning naming both files and both hashes. Empty otherwise (and for a scenario without
// provenance). Throws nothing: an unreadable file was refused earlier by load_scenario.
std::vector<std::string> replay_warnings(const std::filesystem::path& config,
                                         const PreparedRun& run);

// Notes on the prepared run: a duration given by --duration or --set that is not a whole number
// of periods (the run ends at the nearest whole period, which the note names), a reference whose
// speed exceeds the robot's v_max (named, with the limit).
std::vector<std::string> run_warnings(const PreparedRun& run);

}  // namespace tracklab::session
