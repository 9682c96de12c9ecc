#!/usr/bin/env python3
"""Figures of the main job: the cycloidal profile with its torques, the planned trajectories of
the thesis's three cases (joints, torques with limits, sampling periods, paths) and the Pareto
front, and the thesis's controller scenarios (loci, tracking errors, condition number). Reads
the JSON that `mpm profile/plan/pareto/simulate --json` wrote into OUT and writes PNGs next to
them."""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

NAMES = ["thL", "thR", "th1", "th2", "th3"]


def load(path):
    with open(path) as f:
        return json.load(f)


def save(fig, path):
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    os.replace(tmp, path)
    plt.close(fig)


def plot_profile(out):
    prof = load(os.path.join(out, "profile.json"))
    t = [s["t"] for s in prof["samples"]]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for key, ax, unit in [("q", axes[0][0], "rad"), ("qd", axes[0][1], "rad/s"),
                          ("qdd", axes[1][0], "rad/s²"), ("tau", axes[1][1], "N·m")]:
        for j in range(5):
            ax.plot(t, [s[key][j] for s in prof["samples"]], label=NAMES[j])
        ax.set_ylabel(f"{key} [{unit}]")
        ax.grid(alpha=0.3)
    axes[1][0].set_xlabel("t [s]")
    axes[1][1].set_xlabel("t [s]")
    axes[0][0].legend(ncol=5, fontsize=8)
    b = prof["binding"]
    fig.suptitle(f"Minimum-time cycloid: T = {prof['duration']:.6f} s "
                 f"(binding: {b['joint']} {b['limit']})")
    save(fig, os.path.join(out, "profile.png"))


def plot_plan(out, case, limits):
    path = os.path.join(out, f"plan_{case}.json")
    if not os.path.exists(path):
        return
    plan = load(path)
    knots = plan["knots"]
    t = [k["t"] for k in knots]
    fig, axes = plt.subplots(2, 3, figsize=(15, 7.5))
    for key, ax, unit in [("q", axes[0][0], "rad"), ("qd", axes[0][1], "rad/s"),
                          ("tau", axes[0][2], "N·m")]:
        for j in range(5):
            line, = ax.plot(t, [k[key][j] for k in knots], ".-", ms=3, label=NAMES[j])
            if key == "tau":
                for lim in ("tau_min", "tau_max"):
                    ax.axhline(limits[lim][j], color=line.get_color(), ls=":", lw=0.8)
        ax.set_ylabel(f"{key} [{unit}]")
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    axes[0][0].legend(ncol=5, fontsize=8)
    ax = axes[1][0]
    ax.step(t[:-1], [k["h"] for k in knots[:-1]], where="post")
    ax.set_ylabel("h_k [s]")
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    ax = axes[1][1]
    ax.plot([k["base"][0] for k in knots], [k["base"][1] for k in knots], ".-", label="base M")
    ax.plot([k["pose"][0] for k in knots], [k["pose"][1] for k in knots], ".-", label="end-effector P")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.axis("equal")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("top view")
    ax = axes[1][2]
    for i, name in enumerate(["x", "y", "z"]):
        ax.plot(t, [k["pose"][i] for k in knots], label=name)
    ax.set_ylabel("end-effector [m]")
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    o = plan["objective"]
    fig.suptitle(f"Plan {case}: {plan['status']}, T = {plan['duration']:.4f} s, "
                 f"energy term {o['energy']:.4f}, max violation {plan['max_violation']:.2e}, "
                 f"{plan['solve_time_ms']:.0f} ms")
    save(fig, os.path.join(out, f"plan_{case}.png"))


def plot_pareto(out):
    path = os.path.join(out, "pareto.json")
    if not os.path.exists(path):
        return
    pts = load(path)["points"]
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot([p["duration"] for p in pts], [p["energy"] for p in pts], "o-")
    for p in pts:
        ax.annotate(f"α={p['weight_time']:.2f}", (p["duration"], p["energy"]), fontsize=7)
    ax.set_xlabel("duration T [s]")
    ax.set_ylabel("energy Σ τᵀτ h [N²m²s]")
    ax.grid(alpha=0.3)
    ax.set_title("Time–energy Pareto front")
    save(fig, os.path.join(out, "pareto.png"))


def plot_simulation(out, name):
    sim = load(os.path.join(out, f"simulate_{name}.json"))
    s = sim["samples"]
    t = [x["t"] for x in s]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    ax = axes[0]
    ax.plot([x["pose_desired"][0] for x in s], [x["pose_desired"][1] for x in s], "k--", label="desired P")
    ax.plot([x["pose"][0] for x in s], [x["pose"][1] for x in s], label="controlled P")
    ax.plot([x["base"][0] for x in s], [x["base"][1] for x in s], label="base M")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.axis("equal")
    ax.legend(fontsize=8)
    ax.set_title(f"{name}: loci (cf. thesis Fig. 5.2/5.4)")
    ax = axes[1]
    ax.semilogy(t, [max(x["position_error"], 1e-17) for x in s], label="|P_d − P| [m]")
    ax.semilogy(t, [max(abs(x["heading_error"]), 1e-17) for x in s], label="|φ_d − φ| [rad]")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("tracking errors (cf. Fig. 5.3/5.5)")
    ax = axes[2]
    ax.plot(t, [x["condition_number"] for x in s])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("cond(J)")
    ax.grid(alpha=0.3)
    ax.set_title("condition number of J")
    save(fig, os.path.join(out, f"simulate_{name}.png"))


def plot_condition(out):
    fig, ax = plt.subplots(figsize=(7, 4))
    for rate in ["0.001", "0.0001"]:
        path = os.path.join(out, f"condition_{rate}.json")
        if not os.path.exists(path):
            continue
        s = load(path)["samples"]
        ax.plot([x["t"] for x in s], [x["condition_number"] for x in s], label=f"q̇_s = {rate}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("cond(J)")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("Self-motion and conditioning (cf. thesis Fig. 5.6/5.7)")
    save(fig, os.path.join(out, "condition_number.png"))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "out"
    plot_profile(out)
    model_path = os.path.join(out, "model.json")
    if os.path.exists(model_path):
        limits = load(model_path)["limits"]
        for case in ["min_time", "min_energy", "time_energy"]:
            plot_plan(out, case, limits)
    plot_pareto(out)
    for name in ["line", "parabola"]:
        plot_simulation(out, name)
    plot_condition(out)
    print(f"figures written to {out}/")


if __name__ == "__main__":
    main()
