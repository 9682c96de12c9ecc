"""Model loading and the error contract (InputError carries the CLI's message)."""
import pytest

import mpmplan


def test_default_model_is_the_thesis_robot(model):
    assert isinstance(model, mpmplan.Model)
    assert model.name == "thesis"
    assert model.gravity == pytest.approx(9.81)


def test_input_error_is_a_value_error():
    assert issubclass(mpmplan.InputError, ValueError)


def test_missing_robot_file_raises_with_the_cli_message(cli, tmp_path):
    path = tmp_path / "missing.yaml"
    with pytest.raises(mpmplan.InputError) as err:
        mpmplan.load_model(str(path))
    rc, _, stderr = cli("model", "--robot", path, "--json")
    assert rc == 2
    assert stderr.strip() == "mpm: error: " + str(err.value)
