"""The main job's report (mpmplan.report): one self-contained HTML file (no external references,
figures inlined), whose table numbers equal the result files', a non-converged plan shown with
its status, a missing case shown as missing, bad input refused without writing."""
import base64
import html.parser
import json
import os
import shutil
import subprocess

import pytest

from mpmplan import plot as mp
from mpmplan import report

from test_plot import is_png, mpm  # noqa: F401  (the same CLI helpers)


class Page(html.parser.HTMLParser):
    """Tags, attributes and table rows of a page."""

    def __init__(self):
        super().__init__()
        self.tags = []  # (tag, attrs)
        self.rows = []  # rows of <td>/<th>: (text, data-value or None)
        self._cell = None

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th"):
            self._cell = ["", dict(attrs).get("data-value")]

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append((self._cell[0].strip(), self._cell[1]))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell[0] += data


def parse(path):
    p = Page()
    with open(path, encoding="utf-8") as f:
        p.feed(f.read())
    return p


@pytest.fixture(scope="module")
def out(tmp_path_factory, source_dir):
    """A small main-job folder: cases 1 and 3 at N = 10, case 2 not converged (capped at one
    iteration), a Pareto front, the line scenario, one self-motion run, and their figures."""
    d = tmp_path_factory.mktemp("report") / "out"
    d.mkdir()
    tasks = source_dir / "examples" / "tasks"
    for case in ("min_time", "time_energy"):
        r = mpm("plan", tasks / f"thesis_{case}.yaml", "--N", 10, "--out", d / f"plan_{case}", check=False)
        assert r.returncode in (0, 1), r.stderr
    capped = d / "capped.yaml"
    capped.write_text((tasks / "thesis_min_energy.yaml").read_text() + "\nsolver: {max_iterations: 1}\n")
    r = mpm("plan", capped, "--N", 10, "--out", d / "plan_min_energy", check=False)
    assert r.returncode == 1, r.stderr  # not converged: the report must still show it
    r = mpm("pareto", "--N", 10, "--points", 3, "--out", d / "pareto", check=False)
    assert r.returncode in (0, 1), r.stderr
    (d / "simulate_line.json").write_text(mpm("simulate", "--scenario", "line", "--duration", 1, "--json").stdout)
    (d / "condition_0.001.json").write_text(mpm("simulate", "--scenario", "hold", "--self-motion", 0.001,
                                                "--joint-limit-gain", 0, "--duration", 1, "--json").stdout)
    (d / "model.json").write_text(mpm("model", "--json").stdout)
    limits = json.loads((d / "model.json").read_text())["limits"]
    figs = d / "figures"
    for case in ("min_time", "min_energy", "time_energy"):
        mp.plot(str(d / f"plan_{case}" / "trajectory.json"), str(figs), name=f"plan_{case}", limits=limits,
                formats=("png",))
    mp.plot(str(d / "pareto" / "pareto.json"), str(figs), name="pareto", formats=("png",))
    mp.plot(str(d / "simulate_line.json"), str(figs), name="simulate_line", formats=("png",))
    mp.plot(str(d / "condition_0.001.json"), str(figs), name="condition_0.001", formats=("png",))
    path, summary = report.build(str(d))
    assert path == str(d / "report.html")
    return d


def test_report_is_self_contained(out):
    text = (out / "report.html").read_text()
    page = parse(out / "report.html")
    assert "http://" not in text and "https://" not in text
    for tag, attrs in page.tags:
        assert tag not in ("script", "link", "iframe", "object", "embed"), tag
        assert "href" not in attrs, attrs  # not even relative links: the report is one file
        if "src" in attrs:
            assert tag == "img" and attrs["src"].startswith("data:image/png;base64,"), attrs["src"][:60]
    imgs = [a["src"] for t, a in page.tags if t == "img"]
    # 3 plans x 6 + Pareto 1 + line 3 + self-motion 2
    assert len(imgs) == 3 * len(mp.PLAN_FIGURES) + 1 + len(mp.SIMULATION_FIGURES) + len(mp.HOLD_FIGURES)
    for src in imgs:
        data = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
    # The inlined images are the figure files.
    with open(out / "figures" / "plan_time_energy_torques.png", "rb") as f:
        assert base64.b64encode(f.read()).decode() in text


def rows_by_first_cell(page):
    return {r[0][0]: r for r in page.rows if r and r[0][1] is None and len(r) > 1}


def test_plan_table_numbers_equal_the_result_files(out):
    rows = rows_by_first_cell(parse(out / "report.html"))
    header = next(r for r in parse(out / "report.html").rows if r and r[0][0] == "case")
    col = {h[0]: i for i, h in enumerate(header)}
    for case, title in report.THESIS_CASES:
        plan = json.loads((out / f"plan_{case}" / "trajectory.json").read_text())
        row = rows[title]
        assert row[col["status"]][0] == plan["status"]
        # (column, value in the file, what the display may round away: 6 digits, 3 digits, 0.05 ms)
        for name, value, rel, abs_ in (("duration T [s]", plan["duration"], 1e-5, 0),
                                       ("energy term ∫τᵀUτ dt [N²·m²·s]", plan["objective"]["energy"], 1e-5, 0),
                                       ("objective", plan["objective"]["total"], 1e-5, 0),
                                       ("max violation", plan["max_violation"], 5e-3, 0),
                                       ("solve time [ms]", plan["solve_time_ms"], 0, 0.05)):
            text, exact = row[col[name]]
            assert float(exact) == value, (case, name)  # the exact value, in data-value
            assert abs(float(text) - value) <= rel * abs(value) + abs_ + 1e-300, (case, name, text)  # as shown
        assert int(row[col["N"]][0]) == len(plan["knots"]) - 1


def test_non_converged_plan_is_shown_with_its_status(out):
    plan = json.loads((out / "plan_min_energy" / "trajectory.json").read_text())
    assert plan["status"] != "converged"
    text = (out / "report.html").read_text()
    assert f'<tr class="bad"><td class="text">case 2: minimum energy</td><td class="text">{plan["status"]}</td>' in text
    assert '<tr class="bad"><td class="text">case 1' not in text


def test_pareto_and_controller_tables_equal_the_result_files(out):
    page = parse(out / "report.html")
    front = json.loads((out / "pareto" / "pareto.json").read_text())
    prow = [r for r in page.rows if len(r) == 5 and r[0][1] is not None]
    assert len(prow) == len(front["points"])
    for r, p in zip(prow, front["points"]):
        assert [float(r[i][1]) for i in range(4)] == [p["weight_time"], p["duration"], p["energy"], p["max_violation"]]
        assert r[4][0] == p["status"]
    sim = json.loads((out / "simulate_line.json").read_text())
    row = rows_by_first_cell(page)[report.SCENARIOS[0][1]]
    assert [float(row[i][1]) for i in range(1, 5)] == [sim["max_position_error"], sim["final_position_error"],
                                                       sim["final_heading_error"], sim["max_condition_number"]]
    assert rows_by_first_cell(page)[report.SCENARIOS[1][1]][-1][0] == "no result"


def test_missing_case_and_missing_figure(out, tmp_path):
    d = tmp_path / "out"
    shutil.copytree(out, d)
    shutil.rmtree(d / "plan_min_time")
    os.remove(d / "figures" / "plan_time_energy_periods.png")
    path, summary = report.build(str(d))
    text = open(path, encoding="utf-8").read()
    assert '<td class="text">case 1: minimum time</td><td class="text">no result</td>' in text
    assert "figure missing: <code>plan_time_energy_periods.png</code>" in text
    assert "case 1: minimum time: no result" in summary


def test_bad_input_writes_nothing(out, tmp_path):
    d = tmp_path / "out"
    shutil.copytree(out, d)
    before = (d / "report.html").read_bytes()
    traj = d / "plan_time_energy" / "trajectory.json"
    traj.write_text(traj.read_text()[:500])  # truncated
    r = subprocess.run(["/usr/bin/python3", "-m", "mpmplan.report", str(d)], capture_output=True, text=True,
                       env=dict(os.environ))
    assert r.returncode == 2
    assert str(traj) in r.stderr and "invalid JSON" in r.stderr, r.stderr
    assert (d / "report.html").read_bytes() == before  # the old report is untouched
    assert not [f for f in os.listdir(d) if f.startswith(".report-")]
    assert report.main([str(tmp_path / "nothing_here")]) == 2
    (d / "pareto" / "pareto.json").write_text(json.dumps({"min_time": 1}))
    traj.write_text((out / "plan_time_energy" / "trajectory.json").read_text())
    with pytest.raises(mp.ResultError, match="pareto.json: not a Pareto front"):
        report.build(str(d))
