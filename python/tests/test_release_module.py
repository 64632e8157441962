# A Release build (the build type a user picks first) gives a module that imports, whichever
# linker the top CMakeLists chose: configures one beside this build, builds only the module and
# imports it in a fresh interpreter.
import os
import subprocess
import sys

import pytest


def test_release_build_module_imports(tmp_path):
    build = os.environ.get("TRACKLAB_BINARY_DIR")
    source = os.environ.get("TRACKLAB_SOURCE_DIR")
    if not build or not source:
        pytest.skip("run through ctest (needs TRACKLAB_BINARY_DIR, TRACKLAB_SOURCE_DIR)")
    # Beside the build folder, at its depth, and with its compile flags: ccache then serves every
    # object this build compiled (it rewrites paths relative to the compile's folder).
    release = build.rstrip("/") + "-release-module"
    flags = os.environ.get("TRACKLAB_CONFIG_CXX_FLAGS", "")
    launcher = os.environ.get("TRACKLAB_CXX_LAUNCHER", "")
    # Without ccache every object is compiled again: at -O0, a third of the -O2 time. What fails
    # is pybind11's -flto (from the Release build type, not these flags) meeting the linker.
    if not launcher:
        flags = "-O0"
    configure = ["cmake", "-S", source, "-B", release, "-DCMAKE_BUILD_TYPE=Release",
                 f"-DCMAKE_CXX_FLAGS_RELEASE={flags}", f"-DCMAKE_C_FLAGS_RELEASE={flags}",
                 f"-DCMAKE_CXX_COMPILER_LAUNCHER={launcher}",
                 f"-DCMAKE_C_COMPILER_LAUNCHER={launcher}", "-DTRACKLAB_BUILD_TESTS=OFF",
                 "-DTRACKLAB_BUILD_BENCH=OFF", "-DTRACKLAB_BUILD_PYTHON=ON"]
    env = dict(os.environ, CCACHE_SLOPPINESS="pch_defines,time_macros")
    for cmd in (configure, ["cmake", "--build", release, "--target", "tracklab_python", "-j2"]):
        done = subprocess.run(cmd, env=env, capture_output=True, text=True)
        assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    env = {k: v for k, v in os.environ.items() if not k.startswith("TRACKLAB_")}
    env["PYTHONPATH"] = os.path.join(release, "python")
    script = "import tracklab; print(tracklab._core.__file__); print(tracklab.Scenario().T)"
    done = subprocess.run([sys.executable, "-c", script], env=env, cwd=tmp_path,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    path, T = done.stdout.split()
    assert path.startswith(release + "/python/tracklab/")
    assert float(T) == 0.1  # the paper's control period, the scenario default
