#include "sim/experiment/python_host.hpp"

#include <dlfcn.h>

#include <filesystem>
#include <memory>
#include <mutex>

#include "sim/experiment/controller_plugin.hpp"

// Set by python/CMakeLists.txt when the module is built: libpython's soname, the build tree's
// package folder, and the installed package folder relative to the installed program's folder.
#ifndef TRACKLAB_LIBPYTHON
#define TRACKLAB_LIBPYTHON ""
#endif
#ifndef TRACKLAB_BUILD_PYTHON_DIR
#define TRACKLAB_BUILD_PYTHON_DIR ""
#endif
#ifndef TRACKLAB_INSTALL_PYTHON_DIR
#define TRACKLAB_INSTALL_PYTHON_DIR ""
#endif

namespace fs = std::filesystem;

namespace tracklab {
namespace {

// The few entry points of Python's C API the host needs, found at run time: the host does not
// link libpython (a program without Python controllers never loads it).
struct PythonC {
  using Obj = void*;
  int (*IsInitialized)() = nullptr;
  void (*InitializeEx)(int) = nullptr;
  void* (*SaveThread)() = nullptr;
  int (*GILEnsure)() = nullptr;
  void (*GILRelease)(int) = nullptr;
  Obj (*Import)(const char*) = nullptr;
  Obj (*GetAttr)(Obj, const char*) = nullptr;
  void* (*CapsuleGet)(Obj, const char*) = nullptr;
  void (*DecRef)(Obj) = nullptr;
  void (*ErrFetch)(Obj*, Obj*, Obj*) = nullptr;
  Obj (*Str)(Obj) = nullptr;
  const char* (*AsUTF8)(Obj) = nullptr;
  int (*RunString)(const char*) = nullptr;
  std::string error;  // why Python is unavailable, if it is
};

template <class F>
bool find(F& f, const char* symbol) {
  f = reinterpret_cast<F>(dlsym(RTLD_DEFAULT, symbol));
  return f != nullptr;
}

// Python's string literal of `s`.
std::string py_literal(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' || c == '\\' ? std::string("\\") + c : std::string(1, c);
  return out + "'";
}

// The interpreter: this process's own (a Python process), or libpython loaded and started once,
// without its signal handlers (the program keeps its Ctrl-C), its GIL released for any thread.
PythonC& python() {
  static PythonC p;
  static std::once_flag once;
  std::call_once(once, [] {
    if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized")) {
      if (std::string(TRACKLAB_LIBPYTHON).empty()) {
        p.error = "this build has no Python module (pybind11-dev and python3-dev at configure)";
        return;
      }
      if (!dlopen(TRACKLAB_LIBPYTHON, RTLD_NOW | RTLD_GLOBAL)) {
        const char* e = dlerror();
        p.error = std::string("cannot load ") + TRACKLAB_LIBPYTHON + ": " + (e ? e : "?");
        return;
      }
    }
    const bool ok =
        find(p.IsInitialized, "Py_IsInitialized") && find(p.InitializeEx, "Py_InitializeEx") &&
        find(p.SaveThread, "PyEval_SaveThread") && find(p.GILEnsure, "PyGILState_Ensure") &&
        find(p.GILRelease, "PyGILState_Release") && find(p.Import, "PyImport_ImportModule") &&
        find(p.GetAttr, "PyObject_GetAttrString") && find(p.CapsuleGet, "PyCapsule_GetPointer") &&
        find(p.DecRef, "Py_DecRef") && find(p.ErrFetch, "PyErr_Fetch") &&
        find(p.Str, "PyObject_Str") && find(p.AsUTF8, "PyUnicode_AsUTF8") &&
        find(p.RunString, "PyRun_SimpleString");
    if (!ok) {
      p.error = "the Python C API is incomplete in this process";
      return;
    }
    if (p.IsInitialized()) return;
    p.InitializeEx(0);
    // After the caller's PYTHONPATH: an installed program's package, then this build's.
    std::string path = "import sys\n";
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec && !std::string(TRACKLAB_INSTALL_PYTHON_DIR).empty())
      path += "sys.path.append(" +
              py_literal((self.parent_path() / TRACKLAB_INSTALL_PYTHON_DIR).lexically_normal()) +
              ")\n";
    if (!std::string(TRACKLAB_BUILD_PYTHON_DIR).empty())
      path += "sys.path.append(" + py_literal(TRACKLAB_BUILD_PYTHON_DIR) + ")\n";
    p.RunString(path.c_str());
    p.SaveThread();
  });
  return p;
}

// The pending Python exception as text (and cleared).
std::string fetch_error(PythonC& p) {
  PythonC::Obj type = nullptr, value = nullptr, trace = nullptr;
  p.ErrFetch(&type, &value, &trace);
  std::string what = "unknown error";
  if (value) {
    if (PythonC::Obj s = p.Str(value)) {
      if (const char* c = p.AsUTF8(s)) what = c;
      p.DecRef(s);
    }
  }
  for (PythonC::Obj o : {type, value, trace})
    if (o) p.DecRef(o);
  return what;
}

}  // namespace

bool is_python_controller(const std::string& name) {
  return name.rfind(kPythonControllerPrefix, 0) == 0;
}

Controller load_python_controller(const std::string& name) {
  const std::string label = "controller " + name;
  PythonC& p = python();
  if (!p.error.empty()) throw ControllerError(label + ": " + p.error);
  const int gil = p.GILEnsure();
  const PythonControllerApi* api = nullptr;
  std::string error;
  if (PythonC::Obj core = p.Import("tracklab._core")) {
    if (PythonC::Obj capsule = p.GetAttr(core, "controller_api")) {
      api = static_cast<const PythonControllerApi*>(
          p.CapsuleGet(capsule, "tracklab._core.controller_api"));
      p.DecRef(capsule);
    }
    p.DecRef(core);
  }
  if (!api) error = "cannot import the tracklab package: " + fetch_error(p);
  const tl_controller_plugin* table = nullptr;
  void* self = nullptr;
  void* owner = nullptr;
  char err[1024] = "";
  if (api && api->open(name.c_str(), &table, &self, &owner, err, sizeof err) != 0) error = err;
  p.GILRelease(gil);
  if (!error.empty()) throw ControllerError(label + ": " + error);
  return Controller::from_table(table, self, std::shared_ptr<void>(owner, api->release), name);
}

}  // namespace tracklab
