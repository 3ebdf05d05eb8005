#!/usr/bin/python3
"""paper_figures.py -- the paper-scale results of results/paper/ as the paper's figures.

Reads every NAME.h5 in results/paper/ (the observation files reproduce_paper.sh commits), runs
`tumbler drift --fold --json` on each (cones: the paper's parabola, spheres: its cubic; bins of
2.5 d so a bin holds a few hundred passes) and draws, beside the paper's own values:

  fig8_spheres.png  folded drift per pass against z/w for every sphere run at the paper's conditions
                    (the smooth-wall scenes, and the rough-wall ones of causes/ at D >= 10 cm with
                    Table I's material at 30 rpm and f = 50 %, dashed), with the paper's
                    Fig. 8a (D = 14 cm, f = 50 %: 0 at the equator, ~1.2 d at z/w ~ 0.6,
                    ~-0.2 d at the pole; a sketch of the text, not data) as a reference curve;
  fig8_knobs.png    the D = 10 cm rough sphere with one condition changed per panel (rotation rate,
                    restitution, friction, fill), each beside the 30 rpm Table I run;
  fig10_cones.png   the cones' drift against z/w (with the cones of causes/) and, inset, the poleward peak Delta z_max
                    (the fit's interior maximum, 95 % bootstrap interval) against D_e with the
                    paper's spheres of the same diameter (D = 14 cm: 1.2 d, D = 10 cm: 1.2/1.8 d);
  fig11_collapse.png  Delta z / Delta z_max against z / z_max for every run with a poleward peak,
                    cones and spheres apart (the paper: one parabola for the cones, one cubic for
                    the spheres);
  fig_cylinder.png  the cylinder control (the paper's premise, Sec. IV): its folded drift against
                    z/w with the mean over the middle half (|z|/w < 0.5, where the drift must vanish)
                    and over the quarter next to each endwall;
  fig9_NAME.png     for each NAME.trajectory.h5 (`tumbler trajectory RUN.h5`: the mean trajectory
                    through the run's mean velocity field, 35 rotations from 0.6 mm below the
                    surface under the axis at z/W = 0.53): side (xy) and top (xz) views, whole and
                    in four segments, rotations and passes above each column, as the paper's Fig. 9.

Usage: /usr/bin/python3 scripts/paper_figures.py [--tumbler BUILD/app/tumbler] [--out DIR]
Needs python3-matplotlib and python3-h5py (Debian). Writes DIR/*.png (default results/paper/figures) and prints
one line per run: its peak and where it lies.
"""
import argparse
import glob
import os
import sys

import h5py
import matplotlib

from tumbler_drift import drift, region  # scripts/tumbler_drift.py (a script's own folder is on sys.path)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Fig. 8a as report/src/paper_values.cpp draws it: c1 x + c2 x^2 + c3 x^3 (p(0.6) = 1.2, p(1) = -0.2).
PAPER_FIG8 = (2.05, 19.0 / 6.0, -65.0 / 12.0)
PAPER_SPHERE_PEAK = {14: 1.2, 10: 1.2 / 1.8}  # d; D = 10 cm from the D14/D10 ratio 1.8 (Fig. 8b)


def region_mean(tumbler, h5, lo, hi):
    """The folded passes' mean drift over lo < z/w < hi (95 % CI) from `tumbler drift --region`."""
    r = region(tumbler, h5, lo, hi)
    return {"mean": r["mean"], "ci": r["ci_half"], "n": r["n"]}


def kind_of(name):
    for kind in ("cone", "cylinder"):
        if os.path.basename(name).startswith(kind):
            return kind
    return "sphere"


# The D = 10 cm rough sphere's one-condition changes (causes/D10_rough_SUFFIX): panel, suffix, label.
KNOBS = (("rotation rate", (("_10rpm", "10 rpm"), ("_20rpm", "20 rpm"), ("_seed2", "30 rpm, seed 2"))),
         ("restitution", (("_e05", "e = 0.5"),)),
         ("friction", (("_mu05", "μ = 0.5"), ("_mu09", "μ = 0.9"))),
         ("fill", (("_f30", "f = 30 %"),)))


def knob_of(name):
    """The changed condition's suffix of a causes/D1?_rough run ('' for the base run), None otherwise."""
    base = os.path.basename(name)
    if not (name.startswith("causes/D1") and "_rough" in base):
        return None
    return base.split("_rough", 1)[1]


def poly(coefficients, x):
    return sum(c * x**k for k, c in enumerate(coefficients))


def curve(ax, j, label, style="-", colour=None):
    xs = [b["center"] for b in j["bins"]]
    ys = [b["mean"] for b in j["bins"]]
    es = [b["ci_half"] if b["ci_half"] is not None else 0 for b in j["bins"]]
    line = ax.errorbar(xs, ys, yerr=es, fmt="o", ms=3, capsize=2, label=label, color=colour)
    if j["fit"]["ok"]:
        grid = [i / 100 for i in range(101)]
        ax.plot(grid, [poly(j["fit"]["coefficients"], x) for x in grid], style, color=line[0].get_color(), lw=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tumbler", default=os.path.join(ROOT, "build/release/app/tumbler"))
    ap.add_argument("--out", default=os.path.join(ROOT, "results/paper/figures"))
    a = ap.parse_args()
    if not os.access(a.tumbler, os.X_OK):
        sys.exit(f"paper_figures: no tumbler binary at {a.tumbler} (--tumbler)")
    runs = {}
    # The paper's scenes, and the paper-scale rough-wall spheres of causes/ (D >= 10 cm).
    files = sorted(glob.glob(os.path.join(ROOT, "results/paper/*.h5")))
    files += sorted(glob.glob(os.path.join(ROOT, "results/paper/causes/D1[0-9]_rough*.h5")))
    files += sorted(glob.glob(os.path.join(ROOT, "results/paper/causes/cone_*.h5")))
    for h5 in files:
        name = os.path.relpath(h5, os.path.join(ROOT, "results/paper"))[:-3]
        if name.endswith(".trajectory"):
            continue
        runs[name] = drift(a.tumbler, h5, "--degree", "2" if kind_of(name) == "cone" else "3", "--bin-width", "2.5")
        p = runs[name]["peak"]
        where = (f"{p['dz_over_d']:+.3f} [{p['dz_interval'][0]:+.3f}, {p['dz_interval'][1]:+.3f}] d at z/w "
                 f"{p['z_over_w']:.3f} [{p['z_interval'][0]:.3f}, {p['z_interval'][1]:.3f}]") if p["found"] else "none"
        print(f"{name}: {runs[name]['passes']} passes, poleward peak {where} ({p['replicas_with_peak']} of "
              f"{p['replicas']} replicas)")
    os.makedirs(a.out, exist_ok=True)

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    grid = [i / 100 for i in range(101)]
    ax.plot(grid, [poly((0.0,) + PAPER_FIG8, x) for x in grid], "k--", lw=2,
            label="paper Fig. 8a (D = 14 cm, f = 50 %, 10 rpm; sketch)")
    for name, j in runs.items():
        knob = knob_of(name)
        if kind_of(name) == "sphere" and knob in (None, "", "_seed2"):  # the paper's conditions only
            rough = knob is not None  # the rough-wall spheres: dashed fits
            curve(ax, j, f"{name} ({j['passes']} passes{', rough wall' if rough else ''})", "--" if rough else "-")
    ax.axhline(0, color="grey", lw=0.5)
    ax.set_xlabel("z / w (folded: poleward drift > 0)")
    ax.set_ylabel("drift per pass  Δz / d")
    ax.set_title("Spheres at the paper's conditions (30 rpm): folded drift per pass, bins of 2.5 d, cubic",
                 fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "fig8_spheres.png"), dpi=110)

    base = runs.get("causes/D10_rough")
    if base:
        fig, axes = plt.subplots(1, len(KNOBS), figsize=(13, 3.8), sharey=True)
        for ax, (what, changes) in zip(axes, KNOBS):
            curve(ax, base, f"30 rpm, Table I, f = 50 % ({base['passes']} passes)", colour="k")
            for suffix, label in changes:
                j = runs.get(f"causes/D10_rough{suffix}")
                if j:
                    curve(ax, j, f"{label} ({j['passes']} passes)", "--")
            ax.axhline(0, color="grey", lw=0.5)
            ax.set_title(f"D = 10 cm rough wall: {what}", fontsize=9)
            ax.set_xlabel("z / w (folded)")
            ax.legend(fontsize=7, loc="lower left")
        axes[0].set_ylabel("Δz / d")
        fig.suptitle("One condition changed at a time (bins of 2.5 d, cubic fit; the paper: ω from 10 to 30 rpm "
                     "leaves Δz unchanged, e 0.5 → 0.8 lowers the maximum by 30 %, μ 0.5 → 0.9 by 16 %)", fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "fig8_knobs.png"), dpi=110)

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    cones = {n: j for n, j in runs.items() if kind_of(n) == "cone"}
    for name, j in cones.items():
        curve(ax, j, f"{name} ({j['passes']} passes)")
    ax.axhline(0, color="grey", lw=0.5)
    ax.axvline(0.25, color="k", ls=":", lw=1, label="paper: maximum at z/w ≈ 0.25")
    ax.set_ylim(-2.5, 2.0)
    ax.set_xlabel("z / w (folded)")
    ax.set_ylabel("Δz / d")
    ax.set_title("Double cones: folded drift per pass, parabola fit")
    ax.legend(fontsize=7, loc="lower left")
    inset = ax.inset_axes([0.62, 0.62, 0.35, 0.33])
    points = []
    for name, j in cones.items():
        p = j["peak"]
        de = float(name.split("_De")[1][:2])
        if p["found"] and p["dz_interval"][0] is not None:
            smooth = "_smooth" in name  # the smooth-wall twins: hollow grey squares
            wide_pole = name.endswith("_Dp065")  # the theta test: a red diamond
            inset.errorbar([de], [p["dz_over_d"]], yerr=[[p["dz_over_d"] - p["dz_interval"][0]],
                                                        [p["dz_interval"][1] - p["dz_over_d"]]],
                           fmt="s" if smooth else "D" if wide_pole else "o", ms=3,
                           color="grey" if smooth else "red" if wide_pole else None,
                           mfc="none" if smooth else None)
            if name.endswith("_Dp025"):  # the D_p = 2.5 cm series (D_p = 6.5 cm tests theta apart)
                points.append((de, p["dz_over_d"], 0.5 * (p["dz_interval"][1] - p["dz_interval"][0])))
    if len(points) >= 3:  # weighted line through the D_p = 2.5 cm cones' peaks
        import numpy as np
        x = np.array([q[0] for q in points])
        y = np.array([q[1] for q in points])
        w = 1.0 / np.array([max(q[2], 1e-6) for q in points]) ** 2
        slope, icept = np.polyfit(x, y, 1, w=np.sqrt(w))
        xs = np.array([6.0, 15.0])
        inset.plot(xs, slope * xs + icept, "g-", lw=0.8)
        print(f"cones: peak = {slope:.3f} d/cm x D_e {icept:+.3f} d (weighted line through {len(points)} cones)")
    for dia, peak in PAPER_SPHERE_PEAK.items():
        inset.plot([dia], [peak], "k*", ms=7)
    inset.set_xlabel("D_e (cm); ★ paper's sphere, □ smooth wall, ◆ D_p 6.5 cm", fontsize=6)
    inset.set_ylabel("Δz_max / d", fontsize=6)
    inset.tick_params(labelsize=6)
    inset.set_xlim(6, 15)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "fig10_cones.png"), dpi=110)

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True)
    for ax, kind, shape in ((axes[0], "cone", "parabola"), (axes[1], "sphere", "cubic")):
        for name, j in runs.items():
            p = j["peak"]
            low = p["dz_interval"][0]
            if kind_of(name) != kind or not p["found"] or not p["dz_over_d"] > 0 or (low is not None and low <= 0):
                continue  # no poleward peak to normalise by (its interval reaches zero)
            xs = [b["center"] / p["z_over_w"] for b in j["bins"]]
            ys = [b["mean"] / p["dz_over_d"] for b in j["bins"]]
            dots = ax.plot(xs, ys, "o", ms=3, alpha=0.5)
            grid = [i / 100 for i in range(101)]
            ax.plot([x / p["z_over_w"] for x in grid], [poly(j["fit"]["coefficients"], x) / p["dz_over_d"] for x in grid],
                    "-", color=dots[0].get_color(), lw=1.5, label=f"{name} (fit; dots: bins)")
        s = [i / 100 for i in range(0, 301)]
        if kind == "cone":  # through 0 at the equator and 1 at the peak
            ax.plot(s, [2 * x - x * x for x in s], "k--", lw=1.5, label="paper: a parabola, 0 at the equator")
        else:  # Fig. 8a's sketch normalised by its 1.2 at z/w = 0.6
            ax.plot([x for x in s if 0.6 * x <= 1], [poly((0.0,) + PAPER_FIG8, 0.6 * x) / 1.2 for x in s if 0.6 * x <= 1],
                    "k--", lw=1.5, label="paper Fig. 8a sketch, normalised")
        ax.axhline(0, color="grey", lw=0.5)
        ax.set_title(f"{kind}s (the paper: one {shape})", fontsize=9)
        ax.set_xlabel("z / z_max")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("Δz / Δz_max")
    axes[0].set_ylim(-4, 2)
    fig.suptitle("Fig. 11: drift normalised by its poleward peak (runs whose peak's interval excludes zero)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "fig11_collapse.png"), dpi=110)

    cylinders = {n: j for n, j in runs.items() if kind_of(n) == "cylinder"}
    if cylinders:
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for name, j in cylinders.items():
            curve(ax, j, f"{name} ({j['passes']} passes)")
            for lo, hi, what in ((0.0, 0.5, "middle half"), (0.75, 1.0, "endwall quarter")):
                m = region_mean(a.tumbler, os.path.join(ROOT, "results/paper", name + ".h5"), lo, hi)
                ax.fill_between([lo, hi], m["mean"] - m["ci"], m["mean"] + m["ci"], alpha=0.25,
                                label=f"{what}: {m['mean']:+.2f} ± {m['ci']:.2f} d ({m['n']} passes)")
                print(f"{name}: {what} ({lo}-{hi}): {m['mean']:+.3f} +- {m['ci']:.3f} d ({m['n']} passes)")
        ax.axhline(0, color="grey", lw=0.5)
        ax.set_xlabel("z / w (folded; w: half the length)")
        ax.set_ylabel("Δz / d")
        ax.set_title("Cylinder control: no drift away from the endwalls (the paper's premise)", fontsize=9)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "fig_cylinder.png"), dpi=110)

    for path in sorted(glob.glob(os.path.join(ROOT, "results/paper/*.trajectory.h5"))):
        name = os.path.basename(path)[: -len(".trajectory.h5")]
        trajectory_figure(path, os.path.join(a.out, f"fig9_{name}.png"))


def trajectory_figure(path, out):
    with h5py.File(path, "r") as h:
        t = {k: h[f"observations/trajectory/{k}"][:] for k in ("t", "x", "y", "z")}
        pt = h["observations/trajectory_passes/t"][:]
        rpm = float(h["meta"].attrs["tumbler.rpm"])
        start_from = h["observations/trajectory"].attrs["start_from"]
    period = 60.0 / rpm
    total = t["t"][-1] / period
    segments = [(0.0, total)] + [(total * k / 4, total * (k + 1) / 4) for k in range(4)]
    fig, axes = plt.subplots(2, 5, figsize=(13, 5.2), sharex="row", sharey="row")
    for c, (a, b) in enumerate(segments):
        sel = (t["t"] >= a * period) & (t["t"] <= b * period)
        passes = int(((pt >= a * period) & (pt < b * period)).sum())
        for r, (u, v, lu, lv) in enumerate((("x", "y", "x (cm)", "y (cm)"), ("z", "x", "z (cm)", "x (cm)"))):
            ax = axes[r][c]
            ax.plot(100 * t[u][sel], 100 * t[v][sel], lw=0.5)
            i0 = sel.argmax()
            ax.plot([100 * t[u][i0]], [100 * t[v][i0]], "k*", ms=8)
            ax.set_xlabel(lu, fontsize=8)
            if c == 0:
                ax.set_ylabel(lv, fontsize=8)
            ax.tick_params(labelsize=7)
        axes[0][c].set_title(f"{a:.2f}-{b:.2f} rot ({passes} passes)", fontsize=8)
    fig.suptitle(f"Fig. 9: {os.path.basename(path)[:-len('.trajectory.h5')]}, mean trajectory ({start_from}); "
                 "top row side view, bottom row top view", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=100)


if __name__ == "__main__":
    main()
