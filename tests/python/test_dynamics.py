"""Dynamics through the Python API: batch forms against `mpm dynamics`, the derivatives by
finite differences, forward/inverse consistency, and the model's fields reaching the C++."""
import copy

import numpy as np
import pytest

import mpmplan
from conftest import cli_numbers, random_configurations

N_CLI = 10


@pytest.fixture()
def states(model, rng):
    q = random_configurations(model, rng, N_CLI)
    qd = rng.uniform(-1, 1, (N_CLI, 5))
    qdd = rng.uniform(-3, 3, (N_CLI, 5))
    return q, qd, qdd


def test_batch_dynamics_equals_the_cli_on_random_states(model, states, cli_json):
    q, qd, qdd = states
    d = mpmplan.dynamics(model, q, qd, qdd)
    assert d.tau.shape == (N_CLI, 5) and d.mass_matrix.shape == (N_CLI, 5, 5)
    for i in range(N_CLI):
        j = cli_json("dynamics", "--joints", *cli_numbers(q[i]), "--qd", *cli_numbers(qd[i]),
                     "--qdd", *cli_numbers(qdd[i]))
        for name in ("tau", "mass_matrix", "gravity", "coriolis", "friction"):
            np.testing.assert_allclose(getattr(d, name)[i], j[name], rtol=1e-12, atol=1e-13, err_msg=name)
        for name in ("energy", "kinetic_energy", "potential_energy"):
            assert getattr(d, name)[i] == pytest.approx(j[name], rel=1e-12, abs=1e-13), name
    # the plain functions give the same numbers
    np.testing.assert_array_equal(mpmplan.inverse_dynamics(model, q, qd, qdd), d.tau)
    np.testing.assert_array_equal(mpmplan.mass_matrix(model, q), d.mass_matrix)


def test_single_dynamics_is_the_cli_json(model, states, cli):
    q, qd, qdd = states
    rc, out, err = cli("dynamics", "--joints", *cli_numbers(q[0]), "--qd", *cli_numbers(qd[0]),
                       "--qdd", *cli_numbers(qdd[0]), "--json")
    assert rc == 0, err
    assert mpmplan.dynamics(model, q[0], qd[0], qdd[0]).to_json() == out


def test_forward_dynamics_inverts_inverse_dynamics(model, rng):
    q = random_configurations(model, rng, 100)
    qd = rng.uniform(-2, 2, (100, 5))
    qdd = rng.uniform(-5, 5, (100, 5))
    tau = mpmplan.inverse_dynamics(model, q, qd, qdd)
    np.testing.assert_allclose(mpmplan.forward_dynamics(model, q, qd, tau), qdd, atol=1e-9)


def test_mass_matrix_and_kinetic_energy(model, rng):
    q = random_configurations(model, rng, 50)
    qd = rng.uniform(-2, 2, (50, 5))
    M = mpmplan.mass_matrix(model, q)
    np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), atol=1e-14)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    e = mpmplan.energy(model, q, qd)
    np.testing.assert_allclose(e.kinetic, 0.5 * np.einsum("ni,nij,nj->n", qd, M, qd), rtol=1e-12)
    np.testing.assert_allclose(e.total, e.kinetic + e.potential, rtol=1e-14)
    # gravity is the gradient of the potential energy (wheel angles: no effect)
    eps = 1e-6
    qi = q[0]
    g = mpmplan.dynamics(model, qi).gravity
    for j in range(5):
        dq = np.zeros(5)
        dq[j] = eps
        fd = (mpmplan.energy(model, qi + dq).potential - mpmplan.energy(model, qi - dq).potential) / (2 * eps)
        assert g[j] == pytest.approx(fd, abs=1e-6), j


def central_difference(f, x, eps):
    cols = []
    for j in range(len(x)):
        dx = np.zeros(len(x))
        dx[j] = eps
        cols.append((f(x + dx) - f(x - dx)) / (2 * eps))
    return np.column_stack(cols)


def test_inverse_dynamics_derivatives_by_finite_differences(model):
    q = np.array([0.3, -0.4, 1.25, 1.05, 1.4])
    qd = np.array([0.8, -0.5, 0.6, -0.9, 0.4])
    qdd = np.array([1.0, 2.0, -1.5, 0.5, 2.5])
    d = mpmplan.inverse_dynamics_derivatives(model, q, qd, qdd)
    np.testing.assert_array_equal(d.tau, mpmplan.inverse_dynamics(model, q, qd, qdd))
    eps = 1e-6
    fd_q = central_difference(lambda x: mpmplan.inverse_dynamics(model, x, qd, qdd), q, eps)
    fd_qd = central_difference(lambda x: mpmplan.inverse_dynamics(model, q, x, qdd), qd, eps)
    np.testing.assert_allclose(d.dtau_dq, fd_q, atol=1e-6)
    np.testing.assert_allclose(d.dtau_dqd, fd_qd, atol=1e-6)
    np.testing.assert_allclose(d.dtau_dqdd, mpmplan.mass_matrix(model, q), atol=1e-13)
    np.testing.assert_array_equal(d.dtau_ds[:, 3:], d.dtau_dq)
    assert np.all(d.dtau_ds[:, :3] == 0)  # the base pose does not enter the dynamics
    assert np.all(d.dtau_dq[:, :2] == 0)  # nor do the wheel angles
    # the batch form row by row
    b = mpmplan.inverse_dynamics_derivatives(model, np.vstack([q, q]), qd, np.vstack([qdd, 0 * qdd]))
    np.testing.assert_array_equal(b.dtau_dq[0], d.dtau_dq)


def test_forward_dynamics_derivatives_by_finite_differences(model):
    q = np.array([-0.2, 0.6, 1.1, 1.3, 0.95])
    qd = np.array([-0.4, 0.9, 0.2, 0.7, -0.6])
    tau = np.array([0.3, -0.2, 1.5, -0.8, 2.0])
    d = mpmplan.forward_dynamics_derivatives(model, q, qd, tau)
    np.testing.assert_array_equal(d.qdd, mpmplan.forward_dynamics(model, q, qd, tau))
    eps = 1e-6
    fd_q = central_difference(lambda x: mpmplan.forward_dynamics(model, x, qd, tau), q, eps)
    fd_qd = central_difference(lambda x: mpmplan.forward_dynamics(model, q, x, tau), qd, eps)
    fd_tau = central_difference(lambda x: mpmplan.forward_dynamics(model, q, qd, x), tau, eps)
    scale = np.abs(d.qdd).max()
    np.testing.assert_allclose(d.dqdd_dq, fd_q, atol=1e-6 * scale)
    np.testing.assert_allclose(d.dqdd_dqd, fd_qd, atol=1e-6 * scale)
    np.testing.assert_allclose(d.dqdd_dtau, fd_tau, atol=1e-6)
    np.testing.assert_allclose(d.dqdd_dtau @ mpmplan.mass_matrix(model, q), np.eye(5), atol=1e-10)


def test_edited_model_fields_reach_the_dynamics(model):
    q = np.array([0, 0, 1.2, 1.1, 1.3])
    qd = np.array([0.5, -0.3, 0.2, 0.1, -0.4])
    m = copy.deepcopy(model)
    m.friction.viscous[:] = [0.1, 0.2, 0.3, 0.4, 0.5]
    m.validate()
    extra = mpmplan.inverse_dynamics(m, q, qd) - mpmplan.inverse_dynamics(model, q, qd)
    np.testing.assert_allclose(extra, m.friction.viscous * qd, atol=1e-12)
    assert np.all(model.friction.viscous == 0)  # the copy is independent
    heavy = mpmplan.Model(model)
    heavy.inertia.m_p = 2 * model.inertia.m_p
    assert mpmplan.dynamics(heavy, q).gravity[2] != pytest.approx(mpmplan.dynamics(model, q).gravity[2])
    thesis = mpmplan.Model(model)
    thesis.dynamics = "thesis"
    d = mpmplan.dynamics(thesis, q, qd)
    assert d.model == "thesis" and np.isnan(d.energy) and d.to_dict()["energy"] is None
    with pytest.raises(mpmplan.InputError, match="dynamics: expected coupled"):
        thesis.dynamics = "rigid"
