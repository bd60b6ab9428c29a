#!/usr/bin/python3
"""Figures for `ddmr compare`: the paper's Figures 5-9 on the paper circle, one overview per scenario.

usage: plot_compare.py DIR      (DIR as written by `ddmr compare --out DIR`)

Reads DIR/metrics.csv and DIR/cases/<case>/telemetry.csv, writes DIR/figures/*.png.
Exit codes: 0 done, 2 bad input (missing or malformed files, named), 3 matplotlib missing.
One colour per controller, the same in every figure; axes labelled with units.
"""
import csv
import os
import sys

COLOURS = {"lsm": "tab:red", "tsm": "tab:orange", "2tsm": "tab:blue", "pi": "tab:green"}
LABELS = {"lsm": "LSM", "tsm": "TSM", "2tsm": "2TSM", "pi": "PI"}
CONTROLLERS = ["lsm", "tsm", "2tsm", "pi"]
SCENARIOS = ["circle", "eight", "payload", "encoder"]


def fail(msg):
    print(f"plot_compare: {msg}", file=sys.stderr)
    sys.exit(2)


def load_telemetry(path, columns):
    """Returns {column: list of floats} for the named columns (header names without units)."""
    if not os.path.exists(path):
        fail(f"{path}: missing")
    with open(path, newline="") as f:
        rows = csv.reader(f)
        try:
            header = next(rows)
        except StopIteration:
            fail(f"{path}: empty")
        names = [h.split("[")[0] for h in header]
        idx = {}
        for c in columns:
            if c not in names:
                fail(f"{path}: no column '{c}'")
            idx[c] = names.index(c)
        out = {c: [] for c in columns}
        for n, row in enumerate(rows, start=2):
            if len(row) != len(header):
                fail(f"{path}: row {n}: {len(row)} columns, header has {len(header)}")
            try:
                for c, i in idx.items():
                    out[c].append(float(row[i]))
            except ValueError:
                fail(f"{path}: row {n}: not a number")
    if not out[columns[0]]:
        fail(f"{path}: no data rows")
    return out


def load_metrics(d):
    path = os.path.join(d, "metrics.csv")
    if not os.path.exists(path):
        fail(f"{path}: missing")
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = argv[1]
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_compare: matplotlib is not installed (Debian: apt-get install python3-matplotlib)", file=sys.stderr)
        return 3
    metrics = load_metrics(d)
    figdir = os.path.join(d, "figures")
    os.makedirs(figdir, exist_ok=True)
    present = {(m["scenario"], m["kinematic"], m["controller"]) for m in metrics if m["state"] != "error"}
    cols = ["t", "x", "y", "x_ref", "y_ref", "tau_r", "tau_l", "e_omega", "ed_omega", "distance"]

    def case(sc, kin, ctl):
        return load_telemetry(os.path.join(d, "cases", f"{sc}-{kin}-{ctl}", "telemetry.csv"), cols)

    written = []
    for kin in ["pursuit", "kanayama"]:
        ctls = [c for c in CONTROLLERS if ("circle", kin, c) in present]
        if not ctls:
            continue
        data = {c: case("circle", kin, c) for c in ctls}
        # Fig. 5: torques of each controller.
        fig, axes = plt.subplots(len(ctls), 1, figsize=(8, 2.2 * len(ctls)), sharex=True, squeeze=False)
        for ax, c in zip(axes[:, 0], ctls):
            t = data[c]
            ax.plot(t["t"], t["tau_r"], color=COLOURS[c], lw=0.6, label="right")
            ax.plot(t["t"], t["tau_l"], color=COLOURS[c], lw=0.6, ls="--", alpha=0.7, label="left")
            ax.set_ylabel(f"{LABELS[c]} τ [Nm]")
            ax.legend(loc="upper right", fontsize=7)
            ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel("t [s]")
        fig.suptitle(f"Fig. 5 — wheel torques ({kin} law, paper circle)")
        fig.tight_layout()
        written.append(os.path.join(figdir, f"fig5_torques_{kin}.png"))
        fig.savefig(written[-1], dpi=90)
        plt.close(fig)
        # Figs. 6-8: one quantity per figure, all controllers.
        for num, key, ylabel, title, name in [
            (6, "e_omega", "e_ω = ∫ω_e dt [rad]", "angular position error", "angle_error"),
            (7, "ed_omega", "ω_e [rad/s]", "angular velocity error", "omega_error"),
            (8, "distance", "distance [m]", "distance to the reference", "distance"),
        ]:
            fig, ax = plt.subplots(figsize=(8, 3.2))
            for c in ctls:
                ax.plot(data[c]["t"], data[c][key], color=COLOURS[c], lw=0.8, label=LABELS[c])
            ax.set_xlabel("t [s]")
            ax.set_ylabel(ylabel)
            ax.set_title(f"Fig. {num} — {title} ({kin} law, paper circle)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            fig.tight_layout()
            written.append(os.path.join(figdir, f"fig{num}_{name}_{kin}.png"))
            fig.savefig(written[-1], dpi=90)
            plt.close(fig)
        # Fig. 9: path against the reference.
        fig, ax = plt.subplots(figsize=(5.5, 5.5))
        ref = data[ctls[0]]
        ax.plot(ref["x_ref"], ref["y_ref"], color="black", lw=1.0, ls=":", label="reference")
        for c in ctls:
            ax.plot(data[c]["x"], data[c]["y"], color=COLOURS[c], lw=0.8, label=LABELS[c])
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
        ax.set_title(f"Fig. 9 — path ({kin} law)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        written.append(os.path.join(figdir, f"fig9_path_{kin}.png"))
        fig.savefig(written[-1], dpi=90)
        plt.close(fig)

    # Overview per scenario (Kanayama law): distance over time, path, TV and RMS distance bars.
    for sc in SCENARIOS:
        ctls = [c for c in CONTROLLERS if (sc, "kanayama", c) in present]
        if not ctls:
            continue
        data = {c: case(sc, "kanayama", c) for c in ctls}
        fig, ax = plt.subplots(2, 2, figsize=(10, 7))
        for c in ctls:
            ax[0, 0].semilogy(data[c]["t"], [max(v, 1e-7) for v in data[c]["distance"]], color=COLOURS[c], lw=0.8,
                              label=LABELS[c])
            ax[0, 1].plot(data[c]["x"], data[c]["y"], color=COLOURS[c], lw=0.8, label=LABELS[c])
        ax[0, 1].plot(data[ctls[0]]["x_ref"], data[ctls[0]]["y_ref"], color="black", ls=":", lw=1, label="reference")
        ax[0, 0].set_xlabel("t [s]")
        ax[0, 0].set_ylabel("distance [m]")
        ax[0, 1].set_xlabel("x [m]")
        ax[0, 1].set_ylabel("y [m]")
        ax[0, 1].set_aspect("equal")
        # the study's default estimator (the other estimators' cases have no telemetry)
        rows = {m["controller"]: m for m in metrics if m["scenario"] == sc and m["kinematic"] == "kanayama"
                and m.get("estimator", "backward_difference") == "backward_difference"}
        tv = [float(rows[c]["torque_tv_nm_s"]) for c in ctls]
        rd = [float(rows[c]["rms_distance_m"]) * 1e3 for c in ctls]
        ax[1, 0].bar([LABELS[c] for c in ctls], tv, color=[COLOURS[c] for c in ctls])
        ax[1, 0].set_yscale("log")
        ax[1, 0].set_ylabel("torque TV [Nm/s]")
        ax[1, 1].bar([LABELS[c] for c in ctls], rd, color=[COLOURS[c] for c in ctls])
        ax[1, 1].set_ylabel("RMS distance after transient [mm]")
        for a in ax.flat:
            a.grid(alpha=0.3)
        ax[0, 0].legend(fontsize=8)
        fig.suptitle(f"Scenario '{sc}' (Kanayama law)")
        fig.tight_layout()
        written.append(os.path.join(figdir, f"overview_{sc}.png"))
        fig.savefig(written[-1], dpi=90)
        plt.close(fig)
    for w in written:
        if os.path.getsize(w) == 0:
            fail(f"{w}: empty figure")
    print(f"plot_compare: {len(written)} figures in {figdir}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
