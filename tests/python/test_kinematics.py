"""Kinematics through the Python API: the NumPy batch forms against the C++ CLI on random
configurations, FK∘IK round trips, and finite-difference checks of the Jacobians."""
import numpy as np
import pytest

import mpmplan
from conftest import cli_numbers, random_configurations

N_CLI = 12  # configurations compared with the CLI (one process each per subcommand)


@pytest.fixture()
def configs(model, rng):
    q = random_configurations(model, rng, N_CLI)
    base = np.column_stack([rng.uniform(-2, 2, N_CLI), rng.uniform(-2, 2, N_CLI), rng.uniform(-np.pi, np.pi, N_CLI)])
    return q, base


def test_batch_fk_equals_the_cli_on_random_configurations(model, configs, cli_json):
    q, base = configs
    k = mpmplan.fk(model, q, base)
    assert k.pose.shape == (N_CLI, 4) and k.jacobian.shape == (N_CLI, 4, 5)
    assert k.jacobian_parallel.shape == (N_CLI, 3, 3) and k.singularity.shape == (N_CLI,)
    for i in range(N_CLI):
        j = cli_json("fk", "--joints", *cli_numbers(q[i]), "--base", *cli_numbers(base[i]))
        np.testing.assert_allclose(k.platform[i], j["platform"], rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(k.pose[i], j["pose"], rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(k.jacobian[i], j["jacobian"], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(k.jacobian_parallel[i], j["jacobian_parallel"], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(k.null_space[i], j["null_space"], rtol=1e-12, atol=1e-14)
        for name in ("det_a", "det_b", "condition_number", "manipulability"):
            assert getattr(k, name)[i] == pytest.approx(j[name], rel=1e-12, abs=1e-15), name
        assert k.singularity[i] == j["singularity"]


def test_single_fk_is_the_cli_json(model, configs, cli):
    q, base = configs
    k = mpmplan.fk(model, q[0], base[0])
    rc, out, err = cli("fk", "--joints", *cli_numbers(q[0]), "--base", *cli_numbers(base[0]), "--json")
    assert rc == 0, err
    assert k.to_json() == out  # the same writer, byte for byte
    assert k.pose.shape == (4,) and k.jacobian.shape == (4, 5)


def test_batch_rows_equal_single_calls_and_broadcast_the_base(model, configs):
    q, base = configs
    k = mpmplan.fk(model, q, base[0])  # one base for every row
    for i in (0, 5, N_CLI - 1):
        s = mpmplan.fk(model, q[i], base[0])
        np.testing.assert_array_equal(k.pose[i], s.pose)
        np.testing.assert_array_equal(k.jacobian[i], s.jacobian)


def test_batch_ik_equals_the_cli(model, configs, cli_json):
    q, base = configs
    k = mpmplan.fk(model, q, base)
    # frame-B platform positions, plus two points out of reach
    pts = np.vstack([k.platform, [[0, 0, -0.5], [0.3, 0.3, 0.1]]])
    r = mpmplan.ik(model, pts)
    assert r.reachable.shape == (len(pts),) and r.delta.shape == (len(pts), 3)
    for i, p in enumerate(pts):
        j = cli_json("ik", "--platform", *cli_numbers(p))
        assert bool(r.reachable[i]) == j["reachable"]
        if j["reachable"]:
            np.testing.assert_allclose(r.delta[i], j["delta"], rtol=1e-13, atol=1e-15)
            assert list(r.branch[i]) == j["branch"]
        else:
            assert np.isnan(r.delta[i]).all()
            assert r.reason[i] == j["reason"]
    assert not r.reachable[-1] and not r.reachable[-2]
    # world points with their base poses
    w = mpmplan.ik(model, pose=k.pose[:, :3], base=base)
    for i in range(0, N_CLI, 4):
        j = cli_json("ik", "--pose", *cli_numbers(k.pose[i, :3]), "--base", *cli_numbers(base[i]))
        np.testing.assert_allclose(w.delta[i], j["delta"], rtol=1e-13, atol=1e-15)


def test_fk_of_ik_round_trip(model, rng):
    q = random_configurations(model, rng, 200)
    base = np.column_stack([rng.uniform(-3, 3, 200), rng.uniform(-3, 3, 200), rng.uniform(-np.pi, np.pi, 200)])
    k = mpmplan.fk(model, q, base)
    # world point -> Delta angles -> world point
    r = mpmplan.ik(model, pose=k.pose[:, :3], base=base, check=True)
    q2 = q.copy()
    q2[:, 2:] = r.delta
    k2 = mpmplan.fk(model, q2, base)
    np.testing.assert_allclose(k2.pose, k.pose, atol=1e-10)
    # on the working branch the angles come back too
    working = (r.branch == "working").all(axis=1)
    assert working.sum() > 100
    np.testing.assert_allclose(r.delta[working], q[working, 2:], atol=1e-8)


def test_jacobian_columns_are_derivatives_of_the_pose(model, rng):
    q = random_configurations(model, rng, 5)
    q[:, 2:] = np.clip(q[:, 2:], 0.75, 1.55)  # keep the difference points inside the limits
    eps = 1e-6
    for qi in q:
        try:
            k = mpmplan.fk(model, qi, [0.3, -0.2, 0.7])
        except mpmplan.InputError:
            continue
        for col in (2, 3, 4):  # the Delta angles move P at a fixed base pose
            dq = np.zeros(5)
            dq[col] = eps
            plus = mpmplan.fk(model, qi + dq, [0.3, -0.2, 0.7]).pose
            minus = mpmplan.fk(model, qi - dq, [0.3, -0.2, 0.7]).pose
            np.testing.assert_allclose((plus - minus) / (2 * eps), k.jacobian[:, col], atol=1e-7)


def test_jacobian_derivatives_by_finite_differences(model):
    q = np.array([0.4, -0.3, 1.2, 1.0, 1.35])
    base = np.array([0.1, 0.2, 0.6])
    d = mpmplan.jacobian_derivatives(model, q, base=base)
    assert d.dJ.shape == (3, 4, 5) and d.dJp.shape == (3, 3, 3)
    eps = 1e-6
    for k in range(3):
        dq = np.zeros(5)
        dq[2 + k] = eps
        fd = (mpmplan.fk(model, q + dq, base).jacobian - mpmplan.fk(model, q - dq, base).jacobian) / (2 * eps)
        np.testing.assert_allclose(d.dJ[k], fd, atol=1e-6)
        fdp = (mpmplan.fk(model, q + dq, base).jacobian_parallel
               - mpmplan.fk(model, q - dq, base).jacobian_parallel) / (2 * eps)
        np.testing.assert_allclose(d.dJp[k], fdp, atol=1e-6)
    dphi = np.array([0, 0, eps])
    fd = (mpmplan.fk(model, q, base + dphi).jacobian - mpmplan.fk(model, q, base - dphi).jacobian) / (2 * eps)
    np.testing.assert_allclose(d.dJ_dphi, fd, atol=1e-6)
    # dJ/dt along a motion with equal wheel rates (no turning): the Delta part alone
    qd = np.array([0.7, 0.7, 0.3, -0.2, 0.5])
    jd = mpmplan.jacobian_derivatives(model, q, qd, base).jacobian_dot
    dt = 1e-6
    fd = (mpmplan.fk(model, q + qd * dt, base).jacobian - mpmplan.fk(model, q - qd * dt, base).jacobian) / (2 * dt)
    np.testing.assert_allclose(jd, fd, atol=1e-6)


def test_parallel_singularity_at_the_edge_of_assembly(model):
    # th1 = th3 = 1.0: increasing th2 the sphere centres spread until the spheres stop meeting;
    # there det A -> 0 (the platform lies in the plane of the centres): type1, J ill-conditioned.
    def assembles(th2):
        try:
            mpmplan.fk(model, [0, 0, 1.0, th2, 1.0])
            return True
        except mpmplan.InputError as e:
            assert str(e) == "q: no assembly: outside the workspace"
            return False

    lo, hi = 1.0, 1.6
    assert assembles(lo) and not assembles(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        lo, hi = (mid, hi) if assembles(mid) else (lo, mid)
    edge = mpmplan.fk(model, [0, 0, 1.0, lo, 1.0])
    inside = mpmplan.fk(model, [0, 0, 1.0, lo - 0.05, 1.0])
    assert edge.singularity == "type1"
    assert abs(edge.det_a) / model.geometry.a ** 3 < 1e-6
    assert inside.singularity == "none"
    assert edge.condition_number > 1e3 * inside.condition_number  # huge or inf
    if not np.isfinite(edge.condition_number):
        assert edge.to_dict()["condition_number"] is None  # JSON has no inf: null, as the CLI writes
