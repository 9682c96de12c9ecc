"""plan(), pareto(), load_result() and sample_plan() against `mpm plan` / `mpm pareto` for the
same small task (N = 10, a joint goal): the same result fields, from a path and from a dict."""
import json

import numpy as np
import pytest

import mpmplan

TASK = {
    "name": "small joint goal",
    "start": {"q": [0, 0, 1.3, 0.8, 1.4]},
    "goal": {"q": [0.3, 0.2, 1.2, 1.0, 1.3]},
    "weights": {"U": 0.1, "w_t": 1},
    "N": 10,
}
TASK_YAML = """name: small joint goal
start:
  q: [0, 0, 1.3, 0.8, 1.4]
goal:
  q: [0.3, 0.2, 1.2, 1.0, 1.3]
weights:
  U: 0.1
  w_t: 1
N: 10
"""


def without_timing(d):
    d = dict(d)
    d.pop("solve_time_ms")
    return d


@pytest.fixture(scope="module")
def task_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("plan") / "small.yaml"
    path.write_text(TASK_YAML)
    return path


@pytest.fixture(scope="module")
def cli_plan(cli, task_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("plan-out") / "dir"
    rc, stdout, err = cli("plan", task_file, "--json", "--out", out, "--rate", "200")
    assert rc in (0, 1), err
    j = json.loads(stdout)
    assert (rc == 0) == (j["status"] == "converged")
    return j, out


@pytest.fixture(scope="module")
def py_plan(task_file):
    return mpmplan.plan(task_file)


def test_plan_of_a_file_has_the_clis_fields(py_plan, cli_plan):
    j, _ = cli_plan
    r = py_plan
    assert set(r.to_dict()) == set(j)
    assert without_timing(r.to_dict()) == without_timing(j)  # deterministic: the same numbers
    assert r.solve_time_ms > 0
    # attributes carry the contract's names
    assert r.status == j["status"] and r.duration == j["duration"]
    assert r.objective.total == j["objective"]["total"] and r.objective.energy == j["objective"]["energy"]
    assert r.iterations.outer == j["iterations"]["outer"] and r.iterations.inner == j["iterations"]["inner"]
    assert r.max_violation == j["max_violation"]
    assert len(r.knots) == 11
    for name, width in (("q", 5), ("qd", 5), ("qdd", 5), ("tau", 5), ("base", 3), ("pose", 4)):
        assert getattr(r.knots, name).shape == (11, width)
        np.testing.assert_array_equal(getattr(r.knots, name), [k[name] for k in j["knots"]])
    assert r.knots[4].t == j["knots"][4]["t"] and r.knots[4].h == j["knots"][4]["h"]


def test_the_plan_does_what_the_task_says(py_plan):
    r = py_plan
    assert r.status == "converged", r.message
    np.testing.assert_allclose(r.knots.q[0], TASK["start"]["q"], atol=1e-12)
    np.testing.assert_allclose(r.knots.q[-1], TASK["goal"]["q"], atol=1e-5)
    np.testing.assert_allclose(r.knots.qd[[0, -1]], 0, atol=1e-5)
    np.testing.assert_allclose(np.cumsum(r.knots.h)[:-1], r.knots.t[1:], rtol=1e-12)
    assert r.duration == pytest.approx(r.knots.t[-1], rel=1e-12)
    # the reported poses are the forward kinematics of the knots
    k = mpmplan.fk(mpmplan.default_model(), r.knots.q, r.knots.base)
    np.testing.assert_allclose(k.pose, r.knots.pose, atol=1e-9)
    # the knots' torques are inverse dynamics of the knots' states
    tau = mpmplan.inverse_dynamics(mpmplan.default_model(), r.knots.q, r.knots.qd, r.knots.qdd)
    np.testing.assert_allclose(tau, r.knots.tau, atol=1e-6)


def test_plan_of_a_dict_equals_the_plan_of_the_file(py_plan):
    r = mpmplan.plan(TASK)
    assert without_timing(r.to_dict()) == without_timing(py_plan.to_dict())
    t = mpmplan.task_from_dict(TASK)
    assert t.N == 10 and t.name == "small joint goal"
    assert t.to_yaml() == mpmplan.task_from_yaml(TASK_YAML).to_yaml()


def test_overrides_of_N_and_solver(task_file):
    r = mpmplan.plan(task_file, N=6, solver="newton")
    assert len(r.knots) == 7
    t = mpmplan.load_task(str(task_file))
    t.N = 6
    assert without_timing(mpmplan.plan(t, solver="newton").to_dict()) == without_timing(r.to_dict())
    assert "newton" in mpmplan.solver_names


def test_time_limit_overrides_the_tasks(py_plan):
    cut = mpmplan.plan(TASK, time_limit=1e-6)
    assert cut.status == "time_limit"
    lifted = mpmplan.plan(dict(TASK, solver={"time_limit": 1e-6}), time_limit=600)
    assert without_timing(lifted.to_dict()) == without_timing(py_plan.to_dict())
    front = mpmplan.pareto(TASK, 2, time_limit=1e-6)
    assert [p.status for p in front.points] == ["time_limit", "time_limit"]


def test_load_result_reads_the_clis_file(cli_plan, py_plan):
    j, out = cli_plan
    r = mpmplan.load_result(out / "trajectory.json")
    assert r.to_dict() == j
    assert without_timing(r.to_dict()) == without_timing(py_plan.to_dict())


def test_sample_plan_equals_the_clis_samples_csv(cli_plan):
    j, out = cli_plan
    header = (out / "samples.csv").read_text().splitlines()[0].split(",")
    rows = np.loadtxt(out / "samples.csv", delimiter=",", skiprows=1, ndmin=2)
    s = mpmplan.sample_plan(mpmplan.load_result(out / "trajectory.json"), rate=200)
    assert s.q.shape == (len(rows), 5)
    col = {name: i for i, name in enumerate(header)}
    np.testing.assert_allclose(s.t, rows[:, col["t"]], rtol=1e-15, atol=1e-15)
    names = mpmplan.joint_names
    np.testing.assert_allclose(s.q, rows[:, [col[f"q_{n}"] for n in names]], rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(s.tau, rows[:, [col[f"tau_{n}"] for n in names]], rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(s.pose, rows[:, [col[c] for c in ("x", "y", "z", "phi")]], rtol=1e-14, atol=1e-15)
    # a dict of the contract works as well as a Record
    s2 = mpmplan.sample_plan(j, rate=200)
    np.testing.assert_array_equal(s2.q, s.q)


def test_pareto_matches_the_cli(cli, task_file):
    rc, stdout, err = cli("pareto", task_file, "--points", "3", "--N", "8", "--json")
    assert rc in (0, 1), err
    j = json.loads(stdout)
    front = mpmplan.pareto(task_file, 3, N=8)
    assert front.to_dict() == j
    assert len(front.points) == 3 and front.points.weight_time.tolist() == [1.0, 0.5, 0.0]
    assert front.min_time == j["min_time"] and front.min_energy == j["min_energy"]
    assert len(front.plans) == 3
    for p, plan in zip(front.points, front.plans):
        assert plan.duration == p.duration and plan.status == p.status
    # along the front, time goes up as energy goes down, to the solver's tolerance (1e-6): the
    # first two points here both sit at the minimum duration 0.6 s, 0.6000000229 and 0.5999996216
    assert np.all(np.diff(front.points.duration) >= -1e-6)
    assert np.all(np.diff(front.points.energy) <= 1e-6)


def test_thesis_cases():
    t = mpmplan.thesis_case(1, N=12)
    assert isinstance(t, mpmplan.Task) and t.N == 12
    with pytest.raises(mpmplan.InputError, match="^case: expected 1, 2 or 3, got 4$"):
        mpmplan.thesis_case(4)


# Three pairs whose single-pass answers (shipped model) are stretched by more than 25 % (drawn
# from the dataset's box by a seeded search): the retry never gives a costlier answer and keeps
# the goal, the status and the duration = time_scale x predicted_duration bookkeeping.
RETRY_PAIRS = [([0.0971, -1.4451, 0.9036, 1.0743, 1.0985], [0.1174, -1.1944, 0.7611, 1.0304, 1.2979]),
               ([-1.5608, -1.3761, 1.4278, 1.0087, 0.8721], [0.4114, 1.9979, 1.1472, 0.9354, 0.7573]),
               ([-0.9880, -0.1280, 1.2464, 1.0137, 0.7705], [-0.4943, 0.0953, 1.5598, 1.1502, 1.5742])]


def test_online_retry_stretched_is_never_costlier(source_dir):
    planner = mpmplan.OnlinePlanner(str(source_dir / "examples" / "models" / "online_default.json"))
    cheaper = 0
    for a, b in RETRY_PAIRS:
        # The retry on its own (the re-timing, tested below, recovers part of what it does).
        single = mpmplan.online(planner, a, b, retry_stretched=False, retime=False)
        retry = mpmplan.online(planner, a, b, retime=False)
        assert single.status == retry.status == "converged"
        assert single.online.time_scale > 1.25
        np.testing.assert_allclose(retry.knots[-1].q, b, atol=1e-12)
        assert retry.duration == pytest.approx(retry.online.time_scale * retry.online.predicted_duration, rel=1e-12)
        assert retry.online.predicted_duration == single.online.predicted_duration
        assert retry.objective.total <= single.objective.total
        cheaper += retry.objective.total < 0.95 * single.objective.total
    assert cheaper >= 1


def test_online_retime_gives_unequal_intervals_and_a_shorter_answer(source_dir):
    planner = mpmplan.OnlinePlanner(str(source_dir / "examples" / "models" / "online_default.json"))
    shorter = 0
    thesis_pair = ([0, 0, 1.3, 0.8, 1.4], [1, 0.8, 1.1, 1.2, 1.1])  # re-timed from a 12 % stretch
    for a, b in RETRY_PAIRS + [thesis_pair]:
        equal = mpmplan.online(planner, a, b, retime=False)
        r = mpmplan.online(planner, a, b)
        assert equal.status == r.status == "converged"
        assert not equal.online.retimed and r.online.retimed
        np.testing.assert_allclose(r.knots[-1].q, b, atol=1e-12)
        h = np.array([k.h for k in r.knots[:-1]])
        assert h.max() > 1.01 * h.min()
        assert h.sum() == pytest.approx(r.duration, rel=1e-12)
        assert r.duration == pytest.approx(r.online.time_scale * r.online.predicted_duration, rel=1e-12)
        assert r.online.predicted_duration <= r.duration
        assert r.online.uniform_time_scale > r.online.time_scale
        # The same path re-timed is shorter; a torque-bound pair may instead keep a cheaper blend
        # towards the cycloid path (docs/online.md), which can last longer.
        if r.online.residual_scale == equal.online.residual_scale:
            assert r.duration < equal.duration
            shorter += 1
    assert shorter >= 2


def test_evaluate_matches_the_cli_and_its_rows(source_dir, cli_json, tmp_path):
    model_file = source_dir / "examples" / "models" / "online_default.json"
    path = tmp_path / "unseen.jsonl"
    mpmplan.dataset(3, seed=13, threads=2).write(path)
    report = mpmplan.evaluate(str(model_file), path)
    rows = report["rows"]
    converged = report["records"] - report["records_not_converged_offline"]
    assert report["pairs"] == len(rows) == converged >= 1
    ratios = [r["cost_ratio"] for r in rows]
    assert report["cost_ratio_mean"] == pytest.approx(sum(ratios) / len(ratios), rel=1e-12)
    assert report["not_converged"] == sum(r["status"] != "converged" for r in rows)
    # Each row is the answer mpmplan.online gives for that record's pair.
    records = {json.loads(line)["index"]: json.loads(line) for line in path.read_text().splitlines()[1:]}
    planner = mpmplan.OnlinePlanner(str(model_file))
    for r in rows:
        rec = records[r["index"]]
        answer = mpmplan.online(planner, rec["start"], rec["goal"])
        assert answer.status == r["status"]
        assert answer.online.retimed == r["retimed"]
        assert answer.online.time_scale == pytest.approx(r["time_scale"], rel=1e-12)
    # The same numbers as `mpm evaluate` on the same file (all but the measured latencies).
    cli = cli_json("evaluate", "--model", model_file, "--data", path)
    for key, value in cli.items():
        if key.startswith("latency") or key == "model":
            continue
        assert report[key] == pytest.approx(value, rel=1e-12), key
    with pytest.raises(mpmplan.InputError, match="missing.jsonl"):
        mpmplan.evaluate(planner, [path, tmp_path / "missing.jsonl"])
    with pytest.raises(mpmplan.InputError, match="dense"):
        mpmplan.evaluate(planner, path, dense=-1)
