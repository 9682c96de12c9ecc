#!/usr/bin/python3
"""End-to-end test of `mpm view` in headless Chromium (registered in ctest as viewer_page).

Plans a small real task (`mpm plan --N 10`), writes the viewer page, opens it from file:// with
the network blocked and checks: no JavaScript or console errors, a screenshot that is not blank,
and that the platform position the page shows at `#t=...` equals the trajectory's, taken from
`mpm plan`'s samples.csv and from `mpm fk` at the sampled joints and base pose (1e-6 m).
"""
import argparse
import csv
import html
import json
import os
import re
import subprocess
import sys
import tempfile

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402

TOL = 1e-6
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, flush=True)
    return cond


def run(cmd, timeout=120, ok=(0,)):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if p.returncode not in ok:
        sys.exit(f"command failed ({p.returncode}): {' '.join(cmd)}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}")
    return p


def chromium(args, url, chrome, timeout=90):
    """Runs headless Chromium on url; returns (stdout, stderr). Network is blocked: the page must
    work offline from file://."""
    base = [chrome, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
            "--host-resolver-rules=MAP * ~NOTFOUND", "--enable-logging=stderr", "--v=0",
            "--virtual-time-budget=3000", "--window-size=1200,800"]
    with tempfile.TemporaryDirectory(prefix="mpm-viewer-chrome-") as profile:
        p = subprocess.run(["timeout", str(timeout)] + base + [f"--user-data-dir={profile}"] + args + [url],
                           capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"chromium failed ({p.returncode}) on {url}\nstderr tail:\n{p.stderr[-3000:]}")
    return p.stdout, p.stderr


def console_errors(stderr):
    """Console messages of the page that are errors (uncaught exceptions, console.error)."""
    bad = []
    for line in stderr.splitlines():
        if "CONSOLE" in line and re.search(r"Uncaught|Error|error", line):
            bad.append(line)
    return bad


def element(dom, ident):
    """(attributes, text) of the element with id=ident in the dumped DOM."""
    m = re.search(r'<(\w+)([^>]*\bid="' + re.escape(ident) + r'"[^>]*)>(.*?)</\1>', dom, re.S)
    if not m:
        return None, None
    attrs = {k: html.unescape(v) for k, v in re.findall(r'([\w-]+)="([^"]*)"', m.group(2))}
    return attrs, html.unescape(m.group(3))


def number(attrs, key):
    """attrs[key] as a float; NaN when the page did not fill it in."""
    try:
        return float((attrs or {}).get(key, ""))
    except ValueError:
        return float("nan")


def read_samples(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: float(v) for k, v in r.items()} for r in rows]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mpm", required=True)
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    a = ap.parse_args()
    if not os.access(a.chromium, os.X_OK):
        sys.exit(f"{a.chromium}: Chromium not found (apt install chromium): this test needs it")

    with tempfile.TemporaryDirectory(prefix="mpm-viewer-test-") as tmp:
        plan_dir = os.path.join(tmp, "plan")
        # A small real plan: the thesis's case 3 with N = 10 (exit 1 only if it did not converge).
        run([a.mpm, "plan", "--N", "10", "--out", plan_dir, "--json"], ok=(0, 1))
        result_path = os.path.join(plan_dir, "trajectory.json")
        with open(result_path) as f:
            result = json.load(f)
        T = result["duration"]
        check(T > 0.8, f"the plan lasts {T} s (the test needs at least 0.8 s)")

        page = os.path.join(tmp, "view.html")
        out = run([a.mpm, "view", result_path, "--out", page, "--json"])
        info = json.loads(out.stdout)
        check(info["out"] == page, "view --json names the page")
        check(info["knots"] == len(result["knots"]), "one knot marker per knot")
        check(info["frames"] == int(np.floor(T * 60 + 1e-9)) + 1 + (0 if abs(T * 60 - round(T * 60)) < 1e-9 else 1),
              f"frames at 60 Hz plus the end: {info['frames']}")
        text = open(page, encoding="utf-8").read()
        check(re.search(r'<script[^>]*\bsrc=', text) is None, "no external script: three.js is inlined")
        check(re.search(r'(src|href)="https?:', text) is None, "no network reference")
        check("REVISION" in text, "three.js is in the page")

        samples = read_samples(os.path.join(plan_dir, "samples.csv"))
        url = "file://" + page

        # Times on both grids (1/60 s frames, 1/1000 s samples), and the end.
        for t_text, t in (("0.5", 0.5), ("0.75", 0.75), (repr(T), T)):
            dom, err = chromium(["--dump-dom"], f"{url}#t={t_text}", a.chromium)
            check(not console_errors(err), f"#t={t_text}: console errors: {console_errors(err)[:3]}")
            attrs, txt = element(dom, "errors")
            check(attrs is not None and txt.strip() == "", f"#t={t_text}: page errors: {txt!r}")
            _, status = element(dom, "status")
            check(status == "ready", f"#t={t_text}: page status {status!r} (expected 'ready')")
            tattrs, _ = element(dom, "time")
            check(abs(number(tattrs, "data-t") - t) < 1e-12,
                  f"#t={t_text}: the page shows t = {tattrs and tattrs.get('data-t')}")
            pattrs, ptxt = element(dom, "platform-world")
            shown = np.array([number(pattrs, "data-" + k) for k in "xyz"])
            if t == T:
                expected = np.array(result["knots"][-1]["pose"][:3])
                source = "the last knot's pose"
            else:
                row = min(samples, key=lambda r: abs(r["t"] - t))
                check(abs(row["t"] - t) < 1e-12, f"samples.csv has t = {t}")
                expected = np.array([row["x"], row["y"], row["z"]])
                source = "samples.csv"
                # The same point from mpm fk at the sampled joints and base pose.
                q = [repr(row[c]) for c in ("q_thL", "q_thR", "q_th1", "q_th2", "q_th3")]
                base = [repr(row[c]) for c in ("x_m", "y_m", "phi_m")]
                fk = json.loads(run([a.mpm, "fk", "--joints", *q, "--base", *base, "--json"]).stdout)
                fk_p = np.array(fk["pose"][:3])
                check(np.abs(shown - fk_p).max() < TOL,
                      f"#t={t_text}: page P {shown} vs mpm fk {fk_p} (diff {np.abs(shown - fk_p).max():.2e})")
            diff = np.abs(shown - expected).max()
            check(diff < TOL, f"#t={t_text}: page P {shown} vs {source} {expected} (diff {diff:.2e})")
            # The text readout shows the same numbers (6 decimals).
            check(all(f"{v:.6f}" in (ptxt or "") for v in shown), f"#t={t_text}: readout text {ptxt!r}")
            print(f"#t={t_text}: P = {shown.tolist()}, {source} differs by {diff:.1e} m", flush=True)

        # A screenshot: WebGL drew the scene (not a single colour, the robot visible).
        png = os.path.join(tmp, "shot.png")
        _, err = chromium([f"--screenshot={png}"], f"{url}#t=0.5", a.chromium)
        check(not console_errors(err), f"screenshot run: console errors: {console_errors(err)[:3]}")
        img = mpimg.imread(png)[..., :3]
        h, w = img.shape[:2]
        check((w, h) == (1200, 800), f"screenshot size {w}x{h}")
        colours = np.unique((img.reshape(-1, 3) * 255).round().astype(np.uint8), axis=0)
        check(len(colours) > 50, f"screenshot has {len(colours)} colours (blank page?)")
        # The 3D view between the panels: pixels that differ from the page background.
        bg = np.array([0xF4, 0xF5, 0xF7]) / 255.0
        view = img[int(0.45 * h):int(0.85 * h), int(0.4 * w):w]
        drawn = np.mean(np.abs(view - bg).max(axis=2) > 0.08)
        check(drawn > 0.01, f"3D view: {100 * drawn:.2f} % of pixels drawn (nothing rendered?)")
        print(f"screenshot: {len(colours)} colours, {100 * drawn:.1f} % of the view drawn", flush=True)

    if failures:
        print(f"{len(failures)} check(s) failed", flush=True)
        return 1
    print("viewer page: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
