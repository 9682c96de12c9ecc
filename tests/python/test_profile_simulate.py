"""The cycloidal profile and the closed-loop simulator through Python, against the CLI."""
import numpy as np
import pytest

import mpmplan

Q_FROM = [0, 0, 1.3, 0.8, 1.4]
Q_TO = [1, 0.8, 1.1, 1.2, 1.1]


def test_profile_is_the_clis(model, cli):
    rc, out, err = cli("profile", "--from", *map(str, Q_FROM), "--to", *map(str, Q_TO), "--samples", "21", "--json")
    assert rc == 0, err
    p = mpmplan.profile(model, Q_FROM, Q_TO, samples=21)
    assert p.to_json() == out
    assert len(p.samples) == 21 and p.samples.q.shape == (21, 5)


def test_cycloid_meets_its_limits_and_ends(model):
    c = mpmplan.cycloid(model, Q_FROM, Q_TO)
    assert c.duration == pytest.approx(np.max(c.per_joint), rel=1e-15)
    t = np.linspace(0, c.duration, 2001)
    s = c.state(t)
    assert s.q.shape == (2001, 5)
    np.testing.assert_allclose(s.q[0], Q_FROM, atol=1e-15)
    np.testing.assert_allclose(s.q[-1], Q_TO, atol=1e-12)
    np.testing.assert_allclose(s.qd[[0, -1]], 0, atol=1e-12)
    L = model.limits
    assert np.all(np.abs(s.qd) <= L.qd_max * (1 + 1e-12))
    assert np.all(np.abs(s.qdd) <= L.qdd_max * (1 + 1e-12))
    assert np.all(np.abs(s.qddd) <= L.qddd_max * (1 + 1e-12))
    j = mpmplan.joint_names.index(c.binding_joint)
    limit = {"velocity": (s.qd, L.qd_max), "acceleration": (s.qdd, L.qdd_max), "jerk": (s.qddd, L.qddd_max)}
    values, bound = limit[c.binding_limit]
    assert np.abs(values[:, j]).max() == pytest.approx(bound[j], rel=1e-5)  # met on the grid
    # rates are the derivatives of the positions
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(s.q, dt, axis=0)[1:-1], s.qd[1:-1], atol=1e-5)
    one = c.state(0.5 * c.duration)
    assert one.q.shape == (5,)


def test_simulate_is_the_clis(model, cli):
    rc, out, err = cli("simulate", "--scenario", "parabola", "--duration", "0.5", "--sample-every", "50", "--json")
    assert rc == 0, err
    r = mpmplan.simulate(model, "parabola", duration=0.5, sample_every=50)
    assert r.to_json() == out
    assert len(r.samples) == 11 and r.samples.pose.shape == (11, 4)


def test_simulate_tracks_the_reference(model):
    r = mpmplan.simulate(model, "line", duration=1.0, sample_every=100, initial_error=[0.02, 0, 0])
    s = r.samples
    assert s.t[0] == 0 and np.all(np.diff(s.t) > 0)
    assert s.position_error[0] == pytest.approx(0.02, rel=1e-9)  # the offset asked for
    # the controller pulls P onto the reference: the error shrinks
    assert r.final_position_error < 0.5 * s.position_error[0]
    assert r.max_position_error >= s.position_error.max()  # over every step, not only the samples
    np.testing.assert_allclose(np.linalg.norm(s.pose_desired[:, :3] - s.pose[:, :3], axis=1),
                               s.position_error, atol=1e-12)
    with pytest.raises(mpmplan.InputError, match="^scenario: expected line, parabola or hold, got 'circle'$"):
        mpmplan.simulate(model, "circle")
