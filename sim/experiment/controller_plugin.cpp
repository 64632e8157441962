#include "sim/experiment/controller_plugin.hpp"

#include "sim/core/format.hpp"
#include "sim/experiment/python_host.hpp"

#include <dlfcn.h>
#include <openssl/evp.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

#ifndef TRACKLAB_HOST_INSTALL_PLUGIN_REL
#define TRACKLAB_HOST_INSTALL_PLUGIN_REL "../lib/tracklab/plugins"
#endif

namespace tracklab {
namespace fs = std::filesystem;

namespace {

constexpr size_t kErrLen = 512;
constexpr const char* kPrefix = "libtracklab_";
constexpr const char* kSuffix = ".so";

std::string quote(const std::string& s) {
  return "'" + s + "'";
}

std::string shortest(double v) {
  return format_number(v);
}

std::string join(const std::vector<std::string>& items, const char* sep) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

bool looks_like_path(const std::string& s) {
  return s.find('/') != std::string::npos ||
         (s.size() >= 3 && s.compare(s.size() - 3, 3, kSuffix) == 0);
}

// A dlopen()ed plugin and its checked description; shared by every instance made from it.
struct Library {
  std::shared_ptr<void> handle;
  const tl_controller_plugin* desc = nullptr;
  fs::path path;
  std::string label;  // "controller 'lacr' (/path/libtracklab_lacr.so)" for messages
  std::vector<ControllerParam> params;
  std::string sha256;  // of the file dlopen()ed, hex; empty for an in-process table
};

// The SHA-256 of a file's bytes as 64 lowercase hex digits (OpenSSL's EVP_Digest), so a run
// records exactly which plugin binary it ran.
std::string sha256_of_file(const fs::path& path, const std::string& label) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (!in && !in.eof()) throw ControllerError(label + ": cannot read the file to hash it");
  try {
    return sha256_hex(bytes.str());
  } catch (const std::runtime_error&) {
    throw ControllerError(label + ": SHA-256 of the file failed");
  }
}

}  // namespace

std::string sha256_hex(std::string_view bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed");
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < n; ++i) out += {hex[md[i] >> 4], hex[md[i] & 15]};
  return out;
}

namespace {

std::vector<ControllerParam> check_params(const tl_controller_plugin& d, const std::string& label) {
  if (d.n_params > 0 && !d.params)
    throw ControllerError(label + ": declares " + std::to_string(d.n_params) +
                          " parameters but no table");
  std::vector<ControllerParam> out;
  std::set<std::string> seen;
  for (size_t i = 0; i < d.n_params; ++i) {
    const tl_param_info& p = d.params[i];
    const std::string where = label + ": parameter " + std::to_string(i);
    if (!p.name || !*p.name) throw ControllerError(where + " has no name");
    ControllerParam c;
    c.name = p.name;
    const std::string named = label + ": parameter " + quote(c.name);
    if (!seen.insert(c.name).second) throw ControllerError(named + " is declared twice");
    c.unit = p.unit ? p.unit : "";
    c.help = p.help ? p.help : "";
    c.default_value = p.default_value;
    if (p.choices) {
      c.choices = split(p.choices, '|');
      for (const auto& choice : c.choices)
        if (choice.empty()) throw ControllerError(named + " has an empty choice in " + p.choices);
      c.min = 0;
      c.max = static_cast<double>(c.choices.size() - 1);
      if (!(c.default_value >= 0 && c.default_value <= c.max) ||
          c.default_value != std::floor(c.default_value))
        throw ControllerError(named + ": default " + shortest(c.default_value) +
                              " is not an index into " + p.choices);
    } else {
      c.min = p.min;
      c.max = p.max;
      c.min_open = p.flags & TL_PARAM_MIN_OPEN;
      c.max_open = p.flags & TL_PARAM_MAX_OPEN;
      if (std::isnan(c.min) || std::isnan(c.max) || c.min > c.max)
        throw ControllerError(named + ": invalid range " + c.range());
      const double v = c.default_value;
      if (!std::isfinite(v) || v < c.min || v > c.max || (c.min_open && v == c.min) ||
          (c.max_open && v == c.max))
        throw ControllerError(named + ": default " + shortest(v) + " is outside " + c.range());
    }
    out.push_back(std::move(c));
  }
  return out;
}

void check_table(Library& lib);

Library open_library(const fs::path& path, const std::string& requested) {
  Library lib;
  lib.path = path;
  lib.label = looks_like_path(requested)
                  ? "controller file " + path.string()
                  : "controller " + quote(requested) + " (" + path.string() + ")";
  dlerror();
  void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    const char* e = dlerror();
    throw ControllerError(lib.label + ": cannot load: " + (e ? e : "unknown dlopen error"));
  }
  lib.handle = std::shared_ptr<void>(h, [](void* p) { dlclose(p); });
  lib.sha256 = sha256_of_file(path, lib.label);
  auto entry = reinterpret_cast<tl_controller_entry_fn>(dlsym(h, TRACKLAB_CONTROLLER_ENTRY));
  if (!entry)
    throw ControllerError(lib.label + ": missing symbol " + quote(TRACKLAB_CONTROLLER_ENTRY) +
                          "; not a tracklab controller plugin?");
  try {
    lib.desc = entry();
  } catch (const std::exception& e) {
    throw ControllerError(lib.label + ": " + TRACKLAB_CONTROLLER_ENTRY + "() threw: " + e.what());
  } catch (...) {
    throw ControllerError(lib.label + ": " + TRACKLAB_CONTROLLER_ENTRY +
                          "() threw an unknown exception");
  }
  if (!lib.desc)
    throw ControllerError(lib.label + ": " + TRACKLAB_CONTROLLER_ENTRY + "() returned NULL");
  check_table(lib);
  return lib;
}

// The description's checks, the same for a dlopen()ed plugin and an in-process table.
void check_table(Library& lib) {
  const tl_controller_plugin& d = *lib.desc;
  const fs::path& path = lib.path;
  if (d.abi_version < TRACKLAB_CONTROLLER_ABI_OLDEST ||
      d.abi_version > TRACKLAB_CONTROLLER_ABI_VERSION)
    throw ControllerError(lib.label + ": wrong ABI version " + std::to_string(d.abi_version) +
                          ", this host loads versions " +
                          std::to_string(TRACKLAB_CONTROLLER_ABI_OLDEST) + " to " +
                          std::to_string(TRACKLAB_CONTROLLER_ABI_VERSION) +
                          "; rebuild the plugin against this tracklab's controller.h");
  if (!d.name || !*d.name) throw ControllerError(lib.label + ": the plugin declares no name");
  lib.label = "controller " + quote(d.name) + " (" + path.string() + ")";
  std::vector<std::string> missing;
  if (!d.create) missing.push_back("create");
  if (!d.destroy) missing.push_back("destroy");
  if (!d.configure) missing.push_back("configure");
  if (!d.reset) missing.push_back("reset");
  if (!d.compute) missing.push_back("compute");
  if (!missing.empty())
    throw ControllerError(lib.label + ": missing function(s) in its table: " + join(missing, ", "));
  lib.params = check_params(d, lib.label);
}

// Finds libtracklab_<name>.so on the search path, or throws listing every folder tried.
fs::path find_plugin(const std::string& name) {
  const std::string file = kPrefix + name + kSuffix;
  std::vector<std::string> tried;
  for (const fs::path& dir : controller_search_path()) {
    std::error_code ec;
    if (fs::is_regular_file(dir / file, ec)) return dir / file;
    tried.push_back(dir.string());
  }
  throw ControllerError("controller " + quote(name) + " not found: no " + file + " in " +
                        (tried.empty() ? std::string("(no folders)") : join(tried, ", ")) +
                        " (TRACKLAB_PLUGIN_PATH adds folders; a path loads a file directly)");
}

template <class F>
void guarded(const std::string& label, const char* what, F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    throw ControllerError(label + ": " + what + " threw: " + e.what());
  } catch (...) {
    throw ControllerError(label + ": " + what + " threw an unknown exception");
  }
}

std::string err_text(const char* err) {
  return *err ? std::string(err) : std::string("(no message)");
}

}  // namespace

std::string ControllerParam::format(double value) const {
  if (!choices.empty()) {
    const auto i = static_cast<size_t>(value);
    return value >= 0 && i < choices.size() ? choices[i] : shortest(value);
  }
  return shortest(value);
}

std::string ControllerParam::range() const {
  if (!choices.empty()) return join(choices, "|");
  return std::string(min_open ? "(" : "[") + shortest(min) + ", " + shortest(max) +
         (max_open ? ")" : "]");
}

std::vector<fs::path> controller_search_path() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("TRACKLAB_PLUGIN_PATH"))
    for (const std::string& d : split(env, ':'))
      if (!d.empty()) dirs.emplace_back(d);
  // An installed program's own plugins first, so one installed beside a build tree never loads
  // the build's; the build's folder after, for the programs and tests run from it.
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec)
    dirs.push_back((exe.parent_path() / TRACKLAB_HOST_INSTALL_PLUGIN_REL).lexically_normal());
#ifdef TRACKLAB_HOST_BUILD_PLUGIN_DIR
  dirs.emplace_back(TRACKLAB_HOST_BUILD_PLUGIN_DIR);
#endif
  std::vector<fs::path> unique;
  for (auto& d : dirs) {
    d = d.lexically_normal();
    if (std::find(unique.begin(), unique.end(), d) == unique.end()) unique.push_back(d);
  }
  return unique;
}

std::vector<ControllerInfo> list_controllers() {
  std::vector<ControllerInfo> out;
  std::set<std::string> seen;
  const std::string prefix = kPrefix, suffix = kSuffix;
  for (const fs::path& dir : controller_search_path()) {
    std::error_code ec;
    std::vector<fs::path> files;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string f = it->path().filename().string();
      if (f.size() > prefix.size() + suffix.size() && f.starts_with(prefix) && f.ends_with(suffix))
        files.push_back(it->path());
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) {
      const std::string f = file.filename().string();
      const std::string name = f.substr(prefix.size(), f.size() - prefix.size() - suffix.size());
      if (!seen.insert(name).second) continue;
      ControllerInfo info;
      info.name = name;
      info.path = file;
      try {
        Library lib = open_library(file, name);
        info.name = lib.desc->name;
        info.summary = lib.desc->summary ? lib.desc->summary : "";
        info.params = lib.params;
      } catch (const ControllerError& e) {
        info.error = e.what();
      }
      out.push_back(std::move(info));
    }
  }
  return out;
}

struct Controller::Impl {
  Library lib;
  std::string name, summary;
  void* self = nullptr;
  std::vector<double> values;
  bool configured = false;

  ~Impl() {
    if (self) try {
        lib.desc->destroy(self);
      } catch (...) {
      }
  }
};

Controller::Controller(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Controller::Controller(Controller&&) noexcept = default;
Controller& Controller::operator=(Controller&&) noexcept = default;
Controller::~Controller() = default;

Controller Controller::load(const std::string& name_or_path) {
  if (name_or_path.empty()) throw ControllerError("controller name is empty");
  if (is_python_controller(name_or_path)) return load_python_controller(name_or_path);
  const bool by_path = looks_like_path(name_or_path);
  fs::path path = name_or_path;
  if (by_path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
      throw ControllerError("controller " + quote(name_or_path) + ": no such file");
    path = fs::absolute(path, ec).lexically_normal();
  } else {
    path = find_plugin(name_or_path);
  }
  auto impl = std::make_unique<Impl>();
  impl->lib = open_library(path, name_or_path);
  const tl_controller_plugin& d = *impl->lib.desc;
  if (!by_path && name_or_path != d.name)
    throw ControllerError(impl->lib.label + ": found as " + quote(name_or_path) +
                          " but declares the name " + quote(d.name));
  impl->name = d.name;
  impl->summary = d.summary ? d.summary : "";
  guarded(impl->lib.label, "create", [&] { impl->self = d.create(); });
  if (!impl->self) throw ControllerError(impl->lib.label + ": create() returned NULL");
  return Controller(std::move(impl));
}

Controller Controller::from_table(const tl_controller_plugin* table, void* self,
                                  std::shared_ptr<void> owner, fs::path path) {
  auto impl = std::make_unique<Impl>();
  impl->lib.handle = std::move(owner);
  impl->lib.desc = table;
  impl->lib.path = std::move(path);
  impl->lib.label = "controller " + impl->lib.path.string();
  if (!table) throw ControllerError(impl->lib.label + ": no function table");
  check_table(impl->lib);
  if (!self) throw ControllerError(impl->lib.label + ": no instance");
  impl->name = table->name;
  impl->summary = table->summary ? table->summary : "";
  impl->self = self;
  return Controller(std::move(impl));
}

const std::string& Controller::name() const {
  return impl_->name;
}
const std::string& Controller::summary() const {
  return impl_->summary;
}
const fs::path& Controller::path() const {
  return impl_->lib.path;
}
const std::vector<ControllerParam>& Controller::params() const {
  return impl_->lib.params;
}
const std::string& Controller::sha256() const {
  return impl_->lib.sha256;
}
std::uint32_t Controller::abi_version() const {
  return impl_->lib.desc->abi_version;
}
const std::vector<double>& Controller::param_values() const {
  return impl_->values;
}

std::vector<double> Controller::resolve(const ControllerParams& values) const {
  const auto& params = impl_->lib.params;
  const std::string label = "controller " + quote(impl_->name);
  for (const auto& [key, text] : values) {
    const bool known = std::any_of(params.begin(), params.end(),
                                   [&](const ControllerParam& p) { return p.name == key; });
    if (!known) {
      std::vector<std::string> names;
      for (const auto& p : params) names.push_back(p.name);
      throw ControllerError(label + ": unknown parameter " + quote(key) + "; its parameters are " +
                            (names.empty() ? std::string("(none)") : join(names, ", ")));
    }
  }
  std::vector<double> out;
  for (const ControllerParam& p : params) {
    const auto it = values.find(p.name);
    if (it == values.end()) {
      out.push_back(p.default_value);
      continue;
    }
    std::string text = it->second;
    const std::string where = label + ": parameter " + quote(p.name);
    if (!p.choices.empty()) {
      const auto c = std::find(p.choices.begin(), p.choices.end(), text);
      if (c == p.choices.end())
        throw ControllerError(where + ": " + quote(text) + " is not one of " + p.range());
      out.push_back(static_cast<double>(c - p.choices.begin()));
      continue;
    }
    const auto b = text.find_first_not_of(" \t"), e = text.find_last_not_of(" \t");
    text = b == std::string::npos ? "" : text.substr(b, e - b + 1);
    if (!text.empty() && text[0] == '+') text.erase(0, 1);
    double v = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v))
      throw ControllerError(where + ": " + quote(it->second) + " is not a finite number (" +
                            p.unit + ", in " + p.range() + ")");
    if (v < p.min || v > p.max || (p.min_open && v == p.min) || (p.max_open && v == p.max))
      throw ControllerError(where + " = " + shortest(v) + " is outside " + p.range() +
                            (p.unit.empty() || p.unit == "1" ? "" : " " + p.unit));
    out.push_back(v);
  }
  return out;
}

void Controller::configure(const ControllerParams& values, double T, const RobotLimits& limits) {
  const std::string& label = impl_->lib.label;
  if (!(T > 0) || !std::isfinite(T))
    throw ControllerError(label + ": control period T must be positive, got " + shortest(T));
  if (!(limits.v_max > 0) || !(limits.w_max > 0) || !std::isfinite(limits.v_max) ||
      !std::isfinite(limits.w_max))
    throw ControllerError(label + ": robot limits must be positive, got v_max " +
                          shortest(limits.v_max) + ", w_max " + shortest(limits.w_max));
  impl_->configured = false;
  impl_->values = resolve(values);
  const tl_controller_config config{T, limits.v_max, limits.w_max, impl_->values.data()};
  char err[kErrLen] = {};
  int rc = 0;
  guarded(label, "configure",
          [&] { rc = impl_->lib.desc->configure(impl_->self, &config, err, kErrLen); });
  err[kErrLen - 1] = '\0';
  if (rc != 0) throw ControllerError(label + ": configure failed: " + err_text(err));
  reset();
  impl_->configured = true;
}

std::vector<std::pair<std::string, std::string>> Controller::resolved_params() const {
  std::vector<std::pair<std::string, std::string>> out;
  const auto& params = impl_->lib.params;
  for (size_t i = 0; i < params.size() && i < impl_->values.size(); ++i)
    out.emplace_back(params[i].name, params[i].format(impl_->values[i]));
  return out;
}

void Controller::reset() {
  guarded(impl_->lib.label, "reset", [&] { impl_->lib.desc->reset(impl_->self); });
}

tl_controller_output Controller::compute(const tl_controller_input& in) {
  const std::string& label = impl_->lib.label;
  if (!impl_->configured) throw ControllerError(label + ": compute before configure");
  tl_controller_output out{};
  char err[kErrLen] = {};
  int rc = 0;
  guarded(label, "compute",
          [&] { rc = impl_->lib.desc->compute(impl_->self, &in, &out, err, kErrLen); });
  err[kErrLen - 1] = '\0';
  if (rc != 0)
    throw ControllerError(label + ": compute failed at n = " + std::to_string(in.n) + ": " +
                          err_text(err));
  const std::pair<const char*, double> fields[] = {
      {"v_cmd", out.v_cmd}, {"w_cmd", out.w_cmd}, {"v_ref", out.v_ref}, {"w_ref", out.w_ref}};
  for (const auto& [field, value] : fields)
    if (!std::isfinite(value))
      throw ControllerError(label + ": compute returned " + field + " = " + shortest(value) +
                            " at n = " + std::to_string(in.n));
  return out;
}

}  // namespace tracklab
