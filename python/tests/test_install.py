# Installed, the module works away from the source and build trees: install the python, runtime
# (robots/, worlds/) and controllers components into a scratch prefix and, from an unrelated
# folder with no tracklab variables set, import it and run the example.
import os
import subprocess
import sys
import textwrap

import pytest


def test_installed_module_runs_from_elsewhere(tmp_path):
    build = os.environ.get("TRACKLAB_BINARY_DIR")
    pydir = os.environ.get("TRACKLAB_PYTHON_INSTALL_DIR")
    if not build or not pydir:
        pytest.skip("run through ctest (needs TRACKLAB_BINARY_DIR, TRACKLAB_PYTHON_INSTALL_DIR)")
    prefix = tmp_path / "prefix"
    for component in ("python", "runtime", "controllers"):
        subprocess.run(["cmake", "--install", build, "--component", component, "--prefix",
                        str(prefix)], check=True, capture_output=True)
    site = prefix / pydir
    assert (site / "tracklab" / "__init__.py").exists()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith("TRACKLAB_")}
    env["PYTHONPATH"] = str(site)
    script = textwrap.dedent("""
        import tracklab
        print(tracklab.__file__)
        print(tracklab.data_root())
        print([c["path"] for c in tracklab.controllers() if c["name"] == "lacr"][0])
        s = tracklab.Scenario.load("worlds/paper-square.yaml").set(
            {"controller.name": "lacr", "controller.k_x": 0.8, "duration": 1})
        r = tracklab.run(s)
        r.save("runs/sq")
        print(r.status, r.metrics["ise"]["truth"]["e_x"] >= 0)
    """)
    out = subprocess.run([sys.executable, "-c", script], cwd=elsewhere, env=env, check=True,
                         capture_output=True, text=True).stdout.splitlines()
    assert out[0] == str(site / "tracklab" / "__init__.py")
    assert os.path.realpath(out[1]) == os.path.realpath(prefix / "share" / "tracklab")
    assert os.path.realpath(out[2]).startswith(os.path.realpath(prefix / "lib"))
    assert out[3] == "complete True"
    run_yaml = (elsewhere / "runs" / "sq" / "run.yaml").read_text()
    assert f"{os.path.realpath(prefix)}/share/tracklab/robots/pioneer3dx/pioneer3dx.urdf" in \
        run_yaml.replace(str(prefix), os.path.realpath(prefix))
