"""One self-contained HTML report of the main job's results (figures inlined, no external
references): a table of the key numbers of each planning case, the Pareto front, the controller
runs, and every figure that mpmplan.plot made of them.

    python3 -m mpmplan.report OUT [--output OUT/report.html]

It reads the layout that scripts/main-job.sh writes (docs/figures.md):

    OUT/plan_<case>/trajectory.json     mpm plan --out OUT/plan_<case>
    OUT/pareto/pareto.json              mpm pareto --out OUT/pareto
    OUT/simulate_<scenario>.json        mpm simulate --scenario <scenario> --json
    OUT/condition_<rate>.json           mpm simulate --scenario hold --self-motion <rate> --json
    OUT/tracking_<case>/tracking.json   mpm simulate --trajectory ... --out OUT/tracking_<case>
    OUT/figures/<name>_<figure>.png     python3 -m mpmplan.plot ... --out OUT/figures --name <name>
    OUT/viewer.html                     mpm view (named, not linked: the report stays one file)

Numbers are copied from the result files, never recomputed; each table cell carries the exact
value in its data-value attribute. A result file that exists but cannot be read is an error
(exit 2, nothing written); a missing one shows as missing.
"""
import argparse
import base64
import glob
import html
import math
import os
import sys
import tempfile

from . import plot as _plot

THESIS_CASES = (
    ("min_time", "case 1: minimum time"),
    ("min_energy", "case 2: minimum energy"),
    ("time_energy", "case 3: time and energy 1:1"),
)
SCENARIOS = (("line", "linear locus (thesis Figs. 5.2, 5.3)"), ("parabola", "parabola-like locus (Figs. 5.4, 5.5)"))

CSS = """
body { font-family: sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.25em; margin-top: 2em; border-bottom: 1px solid #ccc; }
h3 { font-size: 1.05em; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.3em 0.6em; text-align: right; }
th { background: #eee; } td.text { text-align: left; }
tr.bad td { background: #fde8e8; }
.figs { display: grid; grid-template-columns: 1fr 1fr; gap: 0.8em; }
figure { margin: 0; } figure img { width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #555; }
.missing { color: #a00; } code { background: #f4f4f4; padding: 0 0.2em; }
"""


class Cell:
    """A table cell: the exact value (data-value) and its display."""

    def __init__(self, value, fmt="{:.6g}"):
        self.value = value
        self.fmt = fmt

    def html(self):
        v = self.value
        if v is None:
            return '<td class="text">–</td>'
        if isinstance(v, bool) or isinstance(v, str):
            return f'<td class="text">{html.escape(str(v))}</td>'
        if isinstance(v, (int, float)):
            shown = self.fmt.format(v) if math.isfinite(v) else str(v)
            return f'<td data-value="{v!r}">{html.escape(shown)}</td>'
        return f'<td class="text">{html.escape(str(v))}</td>'


def _table(header, rows, bad=()):
    out = ["<table>", "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>"]
    for i, row in enumerate(rows):
        cls = ' class="bad"' if i in bad else ""
        out.append(f"<tr{cls}>" + "".join(c.html() if isinstance(c, Cell) else Cell(c).html() for c in row) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _get(d, *keys):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


def _fmt(v, spec):
    return format(v, spec) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def _load(path):
    """The JSON of a result file, None when it does not exist; ResultError when it is unreadable."""
    if not os.path.exists(path):
        return None
    d = _plot.read_json(path)
    if not isinstance(d, dict):
        raise _plot.ResultError(path, "expected a JSON object")
    return d


def _image(path, caption):
    if not os.path.exists(path):
        return f'<p class="missing">figure missing: <code>{html.escape(os.path.basename(path))}</code></p>'
    with open(path, "rb") as f:
        data = base64.b64encode(f.read()).decode("ascii")
    cap = html.escape(caption)
    return (f'<figure><img alt="{cap}" src="data:image/png;base64,{data}">'
            f"<figcaption>{cap} (<code>{html.escape(os.path.basename(path))}</code>)</figcaption></figure>")


def _figures(fig_dir, name, figure_names):
    return '<div class="figs">' + "\n".join(_image(os.path.join(fig_dir, f"{name}_{f}.png"), _plot.CAPTIONS.get(f, f)) for f in figure_names) + "</div>"


def plan_cases(out):
    """(name, title, path) of the plans under OUT: the thesis's three cases first, then others."""
    cases = [(f"plan_{c}", title, os.path.join(out, f"plan_{c}", "trajectory.json")) for c, title in THESIS_CASES]
    known = {c[0] for c in cases}
    for path in sorted(glob.glob(os.path.join(out, "plan_*", "trajectory.json"))):
        name = os.path.basename(os.path.dirname(path))
        if name not in known:
            cases.append((name, name, path))
    return cases


def plan_row(title, plan):
    if plan is None:
        return [title, "no result", None, None, None, None, None, None, None]
    knots = plan.get("knots")
    return [title, str(plan.get("status")), Cell(_get(plan, "duration")), Cell(_get(plan, "objective", "energy")),
            Cell(_get(plan, "objective", "total")), Cell(_get(plan, "max_violation"), "{:.2e}"),
            Cell(_get(plan, "solve_time_ms"), "{:.1f}"),
            f"{_get(plan, 'iterations', 'outer')} / {_get(plan, 'iterations', 'inner')}",
            Cell(len(knots) - 1 if isinstance(knots, list) and knots else None, "{:d}")]


PLAN_HEADER = ("case", "status", "duration T [s]", "energy term ∫τᵀUτ dt [N²·m²·s]", "objective", "max violation",
               "solve time [ms]", "iterations outer / inner", "N")


def build(out, output=None):
    """Writes the report (default OUT/report.html) atomically; returns (path, summary lines)."""
    if not os.path.isdir(out):
        raise _plot.ResultError(out, "no such folder (run scripts/main-job.sh first)")
    output = output or os.path.join(out, "report.html")
    fig_dir = os.path.join(out, "figures")
    summary = []
    body = []

    model = _load(os.path.join(out, "model.json"))
    body.append("<h1>mpmplan: the thesis's planning cases, Pareto front and controller scenarios</h1>")
    body.append("<p>Mobile parallel manipulator (3-RRPaR Delta on a two-wheeled base), "
                + ("the embedded thesis robot" if model is not None else "robot unknown (no model.json)")
                + ". Start q = [0, 0, 1.3, 0.8, 1.4], target q = [1, 0.8, 1.1, 1.2, 1.1] (thesis Sec. 7.5). "
                  "Every number below is read from the result files next to this report.</p>")

    # Planning cases.
    rows, bad, sections = [], [], []
    for name, title, path in plan_cases(out):
        plan = _load(path)
        if plan is not None and "knots" not in plan:
            raise _plot.ResultError(path, "not a plan result (no 'knots')")
        rows.append(plan_row(title, plan))
        status = None if plan is None else plan.get("status")
        if status != "converged":
            bad.append(len(rows) - 1)
        summary.append(f"{title}: " + ("no result" if plan is None else
                       f"{status}, T = {_fmt(plan.get('duration'), '.4g')} s, "
                       f"energy term {_fmt(_get(plan, 'objective', 'energy'), '.4g')}, "
                       f"max violation {_fmt(plan.get('max_violation'), '.2e')}, "
                       f"{_fmt(plan.get('solve_time_ms'), '.0f')} ms"))
        rel = os.path.relpath(path, out)
        sec = [f'<h3 id="{html.escape(name)}">{html.escape(title)}</h3>',
               f"<p>Result: <code>{html.escape(rel)}</code>" + ("" if plan is None else
               f", status <b>{html.escape(str(status))}</b>" + (f" ({html.escape(plan['message'])})" if plan.get("message") else ""))
               + "</p>"]
        if plan is not None:
            sec.append(_figures(fig_dir, name, _plot.PLAN_FIGURES))
        sections.append("\n".join(sec))
    body.append("<h2>Planning cases (thesis Sec. 7.5)</h2>")
    body.append("<p>Offline planner (<code>mpm plan</code>, the task files <code>examples/tasks/thesis_*.yaml</code>). "
                "The energy term is the cost's ∫τᵀUτ dt with the case's weight U (0 for case 1, I for case 2, "
                "I/E* for case 3); the objective is the whole cost. A row in red did not converge: its status "
                "says why, and its trajectory is shown as the solver left it.</p>")
    body.append(_table(PLAN_HEADER, rows, bad))
    body.extend(sections)

    # The planner's warm start.
    prof = _load(os.path.join(out, "profile.json"))
    if prof is not None:
        body.append("<h3>The warm start: minimum-time cycloidal profile</h3>")
        body.append(f"<p>Duration {_fmt(prof.get('duration'), '.6g')} s, binding: "
                    f"{html.escape(str(_get(prof, 'binding', 'joint')))} {html.escape(str(_get(prof, 'binding', 'limit')))}"
                    f" (<code>profile.json</code>).</p>")
        body.append(_figures(fig_dir, "profile", _plot.PROFILE_FIGURES))

    # Pareto front.
    path = os.path.join(out, "pareto", "pareto.json")
    front = _load(path)
    body.append("<h2>Time-energy Pareto front</h2>")
    if front is None:
        body.append('<p class="missing">no result (<code>pareto/pareto.json</code>)</p>')
    else:
        pts = front.get("points")
        if not isinstance(pts, list):
            raise _plot.ResultError(path, "not a Pareto front (no 'points' list)")
        body.append(f"<p>T* = {_fmt(front.get('min_time'), '.6g')} s (minimum time), "
                    f"E* = {_fmt(front.get('min_energy'), '.6g')} "
                    "N²·m²·s (minimum energy); each point minimises α T/T* + (1 − α) E/E*.</p>")
        prow = [[Cell(_get(p, "weight_time"), "{:.3f}"), Cell(_get(p, "duration")), Cell(_get(p, "energy")),
                 Cell(_get(p, "max_violation"), "{:.2e}"), str(_get(p, "status"))] for p in pts]
        body.append(_table(("α (time weight)", "duration T [s]", "energy [N²·m²·s]", "max violation", "status"), prow,
                           [i for i, p in enumerate(pts) if _get(p, "status") != "converged"]))
        body.append(_figures(fig_dir, "pareto", _plot.PARETO_FIGURES))
        conv = sum(1 for p in pts if _get(p, "status") == "converged")
        summary.append(f"Pareto front: {len(pts)} points, {conv} converged")

    # Controller.
    body.append("<h2>Task-space controller (thesis Sec. 5.3.2)</h2>")
    srows, sfigs = [], []
    for scen, title in SCENARIOS:
        sim = _load(os.path.join(out, f"simulate_{scen}.json"))
        if sim is None:
            srows.append([title, None, None, None, None, "no result"])
            continue
        srows.append([title, Cell(sim.get("max_position_error"), "{:.3e}"), Cell(sim.get("final_position_error"), "{:.3e}"),
                      Cell(sim.get("final_heading_error"), "{:.3e}"), Cell(sim.get("max_condition_number"), "{:.4g}"),
                      "held" if sim.get("joint_limits_ok") else "violated"])
        summary.append(f"controller, {scen}: max position error {_fmt(sim.get('max_position_error'), '.3e')} m, "
                       f"final {_fmt(sim.get('final_position_error'), '.3e')} m")
        sfigs.append(f"<h3>{html.escape(title)}</h3>" + _figures(fig_dir, f"simulate_{scen}", _plot.SIMULATION_FIGURES))
    body.append(_table(("scenario", "max position error [m]", "final position error [m]", "final heading error [rad]",
                        "max cond(J)", "joint limits"), srows))
    body.extend(sfigs)
    cond = sorted(glob.glob(os.path.join(out, "condition_*.json")))
    if cond:
        body.append("<h3>Self-motion and the condition number (Figs. 5.6, 5.7)</h3>")
        crow, cfigs = [], []
        for p in cond:
            sim = _load(p)
            crow.append([Cell(sim.get("self_motion_rate"), "{:g}"), Cell(sim.get("max_condition_number"), "{:.4g}"),
                         Cell(sim.get("final_condition_number"), "{:.4g}"), Cell(sim.get("max_position_error"), "{:.3e}")])
            cfigs.append(_figures(fig_dir, os.path.splitext(os.path.basename(p))[0], _plot.HOLD_FIGURES))
        body.append(_table(("self-motion rate [rad/s]", "max cond(J)", "final cond(J)", "max position error [m]"), crow))
        body.extend(cfigs)

    # A plan tracked by the closed-loop simulator (mpm simulate --trajectory).
    tracked = sorted(glob.glob(os.path.join(out, "tracking_*", "tracking.json")))
    if tracked:
        body.append("<h2>A plan, tracked by the closed-loop simulator</h2>")
        for p in tracked:
            tr = _load(p)
            name = os.path.basename(os.path.dirname(p))
            if _plot.detect_kind(tr, p) != "tracking":
                raise _plot.ResultError(p, "not a result of mpm simulate --trajectory")
            excess = tr.get("max_torque_excess")
            excess = max(excess) if isinstance(excess, list) and excess and all(
                isinstance(x, (int, float)) for x in excess) else None
            body.append(f"<p>Result: <code>{html.escape(os.path.relpath(p, out))}</code>, the plan "
                        f"<code>{html.escape(str(tr.get('trajectory')))}</code> (status "
                        f"{html.escape(str(tr.get('plan_status')))}) tracked with computed torque, the planned "
                        "torques as feedforward.</p>")
            body.append(_table(("max position error [m]", "final position error [m]", "max joint error [rad]",
                                "max torque excess [N·m]", "torque limits"),
                               [[Cell(tr.get("max_position_error"), "{:.3e}"), Cell(tr.get("final_position_error"), "{:.3e}"),
                                 Cell(tr.get("max_joint_error"), "{:.3e}"), Cell(excess, "{:.3g}"),
                                 "exceeded" if tr.get("torque_limits_exceeded") else "held"]]))
            summary.append(f"{name}: max position error {_fmt(tr.get('max_position_error'), '.3e')} m, "
                           f"max torque excess {_fmt(excess, '.3g')} N·m")
            body.append(_figures(fig_dir, name, _plot.TRACKING_FIGURES))
    if os.path.exists(os.path.join(out, "viewer.html")):
        body.append("<h2>3D viewer</h2><p>The robot along case 3, animated: open <code>viewer.html</code> "
                    "(next to this report) in a browser.</p>")

    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<title>mpmplan report</title><style>" + CSS + "</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")
    _write_atomic(output, page)
    return output, summary


def _write_atomic(path, text):
    d = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=".report-", suffix=".tmp", dir=d)
    except OSError as e:
        raise _plot.ResultError(f"--output {path}", f"cannot write: {e.strerror or e}") from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private; the report is an ordinary file
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except OSError as e:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise _plot.ResultError(f"--output {path}", f"cannot write: {e.strerror or e}") from None


def main(argv=None):
    ap = argparse.ArgumentParser(prog="mpmplan.report", description="One self-contained HTML report of the main job's results.")
    ap.add_argument("out", help="the main job's output folder (out/)")
    ap.add_argument("--output", help="report file (default: OUT/report.html)")
    args = ap.parse_args(argv)
    try:
        path, summary = build(args.out, args.output)
    except _plot.ResultError as e:
        print(f"mpmplan.report: error: {e}", file=sys.stderr)
        return 2
    for line in summary:
        print(line)
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
