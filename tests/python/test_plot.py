"""Figures of mpmplan.plot and `mpm plot`: files written and valid, the plotted data equal to the
result files (read back from the Matplotlib figures), the torque limits at the model's limits,
the end-effector velocity against J(q) qd of the CLI, bad input.

Runs under ctest's python_pytest (PYTHONPATH = the build-tree package, MPM_CLI = the build's
mpm); by hand: PYTHONPATH=build/python MPM_CLI=build/bin/mpm python3 -m pytest tests/python."""
import csv
import json
import os
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from mpmplan import plot as mp

PY = "/usr/bin/python3"
JOINTS = ("thL", "thR", "th1", "th2", "th3")


def cli():
    path = os.environ.get("MPM_CLI") or mp.find_cli()
    assert path and os.access(path, os.X_OK), "the mpm executable: set MPM_CLI"
    return path


def mpm(*args, check=True):
    r = subprocess.run([cli(), *map(str, args)], capture_output=True, text=True)
    if check:
        assert r.returncode == 0, r.stderr
    return r


def run_plot(*args):
    """python3 -m mpmplan.plot ARGS in a clean process (the same package as this test)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    return subprocess.run([PY, "-m", "mpmplan.plot", *map(str, args)], capture_output=True, text=True, env=env)


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("plot")


@pytest.fixture(scope="module")
def plan_dir(work):
    """A small real plan: the thesis's case 3 with N = 10."""
    d = work / "p10"
    r = mpm("plan", "--N", 10, "--out", d, "--json", check=False)
    assert r.returncode in (0, 1), r.stderr
    return d


@pytest.fixture(scope="module")
def plan(plan_dir):
    with open(plan_dir / "trajectory.json") as f:
        return json.load(f)


@pytest.fixture(scope="module")
def samples(plan_dir):
    """samples.csv read here with the csv module, as {column: array}."""
    with open(plan_dir / "samples.csv") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


@pytest.fixture(scope="module")
def limits():
    return json.loads(mpm("model", "--json").stdout)["limits"]


def line(fig, gid):
    found = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid() == gid]
    assert len(found) == 1, f"{gid}: {len(found)} lines"
    return np.asarray(found[0].get_xdata(), float), np.asarray(found[0].get_ydata(), float)


def is_png(path):
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return False
    w, h = struct.unpack(">II", head[16:24])
    return w > 100 and h > 100


def is_svg(path):
    root = ET.parse(path).getroot()
    return root.tag.endswith("svg") and len(list(root.iter())) > 50


# ---- files --------------------------------------------------------------------------------

def test_plan_figures_written_as_png_and_svg(plan_dir, work):
    out = work / "figs_plan"
    r = run_plot(plan_dir / "trajectory.json", "--out", out, "--json")
    assert r.returncode == 0, r.stderr
    reply = json.loads(r.stdout)
    assert reply["kind"] == "plan"
    expected = {f"p10_{f}.{e}" for f in mp.PLAN_FIGURES for e in ("png", "svg")}
    assert set(os.listdir(out)) == expected  # no temporary files left behind
    assert sorted(os.path.basename(p) for p in reply["files"]) == sorted(expected)
    for f in mp.PLAN_FIGURES:
        assert is_png(out / f"p10_{f}.png"), f
        assert is_svg(out / f"p10_{f}.svg"), f


def test_axes_are_labelled_with_units(plan, samples, limits):
    figs = mp.plan_figures(plan, limits=limits)
    for name, fig in figs.items():
        for ax in fig.axes:
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                if label:
                    assert "[" in label and "]" in label, f"{name}: '{label}' has no unit"
            assert ax.get_ylabel(), f"{name}: an axis without a y label"
    mp.close(figs)


# ---- plotted data equal the result's -------------------------------------------------------

def test_plan_lines_equal_the_knots_and_the_samples(plan, plan_dir, samples, limits):
    kind, d, rows = mp.load_result(str(plan_dir / "trajectory.json"))
    assert kind == "plan" and rows is not None
    figs = mp.plan_figures(d, limits=limits, samples=rows)
    t = np.array([k["t"] for k in plan["knots"]])
    for j, jn in enumerate(JOINTS):
        for key, fig in (("q", figs["joints"]), ("tau", figs["torques"])):
            x, y = line(fig, f"knots:{key}:{jn}")
            np.testing.assert_array_equal(x, t)
            np.testing.assert_array_equal(y, [k[key][j] for k in plan["knots"]])
            x, y = line(fig, f"samples:{key}:{jn}")
            np.testing.assert_array_equal(x, samples["t"])
            np.testing.assert_array_equal(y, samples[f"{key}_{jn}"])
    for i, a in enumerate(("x", "y", "z", "phi")):
        x, y = line(figs["ee_position"], f"knots:pose:{a}")
        np.testing.assert_array_equal(y, [k["pose"][i] for k in plan["knots"]])
        x, y = line(figs["ee_position"], f"samples:pose:{a}")
        np.testing.assert_array_equal(y, samples[a])
    x, y = line(figs["periods"], "periods:h")
    np.testing.assert_array_equal(x, np.arange(len(plan["knots"]) - 1))
    np.testing.assert_array_equal(y, [k["h"] for k in plan["knots"][:-1]])
    assert abs(y.sum() - plan["duration"]) < 1e-9
    x, y = line(figs["top_view"], "path:base")
    np.testing.assert_array_equal(x, samples["x_m"])
    np.testing.assert_array_equal(y, samples["y_m"])
    x, y = line(figs["top_view"], "path:ee")
    np.testing.assert_array_equal(x, samples["x"])
    np.testing.assert_array_equal(y, samples["y"])
    mp.close(figs)


def test_torque_and_period_limits_at_the_models_limits(plan, limits):
    figs = mp.plan_figures(plan, limits=limits)
    for j, jn in enumerate(JOINTS):
        for key in ("tau_min", "tau_max"):
            _, y = line(figs["torques"], f"limit:{key}:{jn}")
            np.testing.assert_array_equal(y, [limits[key][j]] * 2)
    for key in ("h_min", "h_max"):
        _, y = line(figs["periods"], f"limit:{key}")
        np.testing.assert_array_equal(y, [limits[key]] * 2)
    mp.close(figs)
    figs = mp.plan_figures(plan)  # no limits: nothing drawn at a made-up value
    assert not [ln for ax in figs["torques"].axes for ln in ax.get_lines() if str(ln.get_gid()).startswith("limit:")]
    mp.close(figs)


def test_mpm_plot_draws_the_tasks_overridden_limits(plan_dir, work):
    task = work / "override.yaml"
    task.write_text("start:\n  q: [0, 0, 1.3, 0.8, 1.4]\ngoal:\n  q: [1, 0.8, 1.1, 1.2, 1.1]\n"
                    "limits:\n  tau_max: [1.5, 1.5, 3.5, 3.25, 3.5]\n")
    out = work / "figs_override"
    r = mpm("plot", plan_dir / "trajectory.json", "--out", out, "--task", task, "--format", "svg", check=False)
    assert r.returncode == 0, r.stderr
    svg = (out / "p10_torques.svg").read_text()
    # The SVG keeps the gids: the limit lines are there, at the overridden values' heights.
    for jn in JOINTS:
        assert f'id="limit:tau_max:{jn}"' in svg
    # Same through Python with the overridden limits: compare the figure data.
    limits = json.loads(mpm("model", "--json").stdout)["limits"]
    limits["tau_max"] = [1.5, 1.5, 3.5, 3.25, 3.5]
    with open(plan_dir / "trajectory.json") as f:
        figs = mp.plan_figures(json.load(f), limits=limits)
    _, y = line(figs["torques"], "limit:tau_max:th2")
    assert y[0] == 3.25
    mp.close(figs)


def test_end_effector_velocity_equals_jacobian_times_joint_rates(plan_dir, samples):
    """The velocity figure (time derivative of the sampled pose) against J(q, base) qd of mpm fk."""
    kind, d, rows = mp.load_result(str(plan_dir / "trajectory.json"))
    figs = mp.plan_figures(d, samples=rows)
    curves = {a: line(figs["ee_velocity"], f"velocity:{a}")[1] for a in ("x", "y", "z", "phi")}
    n = len(samples["t"])
    for i in np.linspace(5, n - 6, 6).astype(int):
        q = [samples[f"q_{j}"][i] for j in JOINTS]
        qd = np.array([samples[f"qd_{j}"][i] for j in JOINTS])
        base = [samples["x_m"][i], samples["y_m"][i], samples["phi_m"][i]]
        fk = json.loads(mpm("fk", "--joints", *q, "--base", *base, "--json").stdout)
        v = np.array(fk["jacobian"]) @ qd
        got = np.array([curves[a][i] for a in ("x", "y", "z", "phi")])
        np.testing.assert_allclose(got, v, atol=2e-5, err_msg=f"sample {i}")
    mp.close(figs)


def test_a_python_result_object_gives_the_same_figures(plan, limits, tmp_path):
    class Result:  # duck-typed: what the package's result objects offer
        def to_dict(self):
            return plan

    a = mp.figures(Result(), limits=limits)
    b = mp.figures(plan, limits=limits)
    assert list(a) == list(mp.PLAN_FIGURES)
    for name in a:
        for gid in ("knots:q:th1", "knots:tau:thL", "knots:pose:z", "periods:h", "limit:tau_max:th3"):
            if any(ln.get_gid() == gid for ax in b[name].axes for ln in ax.get_lines()):
                np.testing.assert_array_equal(line(a[name], gid)[1], line(b[name], gid)[1])
    mp.close(a)
    mp.close(b)
    written = mp.plot(Result(), tmp_path / "obj", limits=limits, formats=("png",))
    assert sorted(os.path.basename(p) for p in written) == sorted(f"plan_{f}.png" for f in mp.PLAN_FIGURES)
    assert sorted(os.listdir(tmp_path / "obj")) == sorted(os.path.basename(p) for p in written)
    assert all(is_png(p) for p in written)


def test_a_rename_failing_part_way_puts_back_the_earlier_figures(plan, limits, tmp_path, monkeypatch):
    out = tmp_path / "figs"
    first = mp.plot(plan, out, limits=limits, formats=("svg",))
    before = {p: open(p, "rb").read() for p in first}
    real_replace = os.replace
    calls = []

    def failing_replace(src, dst):
        calls.append(dst)
        if len(calls) == 3:  # the third figure: the first two are in place already
            raise OSError(28, "No space left on device")
        return real_replace(src, dst)

    monkeypatch.setattr(mp.os, "replace", failing_replace)
    fig = mp.figures(plan, limits=limits)
    fig[next(iter(fig))].suptitle("changed")  # so that a new first figure would differ
    with pytest.raises(mp.ResultError, match="cannot write the figures"):
        mp.save_figures(fig, str(out), "plan", formats=("svg",))
    mp.close(fig)
    monkeypatch.setattr(mp.os, "replace", real_replace)
    assert len(calls) >= 3
    assert sorted(os.listdir(out)) == sorted(os.path.basename(p) for p in first)  # nothing left over
    for p, data in before.items():
        assert open(p, "rb").read() == data, p


def test_knots_csv_gives_the_same_knot_data(plan_dir, plan):
    kind, d, rows = mp.load_result(str(plan_dir / "knots.csv"))
    assert kind == "plan" and rows is None
    figs = mp.plan_figures(d)
    _, y = line(figs["joints"], "knots:q:th2")
    np.testing.assert_allclose(y, [k["q"][3] for k in plan["knots"]], rtol=0, atol=1e-15)
    mp.close(figs)


def test_pareto_front_points(work):
    d = work / "pareto"
    r = mpm("pareto", "--N", 10, "--points", 3, "--out", d, "--json", check=False)
    assert r.returncode in (0, 1), r.stderr
    front = json.loads((d / "pareto.json").read_text())
    figs = mp.figures(str(d / "pareto.json"))
    x, y = line(figs["pareto"], "pareto:front")
    np.testing.assert_array_equal(x, [p["duration"] for p in front["points"]])
    np.testing.assert_array_equal(y, [p["energy"] for p in front["points"]])
    _, y = line(figs["pareto"], "pareto:min_energy")
    assert y[0] == front["min_energy"]
    mp.close(figs)
    out = work / "figs_pareto"
    r = mpm("plot", d / "pareto.json", "--out", out, check=False)
    assert r.returncode == 0, r.stderr
    assert is_png(out / "pareto_pareto.png") and is_svg(out / "pareto_pareto.svg")


@pytest.mark.parametrize("scenario", ["line", "parabola"])
def test_controller_loci_errors_and_condition_number(work, scenario):
    path = work / f"simulate_{scenario}.json"
    path.write_text(mpm("simulate", "--scenario", scenario, "--duration", 2, "--json").stdout)
    sim = json.loads(path.read_text())
    figs = mp.figures(str(path))
    assert list(figs) == list(mp.SIMULATION_FIGURES)
    s = sim["samples"]
    x, y = line(figs["loci"], "desired:xy")
    np.testing.assert_array_equal(x, [p["pose_desired"][0] for p in s])
    np.testing.assert_array_equal(y, [p["pose_desired"][1] for p in s])
    x, y = line(figs["loci"], "actual:xz")
    np.testing.assert_array_equal(x, [p["pose"][0] for p in s])
    np.testing.assert_array_equal(y, [p["pose"][2] for p in s])
    x, y = line(figs["errors"], "error:position")
    np.testing.assert_array_equal(x, [p["t"] for p in s])
    np.testing.assert_array_equal(y, [p["position_error"] for p in s])
    _, y = line(figs["errors"], "error:heading")
    np.testing.assert_array_equal(y, [p["heading_error"] for p in s])
    _, y = line(figs["condition"], "condition")
    np.testing.assert_array_equal(y, [p["condition_number"] for p in s])
    assert max(y) <= sim["max_condition_number"]  # that maximum is over every RK4 step, not only the samples
    mp.close(figs)


def test_self_motion_condition_number(work):
    path = work / "hold.json"
    path.write_text(mpm("simulate", "--scenario", "hold", "--self-motion", 0.001, "--joint-limit-gain", 0,
                        "--duration", 2, "--json").stdout)
    sim = json.loads(path.read_text())
    figs = mp.figures(str(path))
    assert list(figs) == list(mp.HOLD_FIGURES)
    _, y = line(figs["condition"], "condition")
    np.testing.assert_array_equal(y, [p["condition_number"] for p in sim["samples"]])
    _, y = line(figs["joints"], "q:th1")
    np.testing.assert_array_equal(y, [p["q"][2] for p in sim["samples"]])
    mp.close(figs)


def test_tracked_plan(plan_dir, work):
    d = work / "tracking"
    r = mpm("simulate", "--trajectory", plan_dir / "trajectory.json", "--out", d, check=False)
    assert r.returncode == 0, r.stderr
    tr = json.loads((d / "tracking.json").read_text())
    figs = mp.figures(str(d / "tracking.json"))
    assert list(figs) == list(mp.TRACKING_FIGURES)
    s = tr["samples"]
    for j, jn in enumerate(JOINTS):
        x, y = line(figs["joint_errors"], f"joint_error:{jn}")
        np.testing.assert_array_equal(x, [p["t"] for p in s])
        np.testing.assert_array_equal(y, [p["q"][j] - p["q_desired"][j] for p in s])
        _, y = line(figs["tracking_torques"], f"tau_feedforward:{jn}")
        np.testing.assert_array_equal(y, [p["tau_feedforward"][j] for p in s])
        _, y = line(figs["tracking_torques"], f"limit:tau_max:{jn}")
        assert y[0] == tr["tau_max"][j]
    _, y = line(figs["tracking_errors"], "error:position")
    np.testing.assert_array_equal(y, [p["position_error"] for p in s])
    assert max(y) <= tr["max_position_error"]
    mp.close(figs)


# ---- bad input: exit 2, a message naming the file and the reason, nothing written ----------

def bad_cases(plan_dir, work):
    text = (plan_dir / "trajectory.json").read_text()
    plan = json.loads(text)
    cases = {}

    def put(name, content):
        p = work / "bad" / name
        p.parent.mkdir(exist_ok=True)
        p.write_text(content)
        return p

    cases["missing"] = (work / "bad" / "nope.json", "no such file")
    cases["truncated"] = (put("truncated.json", text[: len(text) // 2]), "invalid JSON")
    cases["empty"] = (put("empty.json", ""), "empty file")
    p = json.loads(text)
    p["knots"][3]["q"] = p["knots"][3]["q"][:4]
    cases["short q"] = (put("short_q.json", json.dumps(p)), "knots[3].q: expected a list of 5 numbers")
    p = json.loads(text)
    p["knots"][2]["tau"][1] = None  # what the C++ writers make of a NaN
    cases["null"] = (put("null.json", json.dumps(p)), "knots[2].tau[1]: expected a number")
    p = json.loads(text)
    p["knots"][2]["t"] = float("nan")
    cases["nan"] = (put("nan.json", json.dumps(p)), "knots[2].t: value must be finite")
    p = dict(plan, knots=plan["knots"][:1])
    cases["one knot"] = (put("one_knot.json", json.dumps(p)), "no trajectory")
    cases["not a result"] = (put("other.json", json.dumps({"hello": 1})), "not a result of mpm")
    header = (plan_dir / "samples.csv").read_text().splitlines()[0]
    cases["header only"] = (put("samples.csv", header + "\n"), "no trajectory")
    rows = (plan_dir / "knots.csv").read_text().splitlines()
    cases["truncated csv"] = (put("knots.csv", "\n".join(rows[:4] + [rows[4][: len(rows[4]) // 2]]) + "\n"),
                              "truncated file")
    cases["folder"] = (plan_dir, "is a folder")
    return cases


def test_bad_input_python(plan_dir, work, capsys, monkeypatch):
    monkeypatch.delenv("MPM_PLOT_PROG", raising=False)
    for what, (path, reason) in bad_cases(plan_dir, work).items():
        out = work / f"out_bad_py_{what.replace(' ', '_')}"
        assert mp.main([str(path), "--out", str(out)]) == 2, what
        err = capsys.readouterr().err
        assert str(path) in err and reason in err, (what, err)
        assert err.startswith("mpmplan.plot: error:"), err
        assert not out.exists(), what


def test_bad_input_mpm_plot(plan_dir, work):
    cases = bad_cases(plan_dir, work)
    for what in ("missing", "truncated", "short q", "header only", "folder"):
        path, reason = cases[what]
        out = work / f"out_bad_cli_{what.replace(' ', '_')}"
        r = mpm("plot", path, "--out", out, check=False)
        assert r.returncode == 2, (what, r.stderr)
        assert r.stderr.startswith("mpm: error:") and str(path) in r.stderr and reason in r.stderr, (what, r.stderr)
        assert r.stdout == ""
        assert not out.exists(), what


def test_stale_samples_next_to_the_plan_are_refused(plan_dir, work):
    d = work / "stale"
    d.mkdir()
    plan = json.loads((plan_dir / "trajectory.json").read_text())
    plan["knots"] = plan["knots"][:-1]  # ends earlier than the samples
    (d / "trajectory.json").write_text(json.dumps(plan))
    (d / "samples.csv").write_text((plan_dir / "samples.csv").read_text())
    r = run_plot(d / "trajectory.json", "--out", d / "figs")
    assert r.returncode == 2 and "samples.csv" in r.stderr and "stale" in r.stderr, r.stderr
    assert not (d / "figs").exists()


def test_unwritable_output_and_bad_options(plan_dir, work):
    blocker = work / "a_file"
    blocker.write_text("x")
    r = run_plot(plan_dir / "trajectory.json", "--out", blocker / "sub")
    assert r.returncode == 2 and "--out" in r.stderr and "cannot create" in r.stderr, r.stderr
    r = mpm("plot", plan_dir / "trajectory.json", "--out", blocker / "sub", check=False)
    assert r.returncode == 2 and r.stderr.startswith("mpm: error: --out"), r.stderr
    r = run_plot(plan_dir / "trajectory.json", "--out", work / "fmt", "--format", "gif")
    assert r.returncode == 2 and "--format" in r.stderr and "gif" in r.stderr, r.stderr
    assert not (work / "fmt").exists()
    r = mpm("plot", plan_dir / "trajectory.json", "--out", work / "rob", "--robot", work / "no_robot.yaml", check=False)
    assert r.returncode == 2 and "no_robot.yaml" in r.stderr, r.stderr
    assert not (work / "rob").exists()
    bad_model = work / "bad_model.json"
    bad_model.write_text(json.dumps({"limits": {"tau_min": [1, 2]}}))
    r = run_plot(plan_dir / "trajectory.json", "--out", work / "bm", "--model", bad_model)
    assert r.returncode == 2 and "bad_model.json" in r.stderr and "tau_min" in r.stderr, r.stderr
