#!/usr/bin/env python3
"""Figures of the main job: the cycloidal profile with its torques, and the thesis's
controller scenarios (loci, tracking errors, condition number). Reads the JSON that
`mpm profile --json` and `mpm simulate --json` wrote into OUT and writes PNGs next to them."""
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
    for name in ["line", "parabola"]:
        plot_simulation(out, name)
    plot_condition(out)
    print(f"figures written to {out}/")


if __name__ == "__main__":
    main()
