"""Figures of mpmplan results (Matplotlib, no display needed).

From a result file -- a plan (``trajectory.json``, the ``mpm plan --json`` object, ``knots.csv``
or ``samples.csv``), a Pareto front (``pareto.json``), a controller run (``mpm simulate --json``)
or a cycloidal profile (``mpm profile --json``) -- or from a Python result (a dict, or an object
with ``to_dict()``): the thesis's figures of a plan (Figs. 7.2-7.16: joint angles, end-effector
position and velocity, torques with their limits, sampling periods h_k) plus the top view of the
base and end-effector paths; the Pareto front; the controller's desired/actual loci, tracking
errors and condition number (thesis Figs. 5.2-5.7).

Command line (``mpm plot`` runs the same)::

    python3 -m mpmplan.plot RESULT [--out DIR] [--name NAME] [--model MODEL.json] [--format png,svg]

writes DIR/NAME_<figure>.png and .svg, all or nothing. Bad input: exit 2 and a message naming the
file and the reason. See docs/figures.md.

This module is pure Python (json/csv, NumPy, Matplotlib): it draws what the result holds and
computes nothing about the robot, except the end-effector velocity, which is the time derivative
(central differences) of the end-effector position the result holds.
"""
import argparse
import csv
import io
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ._core import InputError  # noqa: E402
from ._records import UnreadableInput, read_input_text  # noqa: E402

JOINTS = ("thL", "thR", "th1", "th2", "th3")
JOINT_UNITS = "rad"  # wheel and actuated Delta angles alike
TASK_AXES = ("x", "y", "z")

# The figures of each kind of result, in the order the report shows them.
PLAN_FIGURES = ("joints", "ee_position", "ee_velocity", "torques", "periods", "top_view")
PARETO_FIGURES = ("pareto",)
SIMULATION_FIGURES = ("loci", "errors", "condition")
HOLD_FIGURES = ("joints", "condition")
PROFILE_FIGURES = ("profile",)
TRACKING_FIGURES = ("joint_errors", "tracking_torques", "tracking_loci", "tracking_errors")

CAPTIONS = {
    "joints": "joint angles q(t) (thesis Figs. 7.2, 7.7, 7.12)",
    "ee_position": "end-effector position and heading (Figs. 7.3, 7.8, 7.13)",
    "ee_velocity": "end-effector velocity (Figs. 7.4, 7.9, 7.14)",
    "torques": "joint torques and their limits (Figs. 7.5, 7.10, 7.15)",
    "periods": "sampling periods h_k and their bounds (Figs. 7.6, 7.11, 7.16)",
    "top_view": "top view: base and end-effector paths",
    "pareto": "time-energy Pareto front",
    "loci": "desired and controlled loci of the end-effector (Figs. 5.2, 5.4)",
    "errors": "position and heading tracking errors (Figs. 5.3, 5.5)",
    "condition": "condition number of the MPM Jacobian J (Figs. 5.6, 5.7)",
    "profile": "minimum-time cycloidal profile (the planner's warm start)",
    "joint_errors": "joint tracking errors q − q_d of the planned trajectory",
    "tracking_torques": "applied and planned (feedforward) torques, and the limits of the simulated robot",
    "tracking_loci": "top view: planned and tracked paths of the end-effector and the base",
    "tracking_errors": "end-effector position and heading errors of the tracked plan",
}

# One style for every figure.
STYLE = {
    "figure.figsize": (7.5, 4.4),
    "figure.dpi": 100,
    "savefig.dpi": 120,
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.4,
    "lines.markersize": 3.5,
    "svg.hashsalt": "mpmplan",  # the same result gives the same SVG
}
JOINT_COLORS = dict(zip(JOINTS, ("C0", "C1", "C2", "C3", "C4")))
AXIS_COLORS = {"x": "C0", "y": "C1", "z": "C2", "phi": "C3"}
LIMIT_STYLE = {"color": "0.25", "ls": "--", "lw": 0.9}
DESIRED_STYLE = {"color": "k", "ls": "--", "lw": 1.0}


class ResultError(InputError):
    """A result that cannot be plotted: ``source`` names the input, ``reason`` says why. An
    mpmplan.InputError (so a ValueError), like every bad input of the package."""

    def __init__(self, source, reason):
        super().__init__(f"{source}: {reason}")
        self.source = source
        self.reason = reason


# ---- reading results -----------------------------------------------------------------------

PLAN_VECTORS = (("q", 5), ("qd", 5), ("qdd", 5), ("tau", 5), ("base", 3), ("pose", 4))
PLAN_CSV_HEADER = (
    ["t", "h"]
    + [f"{k}_{j}" for k in ("q", "qd", "qdd", "tau") for j in JOINTS]
    + ["x_m", "y_m", "phi_m", "x", "y", "z", "phi"]
)


def as_dict(result):
    """A result as a dict: dicts as they are, objects through their ``to_dict()``."""
    if isinstance(result, dict):
        return result
    to_dict = getattr(result, "to_dict", None)
    if callable(to_dict):
        d = to_dict()
        if isinstance(d, dict):
            return d
    raise ResultError(type(result).__name__, "not a result (expected a dict or an object with to_dict())")


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ResultError(where, f"expected a number, got {json.dumps(value)[:40]}")
    if not math.isfinite(value):
        raise ResultError(where, f"value must be finite, got {value}")
    return float(value)


def _vector(d, key, n, where):
    if key not in d:
        raise ResultError(where, f"missing field '{key}'")
    v = d[key]
    if not isinstance(v, list) or len(v) != n:
        raise ResultError(f"{where}.{key}", f"expected a list of {n} numbers")
    return [_number(x, f"{where}.{key}[{i}]") for i, x in enumerate(v)]


def _field(d, key, where):
    if not isinstance(d, dict) or key not in d:
        raise ResultError(where, f"missing field '{key}'")
    return d[key]


def detect_kind(d, source="result"):
    """'plan', 'pareto', 'simulation' or 'profile', from the fields of a result dict."""
    if not isinstance(d, dict):
        raise ResultError(source, "expected a JSON object")
    if "knots" in d:
        return "plan"
    if "points" in d and "min_time" in d:
        return "pareto"
    if "scenario" in d and "samples" in d:
        return "simulation"
    if "trajectory" in d and "samples" in d and "plan_duration" in d:
        return "tracking"
    if "per_joint" in d and "samples" in d:
        return "profile"
    raise ResultError(source, "not a result of mpm plan, pareto, simulate or profile "
                              "(none of the fields knots, points, scenario, trajectory, per_joint)")


def plan_arrays(rows, source, what="knots"):
    """Arrays t, h, q, qd, qdd, tau, base, pose of a list of knots (dicts as in the JSON)."""
    if not isinstance(rows, list):
        raise ResultError(f"{source}: {what}", "expected a list")
    if len(rows) < 2:
        raise ResultError(source, f"no trajectory: {len(rows)} {what} (need at least 2)")
    out = {"t": [], "h": []}
    out.update({k: [] for k, _ in PLAN_VECTORS})
    for i, k in enumerate(rows):
        where = f"{what}[{i}]"
        if not isinstance(k, dict):
            raise ResultError(f"{source}: {where}", "expected an object")
        try:
            out["t"].append(_number(_field(k, "t", where), f"{where}.t"))
            out["h"].append(_number(_field(k, "h", where), f"{where}.h"))
            for key, n in PLAN_VECTORS:
                out[key].append(_vector(k, key, n, where))
        except ResultError as e:
            raise ResultError(f"{source}: {e.source}", e.reason) from None
    a = {k: np.asarray(v, dtype=float) for k, v in out.items()}
    if np.any(np.diff(a["t"]) <= 0):
        i = int(np.argmax(np.diff(a["t"]) <= 0))
        raise ResultError(f"{source}: {what}[{i + 1}].t", "times must increase")
    return a


def read_plan_csv(path):
    """The rows of a knots.csv/samples.csv of ``mpm plan --out`` as a list of knot dicts."""
    text = _read_text(path)
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header != PLAN_CSV_HEADER:
        raise ResultError(path, "not a knots.csv/samples.csv of mpm plan (unexpected header)")
    rows = []
    for line, row in enumerate(reader, start=2):
        if not row:
            continue
        if len(row) != len(PLAN_CSV_HEADER):
            raise ResultError(f"{path}:{line}", f"expected {len(PLAN_CSV_HEADER)} columns, got {len(row)} "
                                                "(truncated file?)")
        try:
            v = [float(x) for x in row]
        except ValueError:
            raise ResultError(f"{path}:{line}", "expected numbers") from None
        if not all(math.isfinite(x) for x in v):
            raise ResultError(f"{path}:{line}", "values must be finite")
        rows.append({"t": v[0], "h": v[1], "q": v[2:7], "qd": v[7:12], "qdd": v[12:17],
                     "tau": v[17:22], "base": v[22:25], "pose": v[25:29]})
    return rows


def _read_text(path):
    try:
        return read_input_text(path)
    except UnreadableInput as e:
        raise ResultError(path, f"cannot read: {e}") from None
    except FileNotFoundError:
        raise ResultError(path, "no such file") from None
    except IsADirectoryError:
        raise ResultError(path, "is a folder, not a result file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ResultError(path, f"cannot read: {getattr(e, 'strerror', None) or e}") from None


def read_json(path):
    text = _read_text(path)
    if not text.strip():
        raise ResultError(path, "empty file")
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise ResultError(path, f"invalid JSON (line {e.lineno}, column {e.colno}: {e.msg}; truncated file?)") from None


def load_result(path):
    """(kind, result dict, dense samples or None) of a result file.

    A plan's dense samples are the rows of samples.csv: the file itself, or the samples.csv next
    to a trajectory.json (as ``mpm plan --out`` writes them)."""
    if path.endswith(".csv"):
        rows = read_plan_csv(path)
        if len(rows) < 2:
            raise ResultError(path, f"no trajectory: {len(rows)} rows (a failed solve writes the header only)")
        plan = {"knots": rows, "status": None}
        return "plan", plan, (rows if os.path.basename(path).startswith("samples") else None)
    d = read_json(path)
    kind = detect_kind(d, path)
    samples = None
    if kind == "plan":
        sibling = os.path.join(os.path.dirname(path) or ".", "samples.csv")
        if os.path.basename(path) == "trajectory.json" and os.path.exists(sibling):
            samples = read_plan_csv(sibling)
            if len(samples) < 2:
                samples = None
    return kind, d, samples


# ---- figure helpers ------------------------------------------------------------------------

def _figure(nrows=1, ncols=1, **kw):
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(nrows, ncols, squeeze=False, **kw)
    fig.set_layout_engine("constrained")
    return fig, axes


def _title(fig, name, line):
    fig.suptitle(f"{name}: {line}" if name else line, fontsize=STYLE["axes.titlesize"] + 1)


def _plan_line(plan):
    parts = []
    if plan.get("status"):
        parts.append(str(plan["status"]))
    if isinstance(plan.get("duration"), (int, float)):
        parts.append(f"T = {plan['duration']:.4g} s")
    obj = plan.get("objective")
    if isinstance(obj, dict) and isinstance(obj.get("energy"), (int, float)):
        parts.append(f"energy term {obj['energy']:.4g} N²·m²·s")
    if isinstance(plan.get("max_violation"), (int, float)):
        parts.append(f"max violation {plan['max_violation']:.2e}")
    return ", ".join(parts)


def _limit(ax, y, gid, label=None):
    line = ax.axhline(y, label=label, **LIMIT_STYLE)
    line.set_gid(gid)
    return line


def _curve(ax, k, s, key, col, label, color, gid):
    """Dense samples as a line, knots as markers (or knots as a line when there are no samples)."""
    if s is not None:
        ln, = ax.plot(s["t"], s[key][:, col], color=color, label=label)
        ln.set_gid(f"samples:{gid}")
        mk, = ax.plot(k["t"], k[key][:, col], "o", color=color, ms=2.5)
        mk.set_gid(f"knots:{gid}")
    else:
        ln, = ax.plot(k["t"], k[key][:, col], ".-", color=color, label=label)
        ln.set_gid(f"knots:{gid}")


def ee_velocity(arrays):
    """d/dt of the end-effector pose [x, y, z, phi] (second-order central differences in t)."""
    return np.gradient(arrays["pose"], arrays["t"], axis=0, edge_order=2)


# ---- plan ----------------------------------------------------------------------------------

def plan_figures(result, limits=None, samples=None, name="", source=None):
    """Figures of a plan, as {figure name: matplotlib Figure} in PLAN_FIGURES order.

    ``limits``: the robot's limits (the ``limits`` of ``mpm model --json``): torque limits and
    h_min/h_max are drawn when given. ``samples``: dense samples (samples.csv rows), drawn as lines
    with the knots as markers."""
    plan = as_dict(result)
    src = source or name or "plan"
    k = plan_arrays(_field(plan, "knots", src), src)
    # The samples.csv next to a trajectory.json (or the file itself) names the dense samples.
    ssrc = "samples.csv"
    if source and os.path.basename(str(source)) in ("trajectory.json", "samples.csv"):
        ssrc = os.path.join(os.path.dirname(str(source)), "samples.csv")
    s = plan_arrays(samples, ssrc, "samples") if samples is not None else None
    if s is not None:
        tol = 1e-6 * max(1.0, abs(k["t"][-1]))
        if abs(s["t"][0] - k["t"][0]) > tol or not np.allclose(s["q"][0], k["q"][0], atol=1e-9, rtol=0):
            raise ResultError(ssrc, "does not start at the plan's first knot (stale file?)")
        step = s["t"][1] - s["t"][0]
        if abs(s["t"][-1] - k["t"][-1]) > step + tol:
            raise ResultError(ssrc, f"ends at t = {s['t'][-1]:.6g} s, the plan at {k['t'][-1]:.6g} s (stale file?)")
    lim = _check_limits(limits) if limits is not None else None
    line = _plan_line(plan)
    dense = s if s is not None else k
    figs = {}

    fig, ax = _figure()
    ax = ax[0][0]
    for j, jn in enumerate(JOINTS):
        _curve(ax, k, s, "q", j, jn, JOINT_COLORS[jn], f"q:{jn}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("joint angle q [rad]")
    ax.legend(ncol=5, loc="best")
    ax.set_title("joint angles")
    _title(fig, name, line)
    figs["joints"] = fig

    fig, axes = _figure(2, 1, sharex=True, height_ratios=(3, 1))
    for i, a in enumerate(TASK_AXES):
        _curve(axes[0][0], k, s, "pose", i, a, AXIS_COLORS[a], f"pose:{a}")
    _curve(axes[1][0], k, s, "pose", 3, "φ", AXIS_COLORS["phi"], "pose:phi")
    axes[0][0].set_ylabel("position of P [m]")
    axes[0][0].legend(ncol=3)
    axes[0][0].set_title("end-effector position (world frame)")
    axes[1][0].set_ylabel("heading φ [rad]")
    axes[1][0].set_xlabel("t [s]")
    _title(fig, name, line)
    figs["ee_position"] = fig

    fig, axes = _figure(2, 1, sharex=True, height_ratios=(3, 1))
    v = ee_velocity(dense)
    for i, a in enumerate(TASK_AXES):
        ln, = axes[0][0].plot(dense["t"], v[:, i], color=AXIS_COLORS[a], label=f"d{a}/dt")
        ln.set_gid(f"velocity:{a}")
    ln, = axes[1][0].plot(dense["t"], v[:, 3], color=AXIS_COLORS["phi"], label="dφ/dt")
    ln.set_gid("velocity:phi")
    src = "of the 1 kHz samples" if s is not None else "of the knots (no samples.csv)"
    axes[0][0].set_ylabel("velocity of P [m/s]")
    axes[0][0].legend(ncol=3)
    axes[0][0].set_title(f"end-effector velocity (time derivative {src})")
    axes[1][0].set_ylabel("dφ/dt [rad/s]")
    axes[1][0].set_xlabel("t [s]")
    _title(fig, name, line)
    figs["ee_velocity"] = fig

    fig, axes = _figure(5, 1, sharex=True, figsize=(7.5, 8.0))
    for j, jn in enumerate(JOINTS):
        ax = axes[j][0]
        _curve(ax, k, s, "tau", j, f"τ {jn}", JOINT_COLORS[jn], f"tau:{jn}")
        if lim is not None:
            _limit(ax, lim["tau_min"][j], f"limit:tau_min:{jn}", "limits")
            _limit(ax, lim["tau_max"][j], f"limit:tau_max:{jn}")
        ax.set_ylabel(f"τ {jn} [N·m]")
    axes[0][0].legend(ncol=2, loc="upper right")
    axes[-1][0].set_xlabel("t [s]")
    axes[0][0].set_title("joint torques" + ("" if lim is not None else " (limits unknown)"))
    _title(fig, name, line)
    figs["torques"] = fig

    fig, ax = _figure()
    ax = ax[0][0]
    n = len(k["h"]) - 1  # the last knot's h is 0: no interval after it
    ln, = ax.plot(np.arange(n), k["h"][:n], "o-", color="C0", label="h_k")
    ln.set_gid("periods:h")
    if lim is not None:
        _limit(ax, lim["h_min"], "limit:h_min", "h_min, h_max")
        _limit(ax, lim["h_max"], "limit:h_max")
    ax.set_xlabel("interval k [–]")
    ax.set_ylabel("sampling period h_k [s]")
    ax.set_title(f"sampling periods ({n} intervals, T = Σ h_k = {k['h'][:n].sum():.4g} s)")
    ax.legend()
    _title(fig, name, line)
    figs["periods"] = fig

    fig, ax = _figure(figsize=(6.5, 5.5))
    ax = ax[0][0]
    ln, = ax.plot(dense["base"][:, 0], dense["base"][:, 1], color="C0", label="base M (x_m, y_m)")
    ln.set_gid("path:base")
    ln, = ax.plot(dense["pose"][:, 0], dense["pose"][:, 1], color="C3", label="end-effector P (x, y)")
    ln.set_gid("path:ee")
    ax.plot(k["base"][:, 0], k["base"][:, 1], "o", color="C0", ms=2.5)
    ax.plot(k["pose"][:, 0], k["pose"][:, 1], "o", color="C3", ms=2.5)
    # Heading of the base at the knots.
    scale = 0.04 * max(np.ptp(dense["base"][:, 0]), np.ptp(dense["base"][:, 1]), np.ptp(dense["pose"][:, 0]),
                       np.ptp(dense["pose"][:, 1]), 0.05)
    ax.quiver(k["base"][:, 0], k["base"][:, 1], scale * np.cos(k["base"][:, 2]), scale * np.sin(k["base"][:, 2]),
              angles="xy", scale_units="xy", scale=1, color="C0", width=0.003, alpha=0.6)
    for arr, c in ((k["base"], "C0"), (k["pose"], "C3")):
        ax.plot(arr[0, 0], arr[0, 1], "s", color=c, ms=6, mfc="none")
        ax.plot(arr[-1, 0], arr[-1, 1], "*", color=c, ms=9)
    ax.plot([], [], "s", color="0.3", mfc="none", label="start")
    ax.plot([], [], "*", color="0.3", label="goal")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("top view (arrows: base heading at the knots)")
    ax.legend()
    _title(fig, name, line)
    figs["top_view"] = fig
    return figs


def _check_limits(limits):
    if not isinstance(limits, dict):
        raise ResultError("limits", "expected the 'limits' object of mpm model --json")
    out = {}
    for key in ("tau_min", "tau_max"):
        out[key] = _vector(limits, key, 5, "limits")
    for key in ("h_min", "h_max"):
        out[key] = _number(_field(limits, key, "limits"), f"limits.{key}")
    return out


# ---- Pareto front --------------------------------------------------------------------------

def pareto_figures(result, name="", source=None):
    front = as_dict(result)
    src = source or name or "pareto"
    pts = _field(front, "points", src)
    if not isinstance(pts, list) or len(pts) < 1:
        raise ResultError(f"{src}: points", "expected a non-empty list")
    rows = []
    for i, p in enumerate(pts):
        where = f"points[{i}]"
        try:
            rows.append({key: _number(_field(p, key, where), f"{where}.{key}")
                         for key in ("duration", "energy", "weight_time")})
        except ResultError as e:
            raise ResultError(f"{src}: {e.source}", e.reason) from None
        rows[-1]["status"] = str(p.get("status", ""))
    fig, ax = _figure(figsize=(6.5, 4.6))
    ax = ax[0][0]
    T = np.array([r["duration"] for r in rows])
    E = np.array([r["energy"] for r in rows])
    ok = np.array([r["status"] == "converged" for r in rows])
    ln, = ax.plot(T, E, "-", color="C0", lw=1.0)
    ln.set_gid("pareto:front")
    ax.plot(T[ok], E[ok], "o", color="C0", label="converged")
    if (~ok).any():
        ax.plot(T[~ok], E[~ok], "x", color="C3", ms=8, label="not converged")
    for r in rows:
        ax.annotate(f"α = {r['weight_time']:.2f}", (r["duration"], r["energy"]), textcoords="offset points",
                    xytext=(4, 4), fontsize=7)
    for key, axline, label in (("min_time", ax.axvline, "T* (min. time)"), ("min_energy", ax.axhline, "E* (min. energy)")):
        if isinstance(front.get(key), (int, float)) and math.isfinite(front[key]):
            axline(front[key], color="0.5", ls=":", lw=0.9, label=label).set_gid(f"pareto:{key}")
    ax.set_xlabel("duration T [s]")
    ax.set_ylabel("energy Σ τᵀτ h [N²·m²·s]")
    ax.set_title("time-energy Pareto front (α weighs T/T*, 1 − α weighs E/E*)")
    ax.legend()
    _title(fig, name, f"{len(rows)} points, {int(ok.sum())} converged")
    return {"pareto": fig}


# ---- controller simulation -----------------------------------------------------------------

SIM_FIELDS = (("pose", 4), ("pose_desired", 4), ("base", 3), ("q", 5))


def simulation_arrays(sim, src):
    samples = _field(sim, "samples", src)
    if not isinstance(samples, list) or len(samples) < 2:
        raise ResultError(f"{src}: samples", "expected a list of at least 2 samples")
    out = {k: [] for k in ("t", "position_error", "heading_error", "condition_number")}
    out.update({k: [] for k, _ in SIM_FIELDS})
    for i, x in enumerate(samples):
        where = f"samples[{i}]"
        try:
            for key in ("t", "position_error", "heading_error", "condition_number"):
                out[key].append(_number(_field(x, key, where), f"{where}.{key}"))
            for key, n in SIM_FIELDS:
                out[key].append(_vector(x, key, n, where))
        except ResultError as e:
            raise ResultError(f"{src}: {e.source}", e.reason) from None
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def simulation_figures(result, name="", source=None):
    sim = as_dict(result)
    src = source or name or "simulation"
    s = simulation_arrays(sim, src)
    scenario = str(sim.get("scenario", ""))
    line = f"scenario {scenario}"
    if isinstance(sim.get("kp"), (int, float)) and isinstance(sim.get("kd"), (int, float)):
        line += f", K_P = {sim['kp']:g} I, K_D = {sim['kd']:g} I"
    if isinstance(sim.get("self_motion_rate"), (int, float)) and sim["self_motion_rate"]:
        line += f", self-motion rate {sim['self_motion_rate']:g} rad/s"
    figs = {}
    if scenario == "hold":
        fig, ax = _figure()
        ax = ax[0][0]
        for j, jn in enumerate(JOINTS):
            ln, = ax.plot(s["t"], s["q"][:, j], color=JOINT_COLORS[jn], label=jn)
            ln.set_gid(f"q:{jn}")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("joint angle q [rad]")
        ax.set_title("joint angles under self-motion (the end-effector holds its pose)")
        ax.legend(ncol=5)
        _title(fig, name, line)
        figs["joints"] = fig
    else:
        fig, axes = _figure(1, 2, figsize=(10, 4.4))
        for ax, (i, j), lab in ((axes[0][0], (0, 1), ("x [m]", "y [m]")), (axes[0][1], (0, 2), ("x [m]", "z [m]"))):
            ln, = ax.plot(s["pose_desired"][:, i], s["pose_desired"][:, j], label="desired", **DESIRED_STYLE)
            ln.set_gid(f"desired:{'xyz'[i]}{'xyz'[j]}")
            ln, = ax.plot(s["pose"][:, i], s["pose"][:, j], color="C3", label="controlled P")
            ln.set_gid(f"actual:{'xyz'[i]}{'xyz'[j]}")
            ax.plot(s["pose"][0, i], s["pose"][0, j], "s", color="C3", mfc="none", ms=6, label="start")
            ax.set_xlabel(lab[0])
            ax.set_ylabel(lab[1])
        ln, = axes[0][0].plot(s["base"][:, 0], s["base"][:, 1], color="C0", lw=1.0, label="base M")
        ln.set_gid("path:base")
        axes[0][0].set_aspect("equal", adjustable="datalim")
        axes[0][0].set_title("top view")
        axes[0][1].set_title("side view")
        axes[0][0].legend()
        _title(fig, name, line)
        figs["loci"] = fig

        fig, axes = _figure(2, 1, sharex=True)
        ln, = axes[0][0].plot(s["t"], s["position_error"], color="C3", label="|P_d − P|")
        ln.set_gid("error:position")
        ln, = axes[1][0].plot(s["t"], s["heading_error"], color="C4", label="φ_d − φ")
        ln.set_gid("error:heading")
        axes[0][0].set_ylabel("position error [m]")
        axes[1][0].set_ylabel("heading error [rad]")
        axes[1][0].set_xlabel("t [s]")
        axes[0][0].set_title("tracking errors")
        _title(fig, name, line)
        figs["errors"] = fig

    fig, ax = _figure()
    ax = ax[0][0]
    ln, = ax.plot(s["t"], s["condition_number"], color="C0", label="cond(J)")
    ln.set_gid("condition")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("condition number of J [–]")
    ax.set_title("condition number of the 4×5 MPM Jacobian")
    _title(fig, name, line)
    figs["condition"] = fig
    return figs


# ---- a plan tracked by the closed-loop simulator (mpm simulate --trajectory) ---------------

TRACKING_FIELDS = (("q", 5), ("q_desired", 5), ("tau", 5), ("tau_feedforward", 5), ("pose", 4),
                   ("pose_desired", 4), ("base", 3), ("base_desired", 3))


def tracking_figures(result, name="", source=None):
    tr = as_dict(result)
    src = source or name or "tracking"
    samples = _field(tr, "samples", src)
    if not isinstance(samples, list) or len(samples) < 2:
        raise ResultError(f"{src}: samples", "expected a list of at least 2 samples")
    data = {k: [] for k in ("t", "position_error", "heading_error")}
    data.update({k: [] for k, _ in TRACKING_FIELDS})
    for i, x in enumerate(samples):
        where = f"samples[{i}]"
        try:
            for key in ("t", "position_error", "heading_error"):
                data[key].append(_number(_field(x, key, where), f"{where}.{key}"))
            for key, n in TRACKING_FIELDS:
                data[key].append(_vector(x, key, n, where))
        except ResultError as e:
            raise ResultError(f"{src}: {e.source}", e.reason) from None
    s = {k: np.asarray(v, dtype=float) for k, v in data.items()}
    lim = None
    if "tau_min" in tr or "tau_max" in tr:
        try:
            lim = {k: _vector(tr, k, 5, src) for k in ("tau_min", "tau_max")}
        except ResultError as e:
            raise ResultError(f"{src}: {e.source}", e.reason) from None
    plan_path = str(tr.get("trajectory", "a plan"))
    line = "tracking " + os.path.join(os.path.basename(os.path.dirname(plan_path)), os.path.basename(plan_path))
    if isinstance(tr.get("kp"), (int, float)) and isinstance(tr.get("kd"), (int, float)):
        line += f", kp = {tr['kp']:g}, kd = {tr['kd']:g}"
    figs = {}
    t_end = tr.get("plan_duration") if isinstance(tr.get("plan_duration"), (int, float)) else None

    fig, ax = _figure()
    ax = ax[0][0]
    for j, jn in enumerate(JOINTS):
        ln, = ax.plot(s["t"], s["q"][:, j] - s["q_desired"][:, j], color=JOINT_COLORS[jn], label=jn)
        ln.set_gid(f"joint_error:{jn}")
    if t_end is not None:
        ax.axvline(t_end, color="0.5", ls=":", lw=0.9, label="end of the plan")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("q − q_d [rad]")
    ax.set_title("joint tracking errors")
    ax.legend(ncol=3)
    _title(fig, name, line)
    figs["joint_errors"] = fig

    fig, axes = _figure(5, 1, sharex=True, figsize=(7.5, 8.0))
    for j, jn in enumerate(JOINTS):
        ax = axes[j][0]
        ln, = ax.plot(s["t"], s["tau_feedforward"][:, j], label="planned (feedforward)", **DESIRED_STYLE)
        ln.set_gid(f"tau_feedforward:{jn}")
        ln, = ax.plot(s["t"], s["tau"][:, j], color=JOINT_COLORS[jn], label="applied")
        ln.set_gid(f"tau:{jn}")
        if lim is not None:
            _limit(ax, lim["tau_min"][j], f"limit:tau_min:{jn}", "limits")
            _limit(ax, lim["tau_max"][j], f"limit:tau_max:{jn}")
        ax.set_ylabel(f"τ {jn} [N·m]")
    axes[0][0].legend(ncol=3, loc="upper right")
    axes[-1][0].set_xlabel("t [s]")
    axes[0][0].set_title("torques of the tracked plan")
    _title(fig, name, line)
    figs["tracking_torques"] = fig

    fig, ax = _figure(figsize=(6.5, 5.5))
    ax = ax[0][0]
    ax.plot(s["pose_desired"][:, 0], s["pose_desired"][:, 1], label="planned P", **DESIRED_STYLE)[0].set_gid("desired:xy")
    ax.plot(s["pose"][:, 0], s["pose"][:, 1], color="C3", label="tracked P")[0].set_gid("actual:xy")
    ax.plot(s["base_desired"][:, 0], s["base_desired"][:, 1], color="0.4", ls=":", lw=1.0, label="planned base M")
    ax.plot(s["base"][:, 0], s["base"][:, 1], color="C0", lw=1.0, label="tracked base M")[0].set_gid("path:base")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("top view")
    ax.legend()
    _title(fig, name, line)
    figs["tracking_loci"] = fig

    fig, axes = _figure(2, 1, sharex=True)
    axes[0][0].plot(s["t"], s["position_error"], color="C3")[0].set_gid("error:position")
    axes[1][0].plot(s["t"], s["heading_error"], color="C4")[0].set_gid("error:heading")
    axes[0][0].set_ylabel("position error [m]")
    axes[1][0].set_ylabel("heading error [rad]")
    axes[1][0].set_xlabel("t [s]")
    axes[0][0].set_title("end-effector tracking errors")
    _title(fig, name, line)
    figs["tracking_errors"] = fig
    return figs


# ---- cycloidal profile ---------------------------------------------------------------------

def profile_figures(result, limits=None, name="", source=None):
    prof = as_dict(result)
    src = source or name or "profile"
    samples = _field(prof, "samples", src)
    if not isinstance(samples, list) or len(samples) < 2:
        raise ResultError(f"{src}: samples", "expected a list of at least 2 samples")
    data = {k: [] for k in ("t", "q", "qd", "qdd", "tau")}
    for i, x in enumerate(samples):
        where = f"samples[{i}]"
        try:
            data["t"].append(_number(_field(x, "t", where), f"{where}.t"))
            for key in ("q", "qd", "qdd", "tau"):
                data[key].append(_vector(x, key, 5, where))
        except ResultError as e:
            raise ResultError(f"{src}: {e.source}", e.reason) from None
    a = {k: np.asarray(v, dtype=float) for k, v in data.items()}
    lim = _check_limits(limits) if limits is not None else None
    fig, axes = _figure(2, 2, sharex=True, figsize=(10, 6.5))
    for ax, key, label in ((axes[0][0], "q", "q [rad]"), (axes[0][1], "qd", "dq/dt [rad/s]"),
                           (axes[1][0], "qdd", "d²q/dt² [rad/s²]"), (axes[1][1], "tau", "τ [N·m]")):
        for j, jn in enumerate(JOINTS):
            ln, = ax.plot(a["t"], a[key][:, j], color=JOINT_COLORS[jn], label=jn)
            ln.set_gid(f"{key}:{jn}")
            if key == "tau" and lim is not None:
                for b in ("tau_min", "tau_max"):
                    ax.axhline(lim[b][j], color=JOINT_COLORS[jn], ls=":", lw=0.8).set_gid(f"limit:{b}:{jn}")
        ax.set_ylabel(label)
    axes[1][0].set_xlabel("t [s]")
    axes[1][1].set_xlabel("t [s]")
    axes[0][0].legend(ncol=5)
    line = "minimum-time cycloid"
    if isinstance(prof.get("duration"), (int, float)):
        line += f", T = {prof['duration']:.4g} s"
    b = prof.get("binding")
    if isinstance(b, dict):
        line += f" (binding: {b.get('joint')} {b.get('limit')})"
    _title(fig, name, line)
    return {"profile": fig}


# ---- any result ----------------------------------------------------------------------------

def figures(result, limits=None, samples=None, name="", kind=None, source=None):
    """{figure name: Figure} of any result (dict, object with to_dict(), or a file path).

    ``source`` names the input in error messages (default: the path, or ``name``)."""
    if isinstance(result, (str, os.PathLike)):
        source = source or os.fspath(result)
        kind, result, file_samples = load_result(os.fspath(result))
        samples = samples if samples is not None else file_samples
    d = as_dict(result)
    kind = kind or detect_kind(d, source or name or "result")
    if kind == "plan":
        return plan_figures(d, limits=limits, samples=samples, name=name, source=source)
    if kind == "pareto":
        return pareto_figures(d, name=name, source=source)
    if kind == "simulation":
        return simulation_figures(d, name=name, source=source)
    if kind == "profile":
        return profile_figures(d, limits=limits, name=name, source=source)
    if kind == "tracking":
        return tracking_figures(d, name=name, source=source)
    raise ResultError(name or "result", f"unknown kind '{kind}'")


FORMATS = ("png", "svg", "pdf")


def check_formats(formats):
    """The formats as a tuple: a sequence of names, or a comma-separated string ("png,svg")."""
    if isinstance(formats, str):
        formats = [f.strip() for f in formats.split(",") if f.strip()]
    if not isinstance(formats, (tuple, list)) or not formats:
        raise ResultError("formats", f"expected some of {', '.join(FORMATS)}, got {formats!r}")
    bad = [f for f in formats if f not in FORMATS]
    if bad:
        raise ResultError("formats", f"unknown format '{bad[0]}' ({', '.join(FORMATS)})")
    return tuple(formats)


def save_figures(figs, out_dir, name, formats=("png", "svg")):
    """Writes out_dir/<name>_<figure>.<format> for every figure, all or nothing; returns the paths."""
    formats = check_formats(formats)
    created = not os.path.isdir(out_dir)
    # The folders makedirs creates, deepest first: removed again (each only if empty) on failure.
    new_dirs = []
    d = os.path.abspath(out_dir)
    while created and not os.path.lexists(d) and d != os.path.dirname(d):
        new_dirs.append(d)
        d = os.path.dirname(d)
    try:
        os.makedirs(out_dir, exist_ok=True)
        tmp = tempfile.mkdtemp(prefix=".plot-", dir=out_dir)
    except OSError as e:
        for d in new_dirs:
            try:
                os.rmdir(d)
            except OSError:
                pass
        raise ResultError(f"--out {out_dir}", f"cannot create the folder: {e.strerror or e}") from None
    written = []
    kept = {}
    try:
        staged = []
        for fig_name, fig in figs.items():
            for fmt in formats:
                base = f"{name}_{fig_name}.{fmt}" if name else f"{fig_name}.{fmt}"
                path = os.path.join(tmp, base)
                with plt.rc_context(STYLE):
                    fig.savefig(path, format=fmt, metadata=_metadata(fmt))
                staged.append((path, os.path.join(out_dir, base)))
        # Every figure it replaces gets a second name in the staging folder first (a hard link,
        # else a copy), so that a rename failing part-way can put the earlier ones back.
        for i, (_, dst) in enumerate(staged):
            if os.path.lexists(dst):
                keep = os.path.join(tmp, f".old-{i}")
                try:
                    os.link(dst, keep)
                except OSError:
                    shutil.copy2(dst, keep)
                kept[dst] = keep
        for src, dst in staged:
            os.replace(src, dst)
            written.append(dst)
    except OSError as e:
        for p in written:
            if p in kept:
                try:
                    os.replace(kept[p], p)
                except OSError:
                    pass
            else:
                _remove(p)
        written = []
        raise ResultError(f"--out {out_dir}", f"cannot write the figures: {e.strerror or e}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        if created and not written:
            for d in new_dirs:
                try:
                    os.rmdir(d)
                except OSError:
                    pass
    return written


def _metadata(fmt):
    # No creation dates: the same result gives the same files.
    if fmt == "svg":
        return {"Date": None}
    if fmt == "png":
        return {"Software": None}
    return None


def _remove(path):
    try:
        os.remove(path)
    except OSError:
        pass


def close(figs):
    for fig in figs.values():
        plt.close(fig)


def plot(result, out_dir, name=None, limits=None, samples=None, formats=("png", "svg")):
    """Figures of a result (a file path, a dict or an object with to_dict()) written into out_dir.

    Returns the written paths. ``name`` prefixes the file names (default: the file's name without
    extension, or the kind of result)."""
    formats = check_formats(formats)
    if name is None:
        name = _default_name(result)
    figs = figures(result, limits=limits, samples=samples, name=name)
    try:
        return save_figures(figs, out_dir, name, formats)
    finally:
        close(figs)


def _default_name(result):
    if isinstance(result, (str, os.PathLike)):
        path = os.fspath(result)
        stem = os.path.splitext(os.path.basename(path))[0]
        # trajectory.json / pareto.json of `mpm plan|pareto --out DIR`: the folder names the case.
        if stem in ("trajectory", "samples", "knots", "tracking") and os.path.basename(os.path.dirname(os.path.abspath(path))):
            return os.path.basename(os.path.dirname(os.path.abspath(path)))
        return stem
    return detect_kind(as_dict(result))


# ---- robot limits --------------------------------------------------------------------------

def find_cli():
    """The mpm executable: $MPM_CLI, the one of this package's build tree or prefix, or PATH."""
    env = os.environ.get("MPM_CLI")
    if env:
        return env
    here = os.path.dirname(os.path.abspath(__file__))
    for rel in ("../../bin/mpm",            # <build>/python/mpmplan -> <build>/bin/mpm
                "../../../../bin/mpm"):     # <prefix>/lib/python3/dist-packages/mpmplan -> <prefix>/bin
        p = os.path.normpath(os.path.join(here, rel))
        if os.access(p, os.X_OK):
            return p
    return shutil.which("mpm")


def model_limits(model_json=None, robot=None):
    """The ``limits`` of a model JSON file (mpm model --json), or of ``mpm model [--robot FILE]``."""
    if model_json is not None:
        d = read_json(model_json)
        if not isinstance(d, dict) or not isinstance(d.get("limits"), dict):
            raise ResultError(model_json, "no 'limits' object (expected the output of mpm model --json)")
        try:
            _check_limits(d["limits"])
        except ResultError as e:
            raise ResultError(f"{model_json}: {e.source}", e.reason) from None
        return d["limits"]
    cli = find_cli()
    if cli is None:
        raise ResultError("limits", "the mpm executable was not found (set MPM_CLI) to read the robot's "
                                    "limits; or give --model MODEL.json (mpm model --json)")
    cmd = [cli, "model", "--json"] + (["--robot", robot] if robot else [])
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as e:
        raise ResultError(cli, f"cannot run: {e.strerror or e}") from None
    if r.returncode != 0:
        msg = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit code {r.returncode}"
        raise ResultError(robot or "limits", msg.replace("mpm: error: ", ""))
    return json.loads(r.stdout)["limits"]


# ---- command line --------------------------------------------------------------------------

def main(argv=None):
    prog = os.environ.get("MPM_PLOT_PROG", "mpmplan.plot")
    ap = argparse.ArgumentParser(
        prog=prog, description="Figures (PNG and SVG) of an mpm result file: a plan (trajectory.json, "
        "knots.csv, samples.csv), a Pareto front (pareto.json), a controller run (mpm simulate --json) "
        "or a cycloidal profile (mpm profile --json).")
    ap.add_argument("result", help="result file")
    ap.add_argument("--out", default=".", help="output folder (created if needed; default: .)")
    ap.add_argument("--name", help="file-name prefix (default: the result file's name, or its folder's for "
                                   "trajectory.json/samples.csv/knots.csv)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--model", help="model JSON (mpm model --json) whose limits are drawn (default: "
                                   "the embedded robot's, read through the mpm executable)")
    g.add_argument("--robot", help="robot YAML file whose limits are drawn (read through mpm model)")
    g.add_argument("--model-json", help=argparse.SUPPRESS)  # the model as text (mpm plot passes it)
    ap.add_argument("--format", default="png,svg", help="comma-separated formats (default: png,svg)")
    ap.add_argument("--json", action="store_true", help="print one JSON object: kind, files")
    args = ap.parse_args(argv)
    error_prefix = "mpm: error:" if prog.startswith("mpm") and prog != "mpmplan.plot" else f"{prog}: error:"
    try:
        formats = tuple(f.strip() for f in args.format.split(",") if f.strip())
        bad = [f for f in formats if f not in ("png", "svg", "pdf")]
        if bad or not formats:
            raise ResultError("--format", f"unknown format '{bad[0] if bad else args.format}' (png, svg, pdf)")
        kind, result, samples = load_result(args.result)
        limits = None
        if kind in ("plan", "profile"):
            if args.model_json is not None:
                limits = json.loads(args.model_json).get("limits")
            else:
                limits = model_limits(args.model, args.robot)
        name = args.name if args.name is not None else _default_name(args.result)
        figs = figures(result, limits=limits, samples=samples, name=name, kind=kind, source=args.result)
        try:
            paths = save_figures(figs, args.out, name, formats)
        finally:
            close(figs)
    except ResultError as e:
        print(f"{error_prefix} {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps({"kind": kind, "files": paths}, indent=2))
    else:
        for p in paths:
            print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
