"""Bad inputs through the Python package, one table (issue 9; docs/python.md, "Bad input"; the
CLI's table is tests/test_bad_input.cpp).

Each row is one call of a public entry point of mpmplan with one bad input, and what must happen:

- the exception: `InputError` for bad input, which is a `ValueError` (checked for every row), with
  a one-line message naming the input and the reason (the row's substrings, the input's name
  first); `TypeError` only for an argument of the wrong kind of object (a model that is no Model,
  a task that is no Task, path, dict or None); never anything else (a RuntimeError from pybind11's
  conversions or a leaked std::exception, a bare ValueError or OSError from Python, ...);
- or, where the docs call the answer a result (a task infeasible before any solve, a singular
  start for the online planner), the Record's status and message;
- no crash and no hang: every row runs in a forked child process, so a segfault or an abort fails
  that row instead of killing pytest;
- nothing left behind or changed: the row's folder (its input files and any output target) is
  snapshotted before and after the call, every path with its kind and bytes.
"""
import json
import math
import os
import pickle
import select
import signal
import stat

import numpy as np
import pytest

import mpmplan
from mpmplan import plot as mplot  # imported here, not in every child (Matplotlib is slow to import)
from mpmplan import report as mreport

from conftest import SOURCE_DIR

ONLINE_MODEL = str(SOURCE_DIR / "examples" / "models" / "online_default.json")
NEFIK_MODEL = str(SOURCE_DIR / "examples" / "models" / "nefik_default.json")
InputError = mpmplan.InputError
NAN, INF = math.nan, math.inf

# ---- inputs ------------------------------------------------------------------------------------

ROBOT = mpmplan.default_model_yaml()  # examples/robots/thesis.yaml
Q0 = [0, 0, 1.3, 0.8, 1.4]
Q1 = [1, 0.8, 1.1, 1.2, 1.1]
TASK = "start:\n  q: [0, 0, 1.3, 0.8, 1.4]\ngoal:\n  q: [1, 0.8, 1.1, 1.2, 1.1]\nN: 10\n"
TASK_DICT = {"start": {"q": Q0}, "goal": {"q": Q1}, "N": 10}
# A type1 (parallel) singularity of the thesis robot inside its joint box (docs/cli-errors.md):
# |det A|/a^3 ~ 1e-8; holding it at rest needs ~5e7 N m. Its mirror th1 <-> th3 as the goal: the
# straight joint path leaves the workspace, so no warm start can be rolled out.
SINGULAR = [0, 0, 1.025, 1.6001098631888329, 1.3]
SINGULAR_MIRROR = [0, 0, 1.3, 1.6001098631888329, 1.025]
NO_ASSEMBLY = [0, 0, 1.025, 1.65, 1.3]  # inside the joint limits, but the Delta does not close
WEAK = {"tau_min": [-1, -1, -0.1, -0.1, -0.1], "tau_max": [1, 1, 0.1, 0.1, 0.1]}  # below gravity
BLOB = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\x01\xff\xfe\x85 garbage"
LONG = "x" * 300
FOLDER, FIFO = object(), object()  # kinds of input that are not files


def edit(text, old, new):
    assert old in text, f"mutation target {old!r} not found"
    return text.replace(old, new, 1)


def task(extra=""):
    return TASK + extra


def task_dict(**keys):
    return {**TASK_DICT, **keys}


def edited(**fields):
    """The default model with fields changed: edited(inertia__m_p=-1.0)."""
    m = mpmplan.default_model()
    for path, value in fields.items():
        *parents, last = path.split("__")
        obj = m
        for p in parents:
            obj = getattr(obj, p)
        setattr(obj, last, value)
    return m


def noncontiguous_batch():
    """3 rows of q as a strided (non-contiguous) view, with a NaN at row 1, column 3."""
    base = np.zeros((3, 10))
    base[:, ::2] = [1, 0.5, 1.15, 1.15, 1.15]
    base[1, 6] = NAN
    view = base[:, ::2]
    assert not view.flags.c_contiguous
    return view


def fortran_batch():
    q = np.asfortranarray(np.tile([0, 0, 1.15, 1.15, 1.15], (4, 1)))
    q[2, 3] = 1.9
    assert not q.flags.c_contiguous
    return q


# ---- the table -----------------------------------------------------------------------------------


class Row:
    """call(ctx) runs the entry point. raises: InputError, TypeError or None (a result, whose
    summary, result(value), must hold the substrings). files: {name: text, bytes, FOLDER, FIFO or a
    function of the fixtures giving one}, made in the row's folder before the call."""

    def __init__(self, id, call, expect, raises=InputError, files=None, result=None):
        self.id, self.call, self.expect, self.raises = id, call, list(expect), raises
        self.files, self.result = files or {}, result


def plan_summary(r):
    assert isinstance(r, mpmplan.Record)
    return f"status={r.status} solver={r.solver} message={r.message} knots={len(r.knots)}"


def pareto_summary(r):
    return " ".join(f"status={p.status} message={p.message}" for p in r.points)


def online_summary(r):
    return f"status={r.status} message={r.message}"


def model_rows():
    R = ROBOT
    rows = []

    def robot(id, text, expect):
        # the same text as a file and as model_from_yaml text named like the file
        rows.append(Row(f"load_model-{id}", lambda c: mpmplan.load_model(c.path("robot.yaml")), ["robot.yaml"] + expect,
                        files={"robot.yaml": text}))
        if isinstance(text, str):
            rows.append(Row(f"model_from_yaml-{id}", lambda c: mpmplan.model_from_yaml(text, "robot.yaml"),
                            ["robot.yaml"] + expect))

    robot("unclosed_bracket", edit(R, "[2, 2, 2, 2, 2]", "[2, 2, 2, 2, 2"), ["malformed YAML"])
    robot("bad_indentation", edit(R, "  b: 0.2", " b: 0.2"), ["malformed YAML"])
    robot("tab_indentation", edit(R, "  a: 0.2", "\ta: 0.2"), ["malformed YAML"])
    robot("binary_blob", BLOB, ["malformed YAML"])
    robot("string_for_number", edit(R, "  a: 0.2", "  a: abc"), ["geometry.a", "expected a number"])
    robot("list_for_number", edit(R, "  a: 0.2", "  a: [1, 2]"), ["geometry.a", "expected a number"])
    robot("map_for_list", edit(R, "q_min:    [-10, -10, 0.65, 0.65, 0.65]", "q_min: {a: 1}"),
          ["limits.q_min", "expected a list of 5 numbers"])
    robot("list_of_wrong_length", edit(R, "[2, 2, 2, 2, 2]", "[2, 2, 2, 2]"), ["limits.qd_max", "expected 5 numbers"])
    robot("nan", edit(R, "  a: 0.2", "  a: .nan"), ["geometry.a", "finite"])
    robot("inf", edit(R, "m_c: 7.5", "m_c: .inf"), ["inertia.m_c", "finite"])
    robot("minus_inf", edit(R, "gravity: 9.81", "gravity: -.inf"), ["gravity", "finite"])
    robot("1e400", edit(R, "  b: 0.2", "  b: 1e400"), ["geometry.b", "1e400"])
    robot("unknown_top_level_key", edit(R, "name: thesis", "name: thesis\ncolour: red"), ["colour", "unknown key"])
    robot("unknown_nested_key", edit(R, "  a: 0.2", "  a: 0.2\n  zz: 1"), ["geometry.zz", "unknown key"])
    robot("missing_key", edit(R, "  h_min: 0.001\n", ""), ["limits.h_min", "missing"])
    robot("missing_section", "name: x\n", ["geometry", "missing required key"])
    robot("duplicate_key", edit(R, "gravity: 9.81", "gravity: 9.81\ngravity: 1"), ["gravity", "duplicate key"])
    robot("h_min_zero", edit(R, "h_min: 0.001", "h_min: 0"), ["limits.h_min", "positive"])
    robot("h_min_negative", edit(R, "h_min: 0.001", "h_min: -0.001"), ["limits.h_min", "positive"])
    robot("h_max_below_h_min", edit(R, "h_max: 0.25", "h_max: 0.0005"), ["limits.h_min", "inverted"])
    robot("negative_mass", edit(R, "m_p: 0.8", "m_p: -0.8"), ["inertia.m_p", "positive"])
    robot("empty", "", ["empty robot file"])
    robot("comments_only", "# nothing here\n", ["empty robot file"])
    robot("two_documents", R + "---\ncolour: red\n", ["2 YAML documents"])
    robot("top_level_list", "- 1\n- 2\n", ["expected a mapping"])
    rows += [
        Row("load_model-directory", lambda c: mpmplan.load_model(c.path("robot.yaml")), ["robot.yaml", "is a directory"],
            files={"robot.yaml": FOLDER}),
        Row("load_model-missing_file", lambda c: mpmplan.load_model(c.path("nofile.yaml")),
            ["nofile.yaml", "cannot open robot file"]),
        Row("load_model-pathlib_missing_file", lambda c: mpmplan.load_model(c.dir / "nofile.yaml"),
            ["nofile.yaml", "cannot open robot file"]),
        Row("load_model-empty_path", lambda c: mpmplan.load_model(""), ["path", "empty string"]),
        Row("load_model-nul_in_path", lambda c: mpmplan.load_model(c.path("robot\0.yaml")), ["path", "NUL"]),
        Row("load_model-name_too_long", lambda c: mpmplan.load_model(c.path(LONG + ".yaml")),
            [LONG + ".yaml", "cannot open robot file"]),
        Row("load_model-None", lambda c: mpmplan.load_model(None), [], raises=TypeError),
        Row("model_from_yaml-default_source", lambda c: mpmplan.model_from_yaml("name: x\n"),
            ["<string>", "geometry", "missing required key"]),
        # An edited Model is checked with the robot-file rules by every call.
        Row("validate-inverted_joint_limits",
            lambda c: edited(limits__q_min=np.array([-10, -10, 1.7, 0.65, 0.65])).validate("mine"),
            ["mine", "limits.q_min[2]", "inverted"]),
        Row("model-dynamics_unknown", lambda c: setattr(mpmplan.default_model(), "dynamics", "fast"),
            ["dynamics", "expected coupled"]),
        Row("fk-model_nan_geometry", lambda c: mpmplan.fk(edited(geometry__a=NAN), Q0), ["model", "geometry.a", "finite"]),
        Row("dynamics-model_negative_mass", lambda c: mpmplan.dynamics(edited(inertia__m_p=-1.0), Q0),
            ["model", "inertia.m_p", "positive"]),
        Row("forward_dynamics-model_gravity_inf", lambda c: mpmplan.forward_dynamics(edited(gravity=INF), Q0),
            ["model", "gravity", "finite"]),
        Row("cycloid-model_qd_max_zero", lambda c: mpmplan.cycloid(edited(limits__qd_max=np.zeros(5)), Q0, Q1),
            ["model", "limits.qd_max[0]", "positive"]),
        Row("simulate-model_negative_mass", lambda c: mpmplan.simulate(edited(inertia__m_p=-1.0), duration=0.01),
            ["model", "inertia.m_p", "positive"]),
        Row("plan-robot_model_negative_mass", lambda c: mpmplan.plan(TASK_DICT, robot=edited(inertia__m_p=-1.0)),
            ["robot", "inertia.m_p", "positive"]),
        Row("plan-robot_model_h_min_zero", lambda c: mpmplan.plan(TASK_DICT, robot=edited(limits__h_min=0.0)),
            ["robot", "limits.h_min", "positive"]),
        Row("fk-model_not_a_model", lambda c: mpmplan.fk("thesis", Q0), [], raises=TypeError),
        Row("Model-copy_of_not_a_model", lambda c: mpmplan.Model("thesis"), [], raises=TypeError),
    ]
    return rows


def task_rows():
    T = TASK
    rows = []

    def file(id, text, expect, via="load_task"):
        call = {"load_task": lambda c: mpmplan.load_task(c.path("task.yaml")),
                "plan": lambda c: mpmplan.plan(c.path("task.yaml"))}[via]
        rows.append(Row(f"{via}-{id}", call, expect, files={"task.yaml": text}))

    file("unclosed_bracket", edit(T, "1.1]", "1.1"), ["task.yaml", "malformed YAML"])
    file("tab_indentation", edit(T, "  q: [0", "\tq: [0"), ["task.yaml", "malformed YAML"])
    file("binary_blob", BLOB, ["task.yaml", "malformed YAML"])
    file("string_for_number", task("weights: {U: abc}\n"), ["task.yaml", "weights.U", "expected a number"])
    file("map_for_list", edit(T, "q: [0, 0, 1.3, 0.8, 1.4]", "q: {a: 1}"), ["task.yaml", "start.q", "expected a list of 5"])
    file("list_for_map", task("weights: [1, 2]\n"), ["task.yaml", "weights", "expected a mapping"])
    file("list_of_wrong_length", edit(T, "[0, 0, 1.3, 0.8, 1.4]", "[0, 0, 1.3, 0.8]"),
         ["task.yaml", "start.q", "expected 5 numbers"])
    file("unknown_top_level_key", task("goal2: 1\n"), ["task.yaml", "goal2", "unknown key"])
    file("unknown_nested_key", task("solver: {nme: x}\n"), ["task.yaml", "solver.nme", "unknown key"])
    file("unknown_limit_key", task("limits: {foo: 1}\n"), ["task.yaml", "limits.foo", "unknown key"])
    file("missing_start", "goal:\n  q: [1, 0.8, 1.1, 1.2, 1.1]\n", ["task.yaml", "start", "missing required key"])
    file("goal_without_q_or_pose", edit(T, "goal:\n  q: [1, 0.8, 1.1, 1.2, 1.1]", "goal: {}"),
         ["task.yaml", "goal", "exactly one of q or pose"])
    file("duplicate_key", task("N: 12\n"), ["task.yaml", "N", "duplicate key"])
    file("nan", edit(T, "1.3, 0.8, 1.4]", ".nan, 0.8, 1.4]"), ["task.yaml", "start.q[2]", "finite"])
    file("inf", edit(T, "1.2, 1.1]", "1.2, .inf]"), ["task.yaml", "goal.q[4]", "finite"])
    file("minus_inf", task("weights: {w_t: -.inf}\n"), ["task.yaml", "weights.w_t", "finite"])
    file("1e400", edit(T, "0.8, 1.4]", "0.8, 1e400]"), ["task.yaml", "start.q[4]", "1e400"])
    file("N_huge", edit(T, "N: 10", "N: 1000000000"), ["task.yaml", "N", "at most 2000"])
    file("N_negative", edit(T, "N: 10", "N: -5"), ["task.yaml", "N", "at least 2"])
    file("N_zero", edit(T, "N: 10", "N: 0"), ["task.yaml", "N", "at least 2"])
    file("N_fraction", edit(T, "N: 10", "N: 2.5"), ["task.yaml", "N", "expected an integer"])
    file("h_min_zero", task("limits: {h_min: 0}\n"), ["task.yaml", "limits.h_min", "positive"])
    file("h_min_negative", task("limits: {h_min: -0.1}\n"), ["task.yaml", "limits.h_min", "positive"])
    file("h_max_zero", task("limits: {h_max: 0}\n"), ["task.yaml", "limits.h_max", "positive"])
    file("h_min_above_h_max", task("limits: {h_min: 0.2, h_max: 0.1}\n"), ["task.yaml", "limits.h_min", "inverted"])
    file("empty", "", ["task.yaml", "empty task file"])
    file("comments_only", "# nothing\n", ["task.yaml", "empty task file"])
    file("top_level_list", "- 1\n- 2\n", ["task.yaml", "expected a mapping"])
    file("two_documents", T + "---\nfoo: 1\n", ["task.yaml", "2 YAML documents"])
    # through plan(path): the loader, then the checks against the robot
    file("h_min_above_robot_h_max", task("limits: {h_min: 0.3}\n"), ["limits.h_min", "after the overrides"], via="plan")
    file("robot_key_missing_file", task("robot: missing.yaml\n"), ["missing.yaml", "cannot open robot file"], via="plan")
    file("goal_pose_outside_workspace", edit(T, "q: [1, 0.8, 1.1, 1.2, 1.1]", "pose: [0, 0, 2, 0]"),
         ["goal.pose", "unreachable"], via="plan")
    file("singular_start_below_manipulability_floor",
         edit(T, "[0, 0, 1.3, 0.8, 1.4]", json.dumps(SINGULAR)) + "manipulability_min: 0.001\n",
         ["manipulability_min", "start.q", "below the floor"], via="plan")
    rows += [
        Row("load_task-directory", lambda c: mpmplan.load_task(c.path("task.yaml")), ["task.yaml", "is a directory"],
            files={"task.yaml": FOLDER}),
        Row("load_task-missing_file", lambda c: mpmplan.load_task(c.path("nofile.yaml")),
            ["nofile.yaml", "cannot open task file"]),
        Row("load_task-empty_path", lambda c: mpmplan.load_task(""), ["path", "empty string"]),
        Row("load_task-nul_in_path", lambda c: mpmplan.load_task("task\0.yaml"), ["path", "NUL"]),
        Row("plan-task_empty_path", lambda c: mpmplan.plan(""), ["task", "empty string"]),
        Row("plan-task_pathlib_missing", lambda c: mpmplan.plan(c.dir / "nofile.yaml"), ["nofile.yaml", "cannot open task file"]),
        Row("task_from_yaml-malformed", lambda c: mpmplan.task_from_yaml("start: {q: [0, 0\n", "inline"),
            ["inline", "malformed YAML"]),
        Row("task_from_yaml-default_source", lambda c: mpmplan.task_from_yaml("N: 10\n"), ["<string>", "start", "missing"]),
        Row("task_from_yaml-None", lambda c: mpmplan.task_from_yaml(None), [], raises=TypeError),
        Row("task_from_dict-unknown_key", lambda c: mpmplan.task_from_dict(task_dict(colour="red")),
            ["<dict>", "colour", "unknown key"]),
        Row("task_from_dict-named_source", lambda c: mpmplan.task_from_dict(task_dict(colour="red"), "mine.yaml"),
            ["mine.yaml", "colour", "unknown key"]),
        Row("task_from_dict-nan", lambda c: mpmplan.task_from_dict(task_dict(goal={"q": [NAN] * 5})),
            ["<dict>", "goal.q[0]", "finite"]),
        Row("task_from_dict-numpy_inf", lambda c: mpmplan.task_from_dict(task_dict(start={"q": np.full(5, INF)})),
            ["<dict>", "start.q[0]", "finite"]),
        Row("task_from_dict-numpy_2d", lambda c: mpmplan.task_from_dict(task_dict(goal={"q": np.zeros((2, 5))})),
            ["<dict>", "goal.q", "expected 5 numbers"]),
        Row("task_from_dict-N_huge", lambda c: mpmplan.task_from_dict(task_dict(N=10**30)), ["<dict>", "N", "at most 2000"]),
        Row("task_from_dict-N_negative", lambda c: mpmplan.task_from_dict(task_dict(N=-5)), ["<dict>", "N", "at least 2"]),
        Row("task_from_dict-N_zero", lambda c: mpmplan.task_from_dict(task_dict(N=0)), ["<dict>", "N", "at least 2"]),
        Row("task_from_dict-N_none", lambda c: mpmplan.task_from_dict(task_dict(N=None)), ["<dict>", "N", "expected an integer"]),
        Row("task_from_dict-h_min_zero", lambda c: mpmplan.task_from_dict(task_dict(limits={"h_min": 0})),
            ["<dict>", "limits.h_min", "positive"]),
        Row("task_from_dict-h_max_negative", lambda c: mpmplan.task_from_dict(task_dict(limits={"h_max": -1})),
            ["<dict>", "limits.h_max", "positive"]),
        Row("task_from_dict-h_min_above_h_max",
            lambda c: mpmplan.task_from_dict(task_dict(limits={"h_min": 0.2, "h_max": 0.1})),
            ["<dict>", "limits.h_min", "inverted"]),
        Row("task_from_dict-missing_goal", lambda c: mpmplan.task_from_dict({"start": {"q": Q0}}),
            ["<dict>", "goal", "missing required key"]),
        Row("task_from_dict-empty", lambda c: mpmplan.task_from_dict({}), ["<dict>", "start", "missing required key"]),
        Row("task_from_dict-integer_key", lambda c: mpmplan.task_from_dict({**TASK_DICT, 5: 1}), ["<dict>", "keys must be strings"]),
        Row("task_from_dict-object_value", lambda c: mpmplan.task_from_dict(task_dict(name=object())),
            ["<dict>.name", "cannot write"]),
        Row("task_from_dict-contains_itself", lambda c: (lambda d: (d.__setitem__("self", d), mpmplan.task_from_dict(d)))(
            dict(TASK_DICT)), ["<dict>", "nested too deeply"]),
        Row("task_from_dict-a_list", lambda c: mpmplan.task_from_dict([1, 2]), ["<dict>", "expected a dict"]),
        Row("task_from_dict-yaml_text", lambda c: mpmplan.task_from_dict(TASK), ["<dict>", "expected a dict"]),
        Row("as_task-integer", lambda c: mpmplan.as_task(5), [], raises=TypeError),
        Row("as_task-bytes", lambda c: mpmplan.as_task(b"task.yaml"), [], raises=TypeError),
        Row("as_task-empty_path", lambda c: mpmplan.as_task(""), ["task", "empty string"]),
        Row("as_task-missing_file", lambda c: mpmplan.as_task(c.path("nofile.yaml")), ["nofile.yaml", "cannot open task file"]),
        # goals and starts, checked against the robot when planned (docs/task-file.md)
        Row("plan-goal_outside_joint_limits", lambda c: mpmplan.plan(task_dict(goal={"q": [1, 0.8, 1.1, 1.2, 1.8]})),
            ["goal.q th3", "outside the joint limits"]),
        Row("plan-goal_delta_does_not_assemble", lambda c: mpmplan.plan(task_dict(goal={"q": NO_ASSEMBLY})),
            ["goal.q", "does not assemble"]),
        Row("plan-goal_pose_below_the_floor", lambda c: mpmplan.plan(task_dict(goal={"pose": [0, 0, -1, 0]})),
            ["goal.pose", "unreachable"]),
        Row("plan-start_outside_joint_limits", lambda c: mpmplan.plan(task_dict(start={"q": [0, 0, 1.3, 0.5, 1.4]})),
            ["start.q th2", "outside the joint limits"]),
        Row("plan-start_rate_above_limit", lambda c: mpmplan.plan(task_dict(start={"q": Q0, "qd": [0, 0, 5, 0, 0]})),
            ["start.qd th1", "exceeds qd_max"]),
        Row("plan-via_point_unreachable", lambda c: mpmplan.plan(task_dict(via_points=[{"position": [0, 0, 5]}])),
            ["via_points[0].position", "unreachable"]),
        Row("plan-via_point_knot_out_of_range",
            lambda c: mpmplan.plan(task_dict(via_points=[{"position": [-0.2, 0.01, 0.53], "knot": 10}])),
            ["via_points[0].knot", "1..N-1"]),
        # infeasible before any solve: a result, not an exception (docs/planning.md, "Statuses")
        Row("plan-singular_start_infeasible", lambda c: mpmplan.plan(task_dict(start={"q": SINGULAR})),
            ["status=infeasible", "none (infeasible task)", "start.q", "outside the limits"], raises=None,
            result=plan_summary),
        Row("plan-torque_limits_below_gravity_task", lambda c: mpmplan.plan(task_dict(limits=WEAK)),
            ["status=infeasible", "none (infeasible task)", "start.q", "outside the limits [-0.1, 0.1]"], raises=None,
            result=plan_summary),
        Row("plan-torque_limits_below_gravity_model",
            lambda c: mpmplan.plan(TASK_DICT, robot=edited(limits__tau_min=np.array(WEAK["tau_min"]),
                                                           limits__tau_max=np.array(WEAK["tau_max"]))),
            ["status=infeasible", "start.q", "outside the limits"], raises=None, result=plan_summary),
        Row("plan-torque_limits_below_gravity_robot_file", lambda c: mpmplan.plan(TASK_DICT, robot=c.path("robot.yaml")),
            ["status=infeasible", "start.q", "outside the limits"], raises=None, result=plan_summary,
            files={"robot.yaml": edit(edit(ROBOT, "tau_min:  [-1, -1, -3, -3, -3]", "tau_min:  [-1, -1, -0.1, -0.1, -0.1]"),
                                      "tau_max:  [ 1,  1,  3,  3,  3]", "tau_max:  [1, 1, 0.1, 0.1, 0.1]")}),
    ]
    return rows


def planning_rows():
    P = lambda **kw: (lambda c: mpmplan.plan(TASK_DICT, **kw))  # noqa: E731
    return [
        Row("plan-N_one", P(N=1), ["N", "must lie in [2, 2000]", "got 1"]),
        Row("plan-N_huge", P(N=10**9), ["N", "must lie in [2, 2000]"]),
        Row("plan-N_beyond_int64", P(N=10**30), ["N", "must lie in [2, 2000]"]),
        Row("plan-N_negative", P(N=-5), ["N", "must lie in [2, 2000]", "-5"]),
        Row("plan-N_nan", P(N=NAN), ["N", "expected an integer number of intervals", "nan"]),
        Row("plan-N_fraction", P(N=2.5), ["N", "expected an integer number of intervals"]),
        Row("plan-N_string", P(N="10"), ["N", "expected an integer number of intervals"]),
        Row("plan-N_bool", P(N=True), ["N", "expected an integer number of intervals"]),
        Row("plan-solver_unknown", P(solver="simplex"), ["solver", "unknown solver 'simplex'"]),
        Row("plan-time_limit_zero", P(time_limit=0), ["time_limit", "positive number of seconds", "0"]),
        Row("plan-time_limit_nan", P(time_limit=NAN), ["time_limit", "positive number of seconds", "nan"]),
        Row("plan-time_limit_string", P(time_limit="60"), ["time_limit", "expected a number"]),
        Row("pareto-time_limit_negative", lambda c: mpmplan.pareto(TASK_DICT, 2, time_limit=-1),
            ["time_limit", "positive number of seconds", "-1"]),
        Row("plan-robot_empty_path", P(robot=""), ["robot", "empty string"]),
        Row("plan-robot_is_a_directory", lambda c: mpmplan.plan(TASK_DICT, robot=c.path("robot.yaml")),
            ["robot.yaml", "is a directory"], files={"robot.yaml": FOLDER}),
        Row("plan-robot_binary_blob", lambda c: mpmplan.plan(TASK_DICT, robot=c.path("robot.yaml")),
            ["robot.yaml", "malformed YAML"], files={"robot.yaml": BLOB}),
        Row("plan-robot_not_a_path", P(robot=5), [], raises=TypeError),
        Row("plan-weights_nan", lambda c: mpmplan.plan(task_dict(weights={"U": NAN})), ["<dict>", "weights.U", "finite"]),
        Row("task-N_set_to_one", lambda c: setattr(mpmplan.task_from_dict(TASK_DICT), "N", 1), ["N", "[2, 2000]"]),
        Row("task-N_set_huge", lambda c: setattr(mpmplan.task_from_dict(TASK_DICT), "N", 2**40), ["N", "[2, 2000]"]),
        Row("task-solver_set_unknown", lambda c: setattr(mpmplan.task_from_dict(TASK_DICT), "solver", "x"),
            ["solver", "unknown solver"]),
        Row("thesis_case-case_4", lambda c: mpmplan.thesis_case(4), ["case", "expected 1, 2 or 3", "4"]),
        Row("thesis_case-case_string", lambda c: mpmplan.thesis_case("1"), ["case", "expected 1, 2 or 3"]),
        Row("thesis_case-N_huge", lambda c: mpmplan.thesis_case(1, N=10**9), ["N", "[2, 2000]"]),
        Row("thesis_case-N_negative", lambda c: mpmplan.thesis_case(1, N=-3), ["N", "[2, 2000]"]),
        Row("pareto-points_zero", lambda c: mpmplan.pareto(TASK_DICT, 0), ["points", "[2, 1000]", "0"]),
        Row("pareto-points_one", lambda c: mpmplan.pareto(TASK_DICT, 1), ["points", "[2, 1000]", "1"]),
        Row("pareto-points_1e9", lambda c: mpmplan.pareto(TASK_DICT, 10**9), ["points", "[2, 1000]"]),
        Row("pareto-points_2_40", lambda c: mpmplan.pareto(TASK_DICT, 2**40), ["points", "[2, 1000]"]),
        Row("pareto-points_nan", lambda c: mpmplan.pareto(TASK_DICT, NAN), ["points", "expected an integer number of points"]),
        Row("pareto-points_float", lambda c: mpmplan.pareto(TASK_DICT, 2.0), ["points", "expected an integer number of points"]),
        Row("pareto-points_missing", lambda c: mpmplan.pareto(TASK_DICT), ["points", "required"]),
        Row("pareto-N_huge", lambda c: mpmplan.pareto(TASK_DICT, 2, N=10**9), ["N", "[2, 2000]"]),
        Row("pareto-torque_limits_below_gravity", lambda c: mpmplan.pareto(task_dict(limits=WEAK), 2),
            ["status=infeasible", "start.q", "outside the limits"], raises=None, result=pareto_summary),
        Row("pareto-singular_start_no_trajectory",
            lambda c: mpmplan.pareto(task_dict(start={"q": SINGULAR}, goal={"q": SINGULAR_MIRROR}), 2),
            ["status=infeasible", "minimum-time anchor", "start.q"], raises=None, result=pareto_summary),
    ]


def array_rows():
    M = mpmplan.default_model
    rows = []
    for id, q, expect in [
        ("nan", [0, 0, NAN, 1, 1], ["q[2]", "value must be finite"]),
        ("inf", [INF, 0, 1.3, 0.8, 1.4], ["q[0]", "value must be finite"]),
        ("minus_inf", [0, 0, 1.3, 0.8, -INF], ["q[4]", "value must be finite"]),
        ("None", None, ["q", "expected an array of numbers"]),
        ("string", "abcde", ["q", "expected an array of numbers"]),
        ("list_of_strings", ["a"] * 5, ["q", "expected an array of numbers"]),
        ("strings_of_digits", ["0", "0", "1.3", "0.8", "1.4"], ["q", "expected an array of numbers"]),
        ("complex", np.array(Q0, dtype=complex), ["q", "expected an array of numbers"]),
        ("datetime", np.arange(5).astype("datetime64[s]"), ["q", "expected an array of numbers"]),
        ("object_with_None", [0, 0, None, 1, 1], ["q", "expected an array of numbers"]),
        ("dict", {"q": Q0}, ["q", "expected an array of numbers"]),
        ("ragged", [[0, 0, 1, 1, 1], [0, 0, 1]], ["q", "expected an array of numbers"]),
        ("empty", [], ["q", "expected shape (5,) or (n, 5)", "got (0,)"]),
        ("scalar", 1.0, ["q", "expected shape (5,) or (n, 5)", "got ()"]),
        ("three_numbers", [0, 0, 1.3], ["q", "got (3,)"]),
        ("wrong_width_2d", np.zeros((6, 3)), ["q", "got (6, 3)"]),
        ("3d", np.zeros((2, 2, 5)), ["q", "got (2, 2, 5)"]),
        ("outside_joint_limits", [0, 0, 1.3, 1.9, 1.4], ["q th2", "outside the joint limits"]),
        ("delta_does_not_assemble", NO_ASSEMBLY, ["q", "no assembly"]),
        ("noncontiguous_batch_nan", noncontiguous_batch(), ["q[1][3]", "value must be finite"]),
        ("fortran_batch_outside_limits", fortran_batch(), ["q[2] th2", "outside the joint limits"]),
    ]:
        rows.append(Row(f"fk-q_{id}", lambda c, q=q: mpmplan.fk(M(), q), expect))
    rows += [
        Row("fk-base_nan", lambda c: mpmplan.fk(M(), Q0, base=[NAN, 0, 0]), ["base[0]", "finite"]),
        Row("fk-base_two_numbers", lambda c: mpmplan.fk(M(), Q0, base=[0, 0]), ["base", "got (2,)"]),
        Row("fk-batch_rows_disagree", lambda c: mpmplan.fk(M(), np.tile(Q0, (3, 1)), base=np.zeros((2, 3))),
            ["base", "has 2 rows but q has 3"]),
        Row("ik-no_target", lambda c: mpmplan.ik(M()), ["ik", "give platform"]),
        Row("ik-platform_nan", lambda c: mpmplan.ik(M(), [NAN, 0, 0.3]), ["platform[0]", "finite"]),
        Row("ik-platform_with_base", lambda c: mpmplan.ik(M(), [0, 0, 0.5], base=[0, 0, 0]), ["base", "applies to pose"]),
        Row("ik-pose_two_numbers", lambda c: mpmplan.ik(M(), pose=[0, 0]), ["pose", "got (2,)"]),
        Row("ik-pose_base_inf", lambda c: mpmplan.ik(M(), pose=[0, 0, 0.5], base=[0, 0, INF]), ["base[2]", "finite"]),
        Row("ik-check_unreachable", lambda c: mpmplan.ik(M(), [0, 0, -0.5], check=True), ["platform", "unreachable (limb"]),
        Row("ik-check_unreachable_batch_row",
            lambda c: mpmplan.ik(M(), pose=np.array([[0, 0, 0.55], [5.0, 0, 0.5]]), base=[0, 0, 0], check=True),
            ["pose[1]", "unreachable"]),
        Row("jacobian_derivatives-qd_inf", lambda c: mpmplan.jacobian_derivatives(M(), Q0, qd=[0, 0, INF, 0, 0]), ["qd[2]", "finite"]),
        Row("jacobian_derivatives-q_wrong_width", lambda c: mpmplan.jacobian_derivatives(M(), np.zeros((2, 4))), ["q", "got (2, 4)"]),
        Row("dynamics-qd_nan", lambda c: mpmplan.dynamics(M(), Q0, [0, 0, NAN, 0, 0]), ["qd[2]", "finite"]),
        Row("dynamics-qdd_string", lambda c: mpmplan.dynamics(M(), Q0, None, "fast"), ["qdd", "expected an array of numbers"]),
        Row("dynamics-batch_rows_disagree", lambda c: mpmplan.dynamics(M(), np.tile(Q0, (3, 1)), np.zeros((2, 5))),
            ["qd", "has 2 rows but q has 3"]),
        Row("dynamics-delta_does_not_assemble", lambda c: mpmplan.dynamics(M(), NO_ASSEMBLY), ["q", "cannot be assembled"]),
        Row("inverse_dynamics-q_None", lambda c: mpmplan.inverse_dynamics(M(), None), ["q", "expected an array of numbers"]),
        Row("inverse_dynamics-batch_row_nan", lambda c: mpmplan.inverse_dynamics(M(), np.vstack([np.tile(Q0, (4, 1)), [0, 0, 1.3, NAN, 1.4]])),
            ["q[4][3]", "finite"]),
        Row("inverse_dynamics-batch_row_does_not_assemble",
            lambda c: mpmplan.inverse_dynamics(M(), np.vstack([Q0, NO_ASSEMBLY])), ["q[1]", "cannot be assembled"]),
        Row("forward_dynamics-tau_inf", lambda c: mpmplan.forward_dynamics(M(), Q0, None, [INF] * 5), ["tau[0]", "finite"]),
        Row("forward_dynamics-delta_does_not_assemble", lambda c: mpmplan.forward_dynamics(M(), NO_ASSEMBLY),
            ["q", "cannot be assembled"]),
        Row("mass_matrix-datetime", lambda c: mpmplan.mass_matrix(M(), np.arange(5).astype("datetime64[s]")),
            ["q", "expected an array of numbers"]),
        Row("mass_matrix-batch_row_outside_limits", lambda c: mpmplan.mass_matrix(M(), [Q0, [0, 0, 1.3, 0.8, 1.7]]),
            ["q[1] th3", "outside the joint limits"]),
        Row("energy-thesis_dynamics", lambda c: mpmplan.energy(edited(dynamics="thesis"), Q0), ["model", "no consistent energy"]),
        Row("energy-qd_nan", lambda c: mpmplan.energy(M(), Q0, [NAN] * 5), ["qd[0]", "finite"]),
        Row("inverse_dynamics_derivatives-qdd_nan",
            lambda c: mpmplan.inverse_dynamics_derivatives(M(), Q0, None, [0, NAN, 0, 0, 0]), ["qdd[1]", "finite"]),
        Row("forward_dynamics_derivatives-tau_wrong_shape",
            lambda c: mpmplan.forward_dynamics_derivatives(M(), Q0, None, np.zeros((5, 5, 1))), ["tau", "got (5, 5, 1)"]),
    ]
    return rows


def profile_simulate_rows():
    M = mpmplan.default_model
    S = lambda **kw: (lambda c: mpmplan.simulate(M(), **{"duration": 0.01, **kw}))  # noqa: E731
    return [
        Row("cycloid-q_from_nan", lambda c: mpmplan.cycloid(M(), [NAN] * 5, Q1), ["q_from[0]", "finite"]),
        Row("cycloid-q_from_batch", lambda c: mpmplan.cycloid(M(), np.tile(Q0, (2, 1)), Q1), ["q_from", "expected shape (5,)"]),
        Row("cycloid-q_to_outside_limits", lambda c: mpmplan.cycloid(M(), Q0, [0, 0, 1.3, 0.8, 2.4]),
            ["q_to th3", "outside the joint limits"]),
        Row("cycloid-state_t_nan", lambda c: mpmplan.cycloid(M(), Q0, Q1).state(NAN), ["t", "finite"]),
        Row("cycloid-state_t_inf_in_array", lambda c: mpmplan.cycloid(M(), Q0, Q1).state([0, INF]), ["t[1]", "finite"]),
        Row("cycloid-state_t_2d", lambda c: mpmplan.cycloid(M(), Q0, Q1).state(np.zeros((2, 2))), ["t", "1-D array"]),
        Row("cycloid-state_t_string", lambda c: mpmplan.cycloid(M(), Q0, Q1).state("a"), ["t", "expected a number"]),
        Row("profile-samples_zero", lambda c: mpmplan.profile(M(), Q0, Q1, samples=0), ["samples", "[2, 1000000]"]),
        Row("profile-samples_1e7", lambda c: mpmplan.profile(M(), Q0, Q1, samples=10**7), ["samples", "[2, 1000000]"]),
        Row("profile-samples_2_40", lambda c: mpmplan.profile(M(), Q0, Q1, samples=2**40), ["samples", "[2, 1000000]"]),
        Row("profile-samples_fraction", lambda c: mpmplan.profile(M(), Q0, Q1, samples=2.5), ["samples", "expected an integer"]),
        Row("profile-samples_string", lambda c: mpmplan.profile(M(), Q0, Q1, samples="81"), ["samples", "expected an integer"]),
        Row("profile-q_from_nan", lambda c: mpmplan.profile(M(), [0, NAN, 1.3, 0.8, 1.4], Q1), ["q_from[1]", "finite"]),
        Row("profile-q_to_does_not_assemble", lambda c: mpmplan.profile(M(), Q0, NO_ASSEMBLY), ["q_to", "no assembly"]),
        Row("simulate-dt_tiny", S(dt=1e-12, duration=1), ["dt", "5e7 steps"]),
        Row("simulate-dt_zero", S(dt=0), ["dt", "(0, 0.1]"]),
        Row("simulate-dt_nan", S(dt=NAN), ["dt", "(0, 0.1]"]),
        Row("simulate-duration_negative", S(duration=-1), ["duration", "(0, 3600]"]),
        Row("simulate-duration_nan", S(duration=NAN), ["duration", "(0, 3600]"]),
        Row("simulate-duration_huge", S(duration=1e9), ["duration", "(0, 3600]"]),
        Row("simulate-duration_string", S(duration="1"), ["duration", "expected a number"]),
        Row("simulate-kp_nan", S(kp=NAN), ["kp", "positive and finite"]),
        Row("simulate-kd_inf", S(kd=INF), ["kd", "positive and finite"]),
        Row("simulate-kp_negative", S(kp=-5), ["kp", "positive and finite"]),
        Row("simulate-self_motion_nan", S(self_motion=NAN), ["self_motion", "finite"]),
        Row("simulate-joint_limit_gain_nan", S(joint_limit_gain=NAN), ["joint_limit_gain", "finite"]),
        Row("simulate-sample_every_zero", S(sample_every=0), ["sample_every", "[1, "]),
        Row("simulate-sample_every_fraction", S(sample_every=2.5), ["sample_every", "expected an integer"]),
        Row("simulate-sample_every_2_40", S(sample_every=2**40), ["sample_every", "[1, "]),
        Row("simulate-scenario_unknown", lambda c: mpmplan.simulate(M(), "circle"), ["scenario", "circle"]),
        Row("simulate-scenario_None", lambda c: mpmplan.simulate(M(), None), ["scenario", "expected line, parabola or hold"]),
        Row("simulate-q_home_nan", S(q_home=[NAN] * 5), ["q_home[0]", "finite"]),
        Row("simulate-q_home_outside_limits", S(q_home=[0, 0, 1.3, 0.8, 2.4]), ["q_home th3", "outside the joint limits"]),
        Row("simulate-q_home_does_not_assemble", S(q_home=NO_ASSEMBLY), ["q_home", "no assembly"]),
        Row("simulate-initial_error_nan", S(initial_error=[NAN, 0, 0]), ["initial_error[0]", "finite"]),
        Row("simulate-initial_error_two_numbers", S(initial_error=[0, 0]), ["initial_error", "got (2,)"]),
    ]


def result_rows():
    plan_file = lambda c: c.fx.plan_text  # noqa: E731
    knot = lambda mutate: (lambda c: json.dumps(mutate(json.loads(c.fx.plan_text))))  # noqa: E731

    def q_null(j):
        j["knots"][3]["q"][2] = None
        return j

    def q_string(j):
        j["knots"][3]["q"] = "abc"
        return j

    LR = lambda c: mpmplan.load_result(c.path("result.json"))  # noqa: E731
    SP = lambda **kw: (lambda c: mpmplan.sample_plan(c.fx.plan, **kw))  # noqa: E731
    return [
        Row("load_result-truncated", LR, ["result.json", "malformed JSON"],
            files={"result.json": lambda c: plan_file(c)[:len(plan_file(c)) // 2]}),
        Row("load_result-empty", LR, ["result.json", "malformed JSON"], files={"result.json": ""}),
        Row("load_result-array", LR, ["result.json", "expected a JSON object"], files={"result.json": "[1, 2, 3]"}),
        Row("load_result-binary_blob", LR, ["result.json", "not UTF-8"], files={"result.json": BLOB}),
        Row("load_result-directory", LR, ["result.json", "is a directory"], files={"result.json": FOLDER}),
        # /dev/zero never ends: reading it hung before (only regular files and pipes are read).
        Row("load_result-dev_zero", lambda c: mpmplan.load_result("/dev/zero"), ["/dev/zero", "character device"]),
        Row("plan-task_dev_zero", lambda c: mpmplan.plan("/dev/zero"), ["/dev/zero", "character device"]),
        Row("plan-robot_dev_zero", lambda c: mpmplan.plan(TASK_DICT, robot="/dev/zero"), ["/dev/zero", "character device"]),
        Row("load_model-dev_zero", lambda c: mpmplan.load_model("/dev/zero"), ["/dev/zero", "character device"]),
        Row("load_result-missing", lambda c: mpmplan.load_result(c.path("nofile.json")), ["nofile.json", "cannot open result file"]),
        Row("load_result-knot_q_string", LR, ["result.json", "knots[3].q", "expected an array of 5 numbers"],
            files={"result.json": knot(q_string)}),
        Row("load_result-number_1e400", LR, ["result.json", "1e400"],
            files={"result.json": lambda c: plan_file(c).replace('"duration": ', '"duration": 1e400, "x": ', 1)}),
        Row("load_result-no_knots", LR, ["result.json", "missing"], files={"result.json": '{"status": "converged"}'}),
        Row("load_result-empty_path", lambda c: mpmplan.load_result(""), ["path", "empty string"]),
        Row("load_result-nul_in_path", lambda c: mpmplan.load_result("result\0.json"), ["path", "NUL"]),
        Row("load_result-None", lambda c: mpmplan.load_result(None), [], raises=TypeError),
        Row("sample_plan-rate_zero", SP(rate=0), ["rate", "(0, 1e6] Hz"]),
        Row("sample_plan-rate_negative", SP(rate=-1), ["rate", "(0, 1e6] Hz"]),
        Row("sample_plan-rate_nan", SP(rate=NAN), ["rate", "(0, 1e6] Hz"]),
        Row("sample_plan-rate_huge", SP(rate=1e9), ["rate", "(0, 1e6] Hz"]),
        Row("sample_plan-rate_string", SP(rate="fast"), ["rate", "expected a number"]),
        Row("sample_plan-rate_None", SP(rate=None), ["rate", "expected a number"]),
        Row("sample_plan-result_None", lambda c: mpmplan.sample_plan(None), ["result", "expected a plan result object"]),
        Row("sample_plan-result_path", lambda c: mpmplan.sample_plan("trajectory.json"), ["result", "expected a plan result object"]),
        Row("sample_plan-result_empty_dict", lambda c: mpmplan.sample_plan({}), ["result", "status", "missing"]),
        Row("sample_plan-result_dict_with_nan", lambda c: mpmplan.sample_plan({**c.fx.plan.to_dict(), "duration": NAN}),
            ["result", "NaN"]),
        Row("sample_plan-result_not_json", lambda c: mpmplan.sample_plan(object()), ["result", "not a plan result"]),
        Row("sample_plan-result_without_trajectory", lambda c: mpmplan.sample_plan(c.fx.empty_plan),
            ["result", "no trajectory"]),
        Row("sample_plan-knot_q_null", lambda c: mpmplan.sample_plan(mpmplan.load_result(c.path("result.json"))),
            ["result: knots[3].q[2]", "finite"], files={"result.json": knot(q_null)}),
        Row("sample_plan-model_not_a_model", SP(rate=100, model="thesis"), [], raises=TypeError),
    ]


def dataset_rows():
    RD = lambda c: mpmplan.read_dataset(c.path("d.jsonl"))  # noqa: E731

    def D(**kw):  # every one fails before a record is solved
        return lambda c: mpmplan.dataset(**{"count": 1, "N": 10, "threads": 1, **kw})

    def lines(c):
        return c.fx.dataset_text.splitlines(keepends=True)

    def write(target, files):
        return Row(f"Dataset.write-{target}", lambda c: mpmplan.read_dataset(c.fx.dataset_path).write(c.path(target)),
                   {"folder": ["folder", "is a folder"], "fifo": ["fifo", "not a regular file"],
                    "file/d.jsonl": ["d.jsonl", "cannot write the dataset file"],
                    "nodir/d.jsonl": ["d.jsonl", "cannot write the dataset file"]}[target], files=files)

    return [
        Row("read_dataset-truncated", RD, ["d.jsonl", "cut short"],
            files={"d.jsonl": lambda c: c.fx.dataset_text[:-len(lines(c)[-1]) // 2]}),
        Row("read_dataset-without_header", RD, ["d.jsonl:1", "not a dataset file"], files={"d.jsonl": lambda c: "".join(lines(c)[1:])}),
        Row("read_dataset-header_only", RD, ["d.jsonl", "0 of 1 records"], files={"d.jsonl": lambda c: lines(c)[0]}),
        Row("read_dataset-empty", RD, ["d.jsonl", "empty file"], files={"d.jsonl": ""}),
        Row("read_dataset-binary_blob", RD, ["d.jsonl:", "line"], files={"d.jsonl": BLOB}),
        Row("read_dataset-directory", RD, ["d.jsonl", "is a directory"], files={"d.jsonl": FOLDER}),
        Row("read_dataset-missing", lambda c: mpmplan.read_dataset(c.path("nofile.jsonl")), ["nofile.jsonl", "cannot open"]),
        Row("read_dataset-online_model", lambda c: mpmplan.read_dataset(ONLINE_MODEL), ["online_default.json", "not a dataset file"]),
        Row("read_dataset-empty_path", lambda c: mpmplan.read_dataset(""), ["path", "empty string"]),
        Row("read_dataset-nul_in_path", lambda c: mpmplan.read_dataset("d\0.jsonl"), ["path", "NUL"]),
        Row("dataset-count_zero", D(count=0), ["count", "[1, 2147483647]", "0"]),
        Row("dataset-count_negative", D(count=-1), ["count", "[1, 2147483647]", "-1"]),
        Row("dataset-count_fraction", D(count=2.5), ["count", "expected an integer"]),
        Row("dataset-count_string", D(count="3"), ["count", "expected an integer"]),
        Row("dataset-count_2_40", D(count=2**40), ["count", "[1, 2147483647]"]),
        Row("dataset-count_above_bound", D(count=10**7 + 1), ["count", "at most 10000000", "10000001"]),
        Row("dataset-N_one", D(N=1), ["N", "[2, 2000]"]),
        Row("dataset-N_huge", D(N=10**9), ["N", "[2, 2000]"]),
        Row("dataset-N_above_task_file_bound", D(N=5000), ["N", "[2, 2000]"]),
        Row("dataset-seed_negative", D(seed=-1), ["seed", "non-negative integer"]),
        Row("dataset-seed_2_70", D(seed=2**70), ["seed", "non-negative integer"]),
        Row("dataset-shard_out_of_range", D(shard="2/2"), ["shard", "0 <= K < M", "2/2"]),
        Row("dataset-shard_not_numbers", D(shard="a/b"), ["shard", "'a/b'"]),
        Row("dataset-shard_no_slash", D(shard="3"), ["shard", "K/M"]),
        Row("dataset-shard_zero_shards", D(shard="0/0"), ["shard", "0 <= K < M"]),
        Row("dataset-shard_negative", D(shard=(-1, 2)), ["shard", "0 <= K < M", "-1/2"]),
        Row("dataset-shard_too_many", D(shard="0/1000001"), ["shard", "0 <= K < M"]),
        Row("dataset-shard_one_number", D(shard=(0,)), ["shard", "(K, M)"]),
        Row("dataset-shard_None", D(shard=None), ["shard", "(K, M)"]),
        Row("dataset-weights_unknown", D(weights="fast"), ["weights", "'fast'"]),
        Row("dataset-weights_nan", D(weights="nan,1"), ["weights", "finite"]),
        Row("dataset-weights_both_zero", D(weights="0,0"), ["weights", "not both 0"]),
        Row("dataset-weights_not_a_string", D(weights=(1, 1)), ["weights", "expected time-energy"]),
        Row("dataset-time_limit_nan", D(time_limit=NAN), ["time_limit", "positive number of seconds"]),
        Row("dataset-time_limit_inf", D(time_limit=INF), ["time_limit", "positive number of seconds"]),
        Row("dataset-time_limit_zero", D(time_limit=0), ["time_limit", "positive number of seconds"]),
        Row("dataset-time_limit_string", D(time_limit="x"), ["time_limit", "expected a number"]),
        Row("dataset-threads_negative", D(threads=-1), ["threads", "[0, 4096]"]),
        Row("dataset-threads_huge", D(threads=10**6), ["threads", "[0, 4096]"]),
        Row("dataset-chunk_zero", D(chunk=0), ["chunk", "[1, "]),
        Row("dataset-robot_missing", lambda c: mpmplan.dataset(1, N=10, robot=c.path("nofile.yaml")),
            ["nofile.yaml", "cannot open robot file"]),
        Row("dataset-robot_binary_blob", lambda c: mpmplan.dataset(1, N=10, robot=c.path("robot.yaml")),
            ["robot.yaml", "malformed YAML"], files={"robot.yaml": BLOB}),
        Row("dataset-robot_model_invalid", lambda c: mpmplan.dataset(1, N=10, robot=edited(geometry__b=-0.2)),
            ["robot", "geometry.b", "positive"]),
        write("folder", {"folder": FOLDER}),
        write("fifo", {"fifo": FIFO}),
        write("file/d.jsonl", {"file": "x"}),
        write("nodir/d.jsonl", {}),
        Row("Dataset.write-empty_path", lambda c: mpmplan.read_dataset(c.fx.dataset_path).write(""), ["path", "empty string"]),
    ]


def online_rows():
    P = lambda c: mpmplan.OnlinePlanner(c.path("model.json"))  # noqa: E731

    def model(mutate):
        def text(c):
            j = json.loads(c.fx.online_text)
            mutate(j)
            return json.dumps(j)
        return text

    def O(start=Q0, goal=Q1, **kw):
        return lambda c: mpmplan.online(c.fx.planner, start, goal, **kw)

    return [
        Row("OnlinePlanner-truncated", P, ["model.json", "not valid JSON"],
            files={"model.json": lambda c: c.fx.online_text[:len(c.fx.online_text) // 2]}),
        Row("OnlinePlanner-empty", P, ["model.json", "not valid JSON"], files={"model.json": ""}),
        Row("OnlinePlanner-binary_blob", P, ["model.json", "not valid JSON"], files={"model.json": BLOB}),
        Row("OnlinePlanner-directory", P, ["model.json", "is a directory"], files={"model.json": FOLDER}),
        Row("OnlinePlanner-missing", lambda c: mpmplan.OnlinePlanner(c.path("nofile.json")), ["nofile.json", "cannot open"]),
        Row("OnlinePlanner-nefik_model", lambda c: mpmplan.OnlinePlanner(NEFIK_MODEL), ["nefik_default.json", "mpmplan-online"]),
        Row("OnlinePlanner-rows_missing", P, ["model.json", "centers", "rows"],
            files={"model.json": model(lambda j: j["anfis"]["centers"].pop())}),
        Row("OnlinePlanner-null_entry", P, ["model.json", "centers[0][0]", "not a number"],
            files={"model.json": model(lambda j: j["anfis"]["centers"][0].__setitem__(0, None))}),
        Row("OnlinePlanner-unknown_key", P, ["model.json", "extra", "unknown key"],
            files={"model.json": model(lambda j: j.__setitem__("extra", 1))}),
        Row("OnlinePlanner-N_huge", P, ["model.json", "N", "[2, 1000]"],
            files={"model.json": model(lambda j: j.__setitem__("N", 10**9))}),
        Row("OnlinePlanner-empty_path", lambda c: mpmplan.OnlinePlanner(""), ["path", "empty string"]),
        Row("OnlinePlanner-nul_in_path", lambda c: mpmplan.OnlinePlanner("model\0.json"), ["path", "NUL"]),
        Row("OnlinePlanner-None", lambda c: mpmplan.OnlinePlanner(None), [], raises=TypeError),
        Row("online-model_for_another_robot", lambda c: mpmplan.online(c.path("model.json"), Q0, Q1),
            ["model.json", "digest", "train one"],
            files={"model.json": model(lambda j: j.__setitem__("robot_digest", "0123456789abcdef"))}),
        Row("online-robot_not_the_trained_one", O(robot=edited(inertia__m_p=1.2)), ["online_default.json", "digest"]),
        Row("online-robot_invalid", O(robot=edited(geometry__a=NAN)), ["robot", "geometry.a", "finite"]),
        Row("online-start_nan", O(start=[NAN, 0, 1.3, 0.8, 1.4]), ["start[0]", "finite"]),
        Row("online-start_outside_limits", O(start=[0, 0, 1.3, 0.5, 1.4]), ["start th2", "outside the joint limits"]),
        Row("online-goal_outside_limits", O(goal=[1, 0.8, 1.1, 1.2, 1.9]), ["goal th3", "outside the joint limits"]),
        Row("online-goal_does_not_assemble", O(goal=NO_ASSEMBLY), ["goal", "cannot assemble"]),
        Row("online-start_three_numbers", O(start=Q0[:3]), ["start", "5 joint angles", "(3,)"]),
        Row("online-start_None", O(start=None), ["start", "5 joint angles"]),
        Row("online-start_string", O(start="abcde"), ["start", "5 joint angles"]),
        Row("online-start_2d", O(start=np.zeros((2, 5))), ["start", "(2, 5)"]),
        Row("online-base_nan", O(base=[NAN, 0, 0]), ["base", "finite"]),
        Row("online-base_two_numbers", O(base=[0, 0]), ["base", "3 numbers"]),
        Row("online-dense_negative", O(dense=-1), ["dense", "[0, 1000]"]),
        Row("online-dense_too_many", O(dense=1001), ["dense", "[0, 1000]"]),
        Row("online-dense_fraction", O(dense=2.5), ["dense", "expected an integer"]),
        Row("online-dense_nan", O(dense=NAN), ["dense", "expected an integer"]),
        Row("online-max_time_scale_nan", O(max_time_scale=NAN), ["max_time_scale", "1 to 1000"]),
        Row("online-max_time_scale_zero", O(max_time_scale=0), ["max_time_scale", "1 to 1000"]),
        Row("online-max_time_scale_string", O(max_time_scale="x"), ["max_time_scale", "expected a number"]),
        Row("online-retry_stretched_string", O(retry_stretched="yes"), ["retry_stretched", "True or False"]),
        Row("online-retry_stretched_number", O(retry_stretched=1), ["retry_stretched", "True or False"]),
        Row("online-retime_string", O(retime="no"), ["retime", "True or False"]),
        Row("online-planner_not_a_path", lambda c: mpmplan.online(5, Q0, Q1), [], raises=TypeError),
        Row("online-singular_start_infeasible", O(start=SINGULAR), ["status=infeasible", "start", "tau th1"], raises=None,
            result=online_summary),
    ]


def plot_rows():
    PL = lambda **kw: (lambda c: mplot.plot(c.path("result.json"), c.path("figs"), limits=c.fx.limits, **kw))  # noqa: E731
    FROM = lambda **kw: (lambda c: mplot.plot(c.fx.plan, c.path("figs"), limits=c.fx.limits, **kw))  # noqa: E731

    def mutated(mutate):
        def call(c):
            d = c.fx.plan.to_dict()
            mutate(d)
            return mplot.plot(d, c.path("figs"), limits=c.fx.limits)
        return call

    return [
        Row("plot-truncated", PL(), ["result.json", "invalid JSON"],
            files={"result.json": lambda c: c.fx.plan_text[:len(c.fx.plan_text) // 2]}),
        Row("plot-empty", PL(), ["result.json", "empty file"], files={"result.json": ""}),
        Row("plot-array", PL(), ["result.json", "expected a JSON object"], files={"result.json": "[1, 2]"}),
        Row("plot-binary_blob", PL(), ["result.json", "cannot read"], files={"result.json": BLOB}),
        Row("plot-directory", PL(), ["result.json", "is a folder"], files={"result.json": FOLDER}),
        Row("plot-missing", lambda c: mplot.plot(c.path("nofile.json"), c.path("figs")), ["nofile.json", "no such file"]),
        Row("plot-not_a_result", lambda c: mplot.plot({"status": "converged"}, c.path("figs")), ["result", "not a result"]),
        Row("plot-not_a_dict", lambda c: mplot.plot(5, c.path("figs")), ["int", "not a result"]),
        Row("plot-knot_q_nan", mutated(lambda d: d["knots"][3]["q"].__setitem__(2, NAN)), ["knots[3].q[2]", "finite"]),
        Row("plot-one_knot", mutated(lambda d: d.__setitem__("knots", d["knots"][:1])), ["knots", "no trajectory"]),
        Row("plot-limits_incomplete", lambda c: mplot.plot(c.fx.plan, c.path("figs"), limits={"x": 1}),
            ["limits", "missing field"]),
        Row("plot-format_unknown", FROM(formats=("gif",)), ["formats", "gif"]),
        Row("plot-formats_empty", FROM(formats=()), ["formats", "expected some of"]),
        Row("plot-out_under_a_file", lambda c: mplot.plot(c.fx.plan, c.path("file/figs"), limits=c.fx.limits),
            ["--out", "cannot create the folder"], files={"file": "x"}),
        Row("plot-out_name_too_long", lambda c: mplot.plot(c.fx.plan, c.path(f"a/b/{LONG}"), limits=c.fx.limits),
            ["--out", "cannot create the folder"]),
        # the report of the main job's folder (mpmplan.report, built on the same readers)
        Row("report-missing_folder", lambda c: mreport.build(c.path("out")), ["out", "no such folder"]),
        Row("report-damaged_model_json", lambda c: mreport.build(c.path("out")), ["model.json", "invalid JSON"],
            files={"out/model.json": "{bad"}),
        Row("report-output_is_a_folder", lambda c: mreport.build(c.path("out"), c.path("out/report.html")),
            ["report.html", "cannot write"], files={"out/report.html": FOLDER}),
        Row("report-output_folder_missing", lambda c: mreport.build(c.path("out"), c.path("out/nodir/report.html")),
            ["report.html", "cannot write"], files={"out": FOLDER}),
    ]


ROWS = model_rows() + task_rows() + planning_rows() + array_rows() + profile_simulate_rows() + result_rows() + \
    dataset_rows() + online_rows() + plot_rows()


# ---- fixtures: valid inputs made once ----------------------------------------------------------


class Fixtures:
    def __init__(self, folder):
        self.plan = mpmplan.plan(TASK_DICT)
        assert self.plan.status == "converged", self.plan.message
        self.plan_text = self.plan.to_json()
        self.empty_plan = mpmplan.plan(task_dict(start={"q": SINGULAR}, goal={"q": SINGULAR_MIRROR}))
        assert len(self.empty_plan.knots) == 0
        self.dataset_path = str(folder / "ds.jsonl")
        mpmplan.dataset(1, N=10, threads=1).write(self.dataset_path)  # one record: cheap
        with open(self.dataset_path) as f:
            self.dataset_text = f.read()
        with open(ONLINE_MODEL) as f:
            self.online_text = f.read()
        self.planner = mpmplan.OnlinePlanner(ONLINE_MODEL)
        self.limits = mpmplan.default_model().to_dict()["limits"]


@pytest.fixture(scope="module")
def fx(tmp_path_factory):
    return Fixtures(tmp_path_factory.mktemp("bad-input-fixtures"))


class Ctx:
    def __init__(self, folder, fx):
        self.dir, self.fx = folder, fx

    def path(self, name):
        return str(self.dir / name)


def make_inputs(row, ctx):
    for name, content in row.files.items():
        p = ctx.dir / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if callable(content):
            content = content(ctx)
        if content is FOLDER:
            p.mkdir()
        elif content is FIFO:
            os.mkfifo(p)
        elif isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content)


def snapshot(folder):
    """Every path under folder: its kind and, for files, its bytes (a FIFO is never opened)."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = os.path.join(root, name)
            st = os.lstat(p)
            if stat.S_ISREG(st.st_mode):
                with open(p, "rb") as f:
                    out[os.path.relpath(p, folder)] = f.read()
            else:
                out[os.path.relpath(p, folder)] = stat.S_IFMT(st.st_mode)
    return out


def outcome(row, ctx):
    """What the call did, as plain data (computed in the child)."""
    try:
        value = row.call(ctx)
    except BaseException as e:  # noqa: B902 -- everything is reported, the parent judges
        return {"raised": True, "type": f"{type(e).__module__}.{type(e).__qualname__}",
                "input_error": isinstance(e, InputError), "value_error": isinstance(e, ValueError),
                "type_error": isinstance(e, TypeError), "message": str(e)}
    try:
        summary = row.result(value) if row.result else repr(value)[:300]
    except BaseException as e:  # noqa: B902
        summary = f"the result could not be summarised: {type(e).__name__}: {e}"
    return {"raised": False, "summary": summary}


def run_in_child(fn, timeout=240):
    """fn() in a forked child: its picklable answer, or a failure if it crashed or never answered."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: answer, then leave without running pytest's exit handlers
        try:
            os.close(r)
            try:
                data = pickle.dumps(fn())
            except BaseException as e:  # noqa: B902
                data = pickle.dumps({"child_error": repr(e)})
            with os.fdopen(w, "wb") as f:
                f.write(data)
        finally:
            os._exit(0)
    os.close(w)
    chunks = []
    with os.fdopen(r, "rb") as f:
        while True:
            ready, _, _ = select.select([f], [], [], timeout)
            if not ready:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                pytest.fail(f"no answer after {timeout} s: a hang")
            chunk = os.read(f.fileno(), 1 << 20)
            if not chunk:
                break
            chunks.append(chunk)
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        pytest.fail(f"the call crashed the process: signal {os.WTERMSIG(status)} "
                    f"({signal.Signals(os.WTERMSIG(status)).name})")
    assert chunks, f"the child exited ({status}) without an answer"
    return pickle.loads(b"".join(chunks))


@pytest.mark.parametrize("row", ROWS, ids=[r.id for r in ROWS])
def test_bad_input(row, fx, tmp_path):
    ctx = Ctx(tmp_path, fx)
    make_inputs(row, ctx)
    before = snapshot(tmp_path)
    got = run_in_child(lambda: outcome(row, ctx))
    after = snapshot(tmp_path)
    assert "child_error" not in got, got
    if row.raises is None:
        assert not got["raised"], f"a result was expected, got {got['type']}: {got['message']}"
        text = got["summary"]
    else:
        assert got["raised"], f"expected {row.raises.__name__}, got a result: {got['summary']}"
        text = got["message"]
        if row.raises is InputError:
            assert got["input_error"], f"expected mpmplan.InputError, got {got['type']}: {text}"
            assert got["value_error"], "InputError must be a ValueError"
            assert text and "\n" not in text, f"the message must be one line: {text!r}"
        else:
            assert row.raises is TypeError
            assert got["type_error"] and not got["input_error"], f"expected TypeError, got {got['type']}: {text}"
    for s in row.expect:
        assert s in text, f"{s!r} missing in: {text}"
    changed = {k for k in set(before) | set(after) if before.get(k) != after.get(k)}
    assert not changed, f"files left behind or changed in the row's folder: {sorted(changed)}"


def test_table_is_sound():
    ids = [r.id for r in ROWS]
    assert len(ids) == len(set(ids)), [i for i in ids if ids.count(i) > 1]
    assert len(ROWS) >= 120
    for r in ROWS:
        if r.raises is InputError or r.raises is None:
            assert r.expect, f"{r.id}: a row must say what the message or result holds"
    # every public entry point of the package is in the table
    called = " ".join(r.id for r in ROWS)
    public = {"load_model", "model_from_yaml", "load_task", "task_from_yaml", "task_from_dict", "as_task", "fk", "ik",
              "jacobian_derivatives", "dynamics", "inverse_dynamics", "forward_dynamics", "mass_matrix", "energy",
              "inverse_dynamics_derivatives", "forward_dynamics_derivatives", "cycloid", "profile", "simulate", "plan",
              "pareto", "thesis_case", "sample_plan", "load_result", "read_dataset", "dataset", "Dataset.write",
              "OnlinePlanner", "online", "plot", "report"}
    assert public <= {i.split("-")[0] for i in ids}, public - {i.split("-")[0] for i in ids}
    assert called


def test_fifo_without_a_writer_is_an_error_not_a_hang(tmp_path, monkeypatch):
    """A FIFO that no process writes to: InputError naming it after the wait (a plain open()
    would block forever); one that a process writes to late, within the wait, is read."""
    import threading
    import time

    import mpmplan._records as records

    fifo = str(tmp_path / "lonely.fifo")
    os.mkfifo(fifo)
    monkeypatch.setattr(records, "FIFO_WAIT_S", 0.3)
    t0 = time.monotonic()
    with pytest.raises(mpmplan.InputError) as e:
        mpmplan.load_result(fifo)
    assert "lonely.fifo" in str(e.value) and "no process writes" in str(e.value)
    assert time.monotonic() - t0 < 20

    monkeypatch.setattr(records, "FIFO_WAIT_S", 10.0)

    def late_writer():
        time.sleep(0.1)
        with open(fifo, "w") as f:
            f.write("[1, 2, 3]")

    writer = threading.Thread(target=late_writer)
    writer.start()
    with pytest.raises(mpmplan.InputError) as e:  # read through the FIFO: the content is refused
        mpmplan.load_result(fifo)
    writer.join()
    assert "expected a JSON object" in str(e.value)
