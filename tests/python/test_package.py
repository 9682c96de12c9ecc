"""The package itself: every python/mpmplan/*.py is in the build tree, every public name has a
docstring, the model round-trips, and `cmake --install` installs an importable package."""
import os
import pathlib
import subprocess
import sys

import pytest

import mpmplan


def test_build_tree_package_has_every_source_module(source_dir):
    sources = sorted(p.name for p in (source_dir / "python" / "mpmplan").glob("*.py"))
    built = pathlib.Path(mpmplan.__file__).parent
    assert "__init__.py" in sources
    for name in sources:
        assert (built / name).read_text() == (source_dir / "python" / "mpmplan" / name).read_text(), name


def test_every_public_name_is_documented():
    assert mpmplan.__doc__
    for name in mpmplan.__all__:
        obj = getattr(mpmplan, name)
        if isinstance(obj, (tuple, str)):
            continue
        assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name


def test_model_round_trips_and_equals_the_cli(model, cli):
    rc, out, err = cli("model", "--json")
    assert rc == 0, err
    assert model.to_json() == out
    again = mpmplan.model_from_yaml(model.to_yaml(), "round trip")
    assert again.to_dict() == model.to_dict()
    assert mpmplan.model_from_yaml(mpmplan.default_model_yaml()).to_dict() == model.to_dict()
    path = os.path.join(os.environ.get("MPM_SOURCE_DIR", str(pathlib.Path(__file__).parents[2])),
                        "examples", "robots", "thesis.yaml")
    assert mpmplan.load_model(path).to_dict() == model.to_dict()


def test_edited_model_is_validated(model):
    m = mpmplan.Model(model)
    m.geometry.a = -0.2
    with pytest.raises(mpmplan.InputError) as e:
        m.validate("edited")
    assert str(e.value).startswith("edited: ") and "geometry.a" in str(e.value)
    assert model.geometry.a == 0.2


def test_cmake_install_gives_an_importable_package(tmp_path):
    binary_dir = os.environ.get("MPM_BINARY_DIR")
    assert binary_dir, "MPM_BINARY_DIR must name the build folder (ctest sets it)"
    prefix = tmp_path / "prefix"
    p = subprocess.run(["cmake", "--install", binary_dir, "--prefix", str(prefix)], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    site = prefix / "lib" / "python3" / "dist-packages"
    assert (site / "mpmplan" / "__init__.py").is_file()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    code = ("import mpmplan; m = mpmplan.default_model(); "
            "print(mpmplan.__file__); print(mpmplan.fk(m, [0, 0, 1.15, 1.15, 1.15]).singularity)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path,
                       timeout=60)
    assert p.returncode == 0, p.stderr
    file_line, singularity = p.stdout.split()
    assert file_line.startswith(str(site)) and singularity == "none"
