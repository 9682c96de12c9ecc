"""Shared fixtures of the mpmplan pytest suite (run by ctest as python_pytest).

ctest sets PYTHONPATH to the build-tree package, MPM_CLI to the `mpm` of the same build and
MPM_SOURCE_DIR to the source tree; run by hand:
  PYTHONPATH=build-py/python MPM_CLI=build-py/bin/mpm python3 -m pytest tests/python -q
"""
import json
import os
import pathlib
import subprocess

import pytest

import mpmplan

SOURCE_DIR = pathlib.Path(os.environ.get("MPM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


@pytest.fixture(scope="session")
def model():
    return mpmplan.default_model()


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE_DIR


@pytest.fixture(scope="session")
def cli_path():
    path = os.environ.get("MPM_CLI")
    assert path, "MPM_CLI must name the mpm executable of this build (ctest sets it)"
    assert os.access(path, os.X_OK), f"MPM_CLI={path} is not an executable"
    return path


@pytest.fixture(scope="session")
def cli(cli_path):
    """Runs `mpm ARGS...`; returns (exit code, stdout, stderr)."""

    def run(*args):
        p = subprocess.run([cli_path, *map(str, args)], capture_output=True, text=True, timeout=120)
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """Runs `mpm ARGS... --json`, asserts exit 0 and returns the parsed object."""

    def run(*args):
        rc, out, err = cli(*args, "--json")
        assert rc == 0, err
        return json.loads(out)

    return run


@pytest.fixture()
def rng():
    """A seeded generator: every run draws the same configurations."""
    import numpy as np

    return np.random.default_rng(20240607)


def random_configurations(model, rng, n):
    """n configurations drawn uniformly inside the joint limits that the Delta can assemble
    (about 9 % of the box cannot: those draws are redrawn)."""
    import numpy as np

    out = []
    while len(out) < n:
        q = rng.uniform(model.limits.q_min, model.limits.q_max)
        try:
            mpmplan.fk(model, q)
        except mpmplan.InputError:
            continue
        out.append(q)
    return np.array(out)


def cli_numbers(values):
    """Numbers as CLI arguments that parse back to the same doubles."""
    return [repr(float(v)) for v in values]
