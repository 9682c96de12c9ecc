"""Bad input raises mpmplan.InputError (a ValueError) carrying the CLI's message: identical for
files (robot, task, result), the same reason with the Python argument's name for arguments."""
import json
import math

import numpy as np
import pytest

import mpmplan

THESIS_YAML = mpmplan.default_model_yaml()
TASK_KEYS = {"start": {"q": [0, 0, 1.3, 0.8, 1.4]}, "goal": {"q": [1, 0.8, 1.1, 1.2, 1.1]}, "N": 10}


def cli_message(cli, *args):
    rc, out, err = cli(*args, "--json")
    assert rc == 2, (rc, out, err)
    assert out == "", "nothing on stdout for bad input"
    assert err.startswith("mpm: error: ") and err.endswith("\n") and err.count("\n") == 1, err
    return err[len("mpm: error: "):-1]


def python_message(fn, *args, **kwargs):
    with pytest.raises(mpmplan.InputError) as e:
        fn(*args, **kwargs)
    assert isinstance(e.value, ValueError)
    return str(e.value)


@pytest.mark.parametrize("name, text", [pytest.param(n, t, id=n) for n, t in [
    ("malformed", "geometry: [a: 0.2\n"),
    ("unknown_key", THESIS_YAML + "colour: red\n"),
    ("nan", THESIS_YAML.replace("a: 0.2 ", "a: .nan ", 1)),
    ("missing_key", THESIS_YAML.replace("  m_p: 0.8 ", "  # m_p: 0.8 ", 1)),
    ("empty", "# nothing\n"),
]])
def test_bad_robot_file_message_is_the_clis(cli, tmp_path, name, text):
    assert text != THESIS_YAML
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    msg = python_message(mpmplan.load_model, str(path))
    assert msg == cli_message(cli, "model", "--robot", path)
    assert str(path) in msg
    # the same text through model_from_yaml, named by its source
    assert python_message(mpmplan.model_from_yaml, text, str(path)) == msg


def test_robot_file_errors_name_the_key(tmp_path):
    msg = python_message(mpmplan.model_from_yaml, THESIS_YAML + "colour: red\n", "robot.yaml")
    assert msg.startswith("robot.yaml: ") and "colour" in msg
    assert "must be finite" in python_message(
        mpmplan.model_from_yaml, THESIS_YAML.replace("a: 0.2 ", "a: .nan ", 1), "r.yaml")


def write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize("name, keys", [pytest.param(n, k, id=n) for n, k in [
    ("unknown_key", {**TASK_KEYS, "colour": "red"}),
    ("nan", {**TASK_KEYS, "start": {"q": [0, 0, math.nan, 0.8, 1.4]}}),
    ("inf_weight", {**TASK_KEYS, "weights": {"w_t": math.inf}}),
    ("missing_goal", {"start": TASK_KEYS["start"], "N": 10}),
    ("short_vector", {**TASK_KEYS, "goal": {"q": [1, 0.8, 1.1]}}),
    ("bad_N", {**TASK_KEYS, "N": 2.5}),
    ("goal_outside_limits", {**TASK_KEYS, "goal": {"q": [1, 0.8, 1.1, 1.9, 1.1]}}),
    ("unknown_discretisation", {**TASK_KEYS, "discretisation": "spline"}),
]])
def test_bad_task_from_a_dict_or_a_file_gives_the_clis_message(cli, tmp_path, name, keys):
    path = tmp_path / f"{name}.yaml"
    # the same keys as a block-style YAML file, written independently of the package
    lines = []
    for k, v in keys.items():
        if isinstance(v, dict):
            lines.append(f"{k}:")
            lines += [f"  {kk}: {yaml_value(vv)}" for kk, vv in v.items()]
        else:
            lines.append(f"{k}: {yaml_value(v)}")
    write(path, "\n".join(lines) + "\n")
    expected = cli_message(cli, "plan", path)
    assert python_message(mpmplan.plan, str(path)) == expected  # a path
    assert python_message(mpmplan.plan, path) == expected  # a pathlib.Path
    # a dict goes through the same loader; named by its source, the message is the file's
    if name != "goal_outside_limits":
        assert python_message(mpmplan.task_from_dict, keys, str(path)) == expected
    else:  # validated against the robot when planned (the message names the key, not the file)
        assert python_message(mpmplan.plan, keys) == expected


def yaml_value(v):
    if isinstance(v, list):
        return "[" + ", ".join(yaml_value(x) for x in v) + "]"
    if isinstance(v, float) and math.isnan(v):
        return ".nan"
    if isinstance(v, float) and math.isinf(v):
        return ".inf"
    return str(v)


def test_malformed_task_yaml(cli, tmp_path):
    path = write(tmp_path / "broken.yaml", "start: {q: [0, 0\n")
    msg = python_message(mpmplan.load_task, str(path))
    assert msg == cli_message(cli, "plan", path)
    assert "malformed YAML" in msg
    assert python_message(mpmplan.task_from_yaml, "start: {q: [0, 0\n", "inline").startswith("inline: malformed YAML")
    missing = tmp_path / "missing.yaml"
    assert python_message(mpmplan.plan, missing) == cli_message(cli, "plan", missing)


def test_argument_errors_are_the_clis_with_the_argument_named(model, cli):
    q = [0, 0, math.nan, 1.0, 1.0]
    assert python_message(mpmplan.fk, model, q) == \
        cli_message(cli, "fk", "--joints", *map(str, q)).replace("--joints", "q")
    outside = [0, 0, 1.0, 1.9, 1.0]
    msg = python_message(mpmplan.fk, model, outside)
    assert msg == cli_message(cli, "fk", "--joints", *map(str, outside)).replace("--joints", "q")
    assert msg.startswith("q th2: ")
    assert python_message(mpmplan.dynamics, model, [0, 0, 1, 1, 1], [0, 0, math.inf, 0, 0]) == \
        cli_message(cli, "dynamics", "--joints", "0", "0", "1", "1", "1", "--qd", "0", "0", "inf", "0", "0") \
        .replace("--qd", "qd")
    assert python_message(mpmplan.plan, N=1) == cli_message(cli, "plan", "--N", "1").replace("--N", "N")
    assert python_message(mpmplan.plan, solver="simplex") == \
        cli_message(cli, "plan", "--solver", "simplex").replace("--solver", "solver")
    assert python_message(mpmplan.pareto, points=1) == \
        cli_message(cli, "pareto", "--points", "1").replace("--points", "points")
    assert python_message(mpmplan.simulate, model, "line", dt=-1.0) == \
        cli_message(cli, "simulate", "--dt", "-1").replace("--dt", "dt")
    assert python_message(mpmplan.profile, model, [0, 0, 1.3, 0.8, 1.4], [0, 0, 1.3, 0.8, 2.4]) == \
        cli_message(cli, "profile", "--from", "0", "0", "1.3", "0.8", "1.4", "--to", "0", "0", "1.3", "0.8", "2.4") \
        .replace("--to", "q_to")


def test_batch_errors_name_the_row(model):
    Q = np.tile([0, 0, 1.15, 1.15, 1.15], (6, 1))
    Q[4, 3] = 1.9
    assert python_message(mpmplan.fk, model, Q).startswith("q[4] th2: ")
    Q[4, 3] = math.nan
    assert python_message(mpmplan.inverse_dynamics, model, Q) == "q[4][3]: value must be finite"
    assert python_message(mpmplan.fk, model, Q[:, :3]) == "q: expected shape (5,) or (n, 5), got (6, 3)"
    assert python_message(mpmplan.fk, model, ["a"] * 5) == "q: expected an array of numbers"
    assert python_message(mpmplan.dynamics, model, Q[:3], np.zeros((2, 5))) == "qd: has 2 rows but q has 3"


def test_unreachable_ik(model, cli_json):
    far = [0.0, 0.0, -0.5]
    r = mpmplan.ik(model, far)  # as the CLI: a result that says so
    j = cli_json("ik", "--platform", *map(str, far))
    assert not r.reachable and not j["reachable"]
    assert r.reason == j["reason"] and np.isnan(r.delta).all() and r.to_dict()["delta"] is None
    with pytest.raises(mpmplan.InputError) as e:  # check=True: an exception
        mpmplan.ik(model, far, check=True)
    assert str(e.value) == f"platform: unreachable ({j['reason']})"
    with pytest.raises(mpmplan.InputError) as e:
        mpmplan.ik(model, pose=np.array([[0, 0, 0.55], [5.0, 0, 0.5]]), base=[0, 0, 0], check=True)
    assert str(e.value).startswith("pose[1]: unreachable (limb ")
    assert python_message(mpmplan.ik, model) == \
        "ik: give platform=[xp, yp, zp] or pose=[x, y, z] (with base=[xm, ym, phim])"


def test_bad_result_files(tmp_path):
    missing = tmp_path / "none.json"
    assert python_message(mpmplan.load_result, missing) == f"{missing}: cannot open result file: No such file or directory"
    bad = write(tmp_path / "bad.json", "{not json")
    assert python_message(mpmplan.load_result, bad).startswith(f"{bad}: malformed JSON")
    no_knots = write(tmp_path / "no_knots.json", json.dumps({"status": "converged"}))
    msg = python_message(mpmplan.load_result, no_knots)
    assert msg.startswith(f"{no_knots}: ") and len(msg) > len(str(no_knots)) + 2
