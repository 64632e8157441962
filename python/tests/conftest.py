# Shared by the tracklab Python tests: where the source, the command and the scenarios are, and
# the example's pure-pursuit controller (one definition, the one the README shows).
import importlib.util
import os
import pathlib

import pytest

SOURCE = pathlib.Path(os.environ.get("TRACKLAB_SOURCE_DIR",
                                     pathlib.Path(__file__).resolve().parents[2]))
SQUARE = SOURCE / "worlds" / "paper-square.yaml"


def load_example():
    spec = importlib.util.spec_from_file_location(
        "pure_pursuit_example", SOURCE / "examples" / "python" / "pure_pursuit.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def exe():
    path = os.environ.get("TRACKLAB_EXE")
    if not path:
        pytest.skip("TRACKLAB_EXE not set (run through ctest)")
    return path


@pytest.fixture(scope="session")
def square():
    return SQUARE


@pytest.fixture(scope="session")
def PurePursuit():
    return load_example().PurePursuit
