"""mpmplan: kinematics, dynamics and trajectory planning of a mobile parallel manipulator.

A Delta-like 3-RRPaR robot on a two-wheeled differential-drive base. Joint order everywhere:
q = [thL, thR, th1, th2, th3] (radians); base = [x_m, y_m, phi_m]; SI units. Every function is
a thin binding of the C++ library, the same code and checks as the ``mpm`` command line:

    import mpmplan
    model = mpmplan.default_model()
    k = mpmplan.fk(model, [0, 0, 1.15, 1.15, 1.15])      # k.pose, k.jacobian, k.singularity
    result = mpmplan.plan("examples/tasks/thesis_min_time.yaml", N=20)
    result.status, result.duration, result.knots.q        # the fields of `mpm plan --json`

Results are Records (attributes = the JSON fields of SPEC §7; ``to_dict()``/``to_json()`` equal
the CLI's output); array arguments of shape (n, k) give batch results. Bad input raises
InputError (a ValueError) with the CLI's message. Reference: docs/python.md.
"""
import math
import os

from . import _core
from ._core import (
    CycloidProfile,
    Friction,
    Geometry,
    Inertia,
    InputError,
    Limits,
    Model,
    Task,
    cycloid,
    default_model,
    default_model_yaml,
    dynamics,
    energy,
    fk,
    forward_dynamics,
    forward_dynamics_derivatives,
    ik,
    inverse_dynamics,
    inverse_dynamics_derivatives,
    jacobian_derivatives,
    joint_names,
    load_model,
    load_task,
    mass_matrix,
    model_from_yaml,
    profile,
    sample_plan,
    simulate,
    solver_names,
    task_from_yaml,
    thesis_case,
)
from ._records import Record, RecordList
from .online import OnlinePlanner, evaluate, online  # docs/online.md
from .dataset import Dataset, dataset, read_dataset  # docs/dataset.md

__version__ = "0.1.0"

__all__ = [
    "CycloidProfile", "Friction", "Geometry", "Inertia", "InputError", "Limits", "Model", "Record",
    "RecordList", "Task", "cycloid", "default_model", "default_model_yaml", "dynamics", "energy", "fk",
    "forward_dynamics", "forward_dynamics_derivatives", "ik", "inverse_dynamics",
    "inverse_dynamics_derivatives", "jacobian_derivatives", "joint_names", "load_model", "load_result",
    "load_task", "mass_matrix", "model_from_yaml", "pareto", "plan", "profile", "sample_plan", "simulate",
    "solver_names", "task_from_dict", "task_from_yaml", "thesis_case", "as_task",
    "Dataset", "dataset", "read_dataset", "OnlinePlanner", "online", "evaluate",
]


def _yaml_flow(value, where):
    """`value` as YAML flow text (JSON-like, with YAML's .nan/.inf so they reach the loader)."""
    if isinstance(value, dict):
        items = []
        for k, v in value.items():
            if not isinstance(k, str):
                raise InputError(f"{where}: keys must be strings, got {k!r}")
            items.append(_yaml_flow(k, where) + ": " + _yaml_flow(v, f"{where}.{k}"))
        return "{" + ", ".join(items) + "}"
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):  # NumPy arrays and scalars
        return _yaml_flow(value.tolist(), where)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_yaml_flow(v, where) for v in value) + "]"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    raise InputError(f"{where}: cannot write a {type(value).__name__} into a task")


def task_from_dict(task, source="<dict>"):
    """A Task from a dict with the keys of a task file (docs/task-file.md).

    The dict goes through the same YAML loader as a file, so unknown keys, missing keys, wrong
    types and NaN are reported exactly as for a file, naming `source` and the key. NumPy arrays
    are accepted as lists. Example: ``task_from_dict({"start": {"q": [0, 0, 1.3, 0.8, 1.4]},
    "goal": {"q": [1, 0.8, 1.1, 1.2, 1.1]}, "N": 10})``.
    """
    if not isinstance(task, dict):
        raise InputError(f"{source}: expected a dict of task-file keys, got {type(task).__name__}")
    try:
        text = _yaml_flow(task, source)
    except RecursionError:
        raise InputError(f"{source}: nested too deeply (does it contain itself?)") from None
    return task_from_yaml(text, source)


def as_task(task):
    """A Task from a Task (returned as is), a task-file path (str or os.PathLike), a dict of
    task-file keys (task_from_dict), or None (None: the thesis's case 3, as `mpm plan`)."""
    if task is None or isinstance(task, Task):
        return task
    if isinstance(task, dict):
        return task_from_dict(task)
    if isinstance(task, (str, os.PathLike)):
        if not os.fspath(task):
            raise InputError("task: expected a file name, got an empty string")
        return load_task(task)
    raise TypeError(f"task must be a Task, a path, a dict or None, not {type(task).__name__}")


def plan(task=None, *, robot=None, solver=None, N=None, time_limit=None, verbose=False):
    """Plans a task: `mpm plan [TASK] [--robot R] [--solver S] [--N N] [--time-limit S] --json`.

    task: a task-file path, a dict of task-file keys, a Task, or None (the thesis's case 3).
    robot: a Model or a robot-file path; it overrides the task's `robot:` (default: embedded).
    solver, N, time_limit (seconds): override the task's. verbose: the solver's log on stderr.

    Returns the result Record of SPEC §7: status, duration, objective.{total, time, energy,
    kinetic, singularity}, max_violation, iterations.{outer, inner}, solve_time_ms, knots
    (knots[k].q, or knots.q of shape (N+1, 5); also t, h, qd, qdd, tau, base, pose), and message,
    solver, discretisation, worst_violation, max_violation_knots, duration_at_max, binding,
    history. A solve that does not converge is a status, not an exception (the CLI's exit 1);
    bad input raises InputError.
    """
    return _core._plan(as_task(task), robot, solver, N, time_limit, verbose)


def pareto(task=None, points=None, *, robot=None, solver=None, N=None, time_limit=None):
    """The time-energy Pareto front: `mpm pareto [TASK] --points K --json` in Python.

    Arguments as plan(); points = K >= 2 (from alpha = 1, minimum time, to 0, minimum energy).
    Returns a Record with points (a RecordList: weight_time, weight_energy, duration, energy,
    status, max_violation), min_time (T*), min_energy (E*), and, besides the CLI's fields,
    plans: the K plan results (Records like plan()'s; not part of to_dict()).
    """
    if points is None:
        raise InputError("points: the number of points K >= 2 is required")
    rec, plans = _core._pareto(as_task(task), points, robot, solver, N, time_limit)
    return _ParetoRecord(rec, plans)


class _ParetoRecord(Record):
    """The front's Record (the CLI's fields) plus `plans`, the plan result of each point."""

    __slots__ = ("plans",)

    def __init__(self, rec, plans):
        Record.__init__(self, rec.to_dict(), _json=rec.to_dict(), _text=rec.to_json())
        object.__setattr__(self, "plans", list(plans))

    def __getattr__(self, name):
        return Record.__getattr__(self, name)


def load_result(path):
    """Reads a plan result file (`mpm plan --out DIR`'s trajectory.json, or a saved to_json()).

    The object is checked with the library's reader (the SPEC §7 fields required; InputError
    naming the file and the field otherwise) and returned as the Record plan() would give.
    """
    return _core._load_result(path)
