"""The AL-ANFIS online planner: `mpm online --model M --from ... --to ... --json` in Python.

    import mpmplan
    planner = mpmplan.OnlinePlanner("examples/models/online_default.json")
    r = mpmplan.online(planner, [0, 0, 1.0, 1.1, 1.2], [1.5, -0.5, 1.3, 0.9, 1.0])
    r.status, r.duration, r.knots.q, r.online.time_scale, r.online.in_domain

See docs/online.md.
"""
import numpy as np

from . import _core
from ._core import OnlinePlanner


def _robot(robot):
    if robot is None:
        return _core.default_model()
    if isinstance(robot, _core.Model):
        return robot
    return _core.load_model(robot)


def _numbers(value, n, name, what):
    """`value` as a list of n floats; InputError naming `name` for anything else (finiteness is
    checked by the binding)."""
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):  # ragged lists
        a = None
    if a is None or a.dtype.kind not in "biuf" or a.shape != (n,):
        shape = "" if a is None or a.dtype.kind not in "biuf" else f", got shape {a.shape}"
        raise _core.InputError(f"{name}: expected {n} {what}{shape}")
    return [float(v) for v in a]


def online(planner, start, goal, *, robot=None, base=(0.0, 0.0, 0.0), dense=4, max_time_scale=20.0,
           retry_stretched=True, retime=True):
    """Plans start -> goal (joints [thL, thR, th1, th2, th3], goal reached at rest) with a trained
    online model: an OnlinePlanner or a model-file path. robot: a Model or robot-file path (default:
    the embedded robot; it must be the one the model was trained for). Returns the Record of
    `mpm online --json`: the plan result of SPEC §7 plus `online` (in_domain, domain_message,
    predicted_duration, time_scale, scaled, scaled_by, uniform_time_scale, retimed, residual_scale,
    predict_us, total_us).
    retry_stretched: realise an answer stretched by more than 5 % once more at a pre-stretched
    duration and keep the cheaper one (default; False is `mpm online --no-retry-stretched`).
    retime: re-time a stretched answer with unequal intervals and keep it when cheaper (default;
    False is `mpm online --no-retime`). Bad input raises InputError."""
    if not isinstance(planner, OnlinePlanner):
        planner = OnlinePlanner(planner)
    joints = "joint angles [thL, thR, th1, th2, th3]"
    return _core._online(planner, _robot(robot), _numbers(start, 5, "start", joints), _numbers(goal, 5, "goal", joints),
                         _numbers(base, 3, "base", "numbers [x, y, phi]"), dense, max_time_scale, retry_stretched,
                         retime)


def evaluate(planner, data, *, robot=None, dense=4, retry_stretched=True, retime=True):
    """`mpm evaluate` in Python: the online model's accuracy on every record of the dataset file(s)
    `data` (a path or a list of paths, made by `mpm dataset` or mpmplan.dataset for the same robot
    and objective weights, ideally with a seed the model was not trained on) whose offline solve
    converged. Returns a dict: the report of `mpm evaluate --json` (joint_rmse_*, cost_ratio_*,
    cost_ratio_mean_converged, within_5_percent, not_converged, latency_us_*, records, ...) plus
    `rows`, one dict per pair (file, index, status, in_domain, scaled, retimed, time_scale,
    joint_rmse, cost_ratio, total_us). Bad input raises InputError naming it."""
    if not isinstance(planner, OnlinePlanner):
        planner = OnlinePlanner(planner)
    files = [data] if isinstance(data, (str, bytes)) or hasattr(data, "__fspath__") else list(data)
    return _core._evaluate(planner, _robot(robot), files, dense, retry_stretched, retime)
