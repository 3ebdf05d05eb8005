#!/usr/bin/python3
"""Figures of the `tumbler compare` report (matplotlib, Agg backend, no display needed).

Usage: /usr/bin/python3 figures.py FIGURES.json OUT_DIR

FIGURES.json is written by the C++ side (report/src/figure_data.cpp); every number in it is
already computed there (bins, confidence intervals, fits, master curves): this script only
draws. For each figure it has data for it writes OUT_DIR/<name>.png (150 dpi) and
OUT_DIR/<name>.pdf, and finally OUT_DIR/manifest.json:
    {"figures": [{"name": ..., "png": ..., "pdf": ..., "caption": ...}], "warnings": [...]}
A figure whose drawing fails is skipped with a warning in the manifest (the report says so);
the exit code is 0 unless the input JSON cannot be read (then 2).

Input layout (all optional except "version"; lengths of parallel lists agree):
  drift:    {experiment|simulation: {label, d_mm, w_cm,
                points: {x: [z/w], y: [dz/d]},
                bins:   {x: [bin centre z/w], mean: [dz/d], ci_half: [95 % half width], n: [int]},
                fit:    {x: [...], y: [...], degree, accepted, p_value, f_stat}},
             bounds: {x: [z/w], upper: [dz/d], lower: [dz/d]}}
  band:     {experiment|simulation: {label, rotations: [...], center_cm: [...], err_cm: [...]},
             initial_cm: [z1, z2]}
  sections: {experiment|simulation: {label, image: path|null,
                planes: [{plane_x_cm, depth_cm: [...], left_cm: [...], right_cm: [...]}]}}
  master:   {experiment|simulation: {label, x: [z/z_max], y: [dz/dz_max], ci_half: [...],
                fit_x: [...], fit_y: [...], z_max_over_w, dz_max_over_d}}
  bench:    {rows: [{name, time_s, error, error_label}]}
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SIDES = ("experiment", "simulation")
# Experiment dark, simulation orange: readable in colour and in greyscale print.
STYLE = {
    "experiment": dict(color="#1a1a1a", marker="o", point_color="#404040", fit_ls="-"),
    "simulation": dict(color="#d9730d", marker="s", point_color="#f0a050", fit_ls="--"),
}
DPI = 150


def _arr(seq):
    return np.asarray(seq if seq is not None else [], dtype=float)


def _label(side_data, side):
    return side_data.get("label") or side


def _save(fig, out_dir, name):
    png = os.path.join(out_dir, name + ".png")
    pdf = os.path.join(out_dir, name + ".pdf")
    fig.savefig(png, dpi=DPI, metadata={"Software": None})
    fig.savefig(pdf, metadata={"CreationDate": None, "ModDate": None})
    plt.close(fig)
    return {"name": name, "png": name + ".png", "pdf": name + ".pdf"}


def fig_drift(data):
    """Paper Fig. 9a: individual displacements, bin means with 95 % CIs, weighted cubic fit."""
    fig, ax = plt.subplots(figsize=(9.0, 6.4), constrained_layout=True)
    drawn = False
    bounds = data.get("bounds")
    if bounds and len(bounds.get("x", [])) > 1:
        x = _arr(bounds["x"])
        ax.plot(x, _arr(bounds["upper"]), color="0.45", ls=":", lw=1.2,
                label="distance to the surface edge")
        ax.plot(x, _arr(bounds["lower"]), color="0.45", ls=":", lw=1.2)
    for side in SIDES:
        s = data.get(side)
        if not s:
            continue
        st = STYLE[side]
        lab = s.get("short") or side
        pts = s.get("points") or {}
        px, py = _arr(pts.get("x")), _arr(pts.get("y"))
        if px.size:
            n_all = s.get("n_passes", px.size)
            ax.scatter(px, py, s=4, color=st["point_color"], alpha=0.35 if px.size > 2000 else 0.6,
                       linewidths=0, rasterized=True, label=f"{lab}: passes (N={n_all})")
            drawn = True
        b = s.get("bins") or {}
        bx = _arr(b.get("x"))
        if bx.size:
            ax.errorbar(bx, _arr(b.get("mean")), yerr=_arr(b.get("ci_half")), fmt=st["marker"],
                        ms=6, mfc="white", mec=st["color"], ecolor=st["color"], elinewidth=1.2,
                        capsize=3, zorder=5, label=f"{lab}: bin means, 95 % CI")
            drawn = True
        fit = s.get("fit")
        if fit and len(fit.get("x", [])) > 1:
            verdict = "accepted" if fit.get("accepted") else "rejected"
            p = fit.get("p_value")
            ptxt = f"p={p:.3g}, " if isinstance(p, (int, float)) else ""
            ax.plot(_arr(fit["x"]), _arr(fit["y"]), color=st["color"], ls=st["fit_ls"], lw=2.0,
                    zorder=6,
                    label=f"{lab}: weighted fit deg. {fit.get('degree', 3)} "
                          f"(lack of fit {ptxt}{verdict})")
            drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(r"normalised axial position $z/w$ (1)")
    ax.set_ylabel(r"axial drift per pass $\Delta z/d$ (1)")
    ax.set_title("Axial surface drift per pass")
    ys = [abs(v) for side in SIDES if data.get(side)
          for v in (data[side].get("points") or {}).get("y", []) if v is not None and np.isfinite(v)]
    if ys:
        top = 1.1 * max(ys)
        ax.set_ylim(-top, top)
    ax.set_xlim(-1.05, 1.05)
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2,
              frameon=False)
    ax.grid(alpha=0.25)
    return fig


def fig_band(data):
    """Paper Fig. 5: band centre vs rotations."""
    fig, ax = plt.subplots(figsize=(8.0, 4.5), constrained_layout=True)
    drawn = False
    init = data.get("initial_cm")
    if init and len(init) == 2:
        ax.axhspan(min(init), max(init), color="0.85", alpha=0.6, label="initial band")
    for side in SIDES:
        s = data.get(side)
        if not s or not s.get("rotations"):
            continue
        st = STYLE[side]
        ax.errorbar(_arr(s["rotations"]), _arr(s["center_cm"]), yerr=_arr(s.get("err_cm")),
                    fmt=st["marker"] + st["fit_ls"], color=st["color"], mfc="white", ms=6,
                    capsize=3, lw=1.2, label=f"{_label(s, side)}: band centre (fit error)")
        drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xlabel("tumbler rotations (1)")
    ax.set_ylabel("band centre $z$ (cm)")
    ax.set_title("Colored band centre on the free surface")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.25)
    return fig


def fig_section_images(data):
    """Paper Fig. 2: cross sections, photo (experiment) and render (simulation) side by side."""
    present = [(side, data[side]) for side in SIDES
               if data.get(side) and data[side].get("image")]
    if not present:
        return None
    fig, axes = plt.subplots(1, len(present), figsize=(5.0 * len(present), 4.6),
                             constrained_layout=True, squeeze=False)
    for ax, (side, s) in zip(axes[0], present):
        img = plt.imread(s["image"])
        ax.imshow(img)
        ax.set_title(f"{_label(s, side)}: {os.path.basename(s['image'])}", fontsize=9)
        ax.set_xlabel("x (px)")
        ax.set_ylabel("y (px)")
    return fig


def fig_section_band(data):
    """Band edges vs depth in the yz cut planes (the numbers behind Fig. 2)."""
    fig, ax = plt.subplots(figsize=(8.0, 5.0), constrained_layout=True)
    drawn = False
    for side in SIDES:
        s = data.get(side)
        if not s:
            continue
        st = STYLE[side]
        for i, plane in enumerate(s.get("planes", [])):
            depth = _arr(plane.get("depth_cm"))
            if not depth.size:
                continue
            lab = f"{_label(s, side)}: plane x={plane.get('plane_x_cm', 0):.1f} cm"
            alpha = 1.0 if i == 0 else 0.6
            ax.plot(_arr(plane["left_cm"]), depth, st["fit_ls"], color=st["color"], alpha=alpha,
                    marker=st["marker"], ms=3, label=lab)
            ax.plot(_arr(plane["right_cm"]), depth, st["fit_ls"], color=st["color"], alpha=alpha,
                    marker=st["marker"], ms=3)
            drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.invert_yaxis()
    ax.set_xlabel("band edge position $z$ (cm)")
    ax.set_ylabel("depth below the free surface (cm)")
    ax.set_title("Band edges vs depth in yz cross sections")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.25)
    return fig


def fig_master(data):
    """Paper Fig. 13: normalised master curves dz/dz_max vs z/z_max."""
    fig, ax = plt.subplots(figsize=(7.0, 5.0), constrained_layout=True)
    drawn = False
    for side in SIDES:
        s = data.get(side)
        if not s or not s.get("x"):
            continue
        st = STYLE[side]
        lab = _label(s, side)
        extra = ""
        if s.get("z_max_over_w") is not None and s.get("dz_max_over_d") is not None:
            extra = (rf" ($z_{{max}}/w$={s['z_max_over_w']:.2f}, "
                     rf"$\Delta z_{{max}}/d$={s['dz_max_over_d']:.2f})")
        ci = s.get("ci_half")
        ax.errorbar(_arr(s["x"]), _arr(s["y"]), yerr=_arr(ci) if ci else None, fmt=st["marker"],
                    color=st["color"], mfc="white", ms=5, capsize=2, lw=1.0,
                    label=f"{lab}: bin means{extra}")
        if s.get("fit_x"):
            ax.plot(_arr(s["fit_x"]), _arr(s["fit_y"]), st["fit_ls"], color=st["color"], lw=2.0,
                    label=f"{lab}: normalised fit")
        drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.axhline(1.0, color="0.7", lw=0.8, ls=":")
    ax.axvline(1.0, color="0.7", lw=0.8, ls=":")
    ax.set_xlabel(r"$z/z_{max}$ (1)")
    ax.set_ylabel(r"$\Delta z/\Delta z_{max}$ (1)")
    ax.set_title("Normalised master curves")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.25)
    return fig


def fig_bench(data):
    """What accuracy costs in time: error vs wall time per method (log-log)."""
    rows = [r for r in data.get("rows", [])
            if isinstance(r.get("time_s"), (int, float)) and isinstance(r.get("error"), (int, float))
            and r["time_s"] > 0 and r["error"] > 0]
    if not rows:
        return None
    fig, ax = plt.subplots(figsize=(8.0, 5.0), constrained_layout=True)
    labels = sorted({r.get("error_label") or "error" for r in rows})
    markers = "osd^v<>ph"
    for k, lab in enumerate(labels):
        sel = [r for r in rows if (r.get("error_label") or "error") == lab]
        ax.scatter([r["time_s"] for r in sel], [r["error"] for r in sel], s=30,
                   marker=markers[k % len(markers)], label=lab, zorder=3)
        for r in sel:
            ax.annotate(str(r.get("name", "")), (r["time_s"], r["error"]), fontsize=6,
                        xytext=(3, 3), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per run (s)")
    ax.set_ylabel("error (units as in the legend)")
    ax.set_title("Accuracy vs cost (benchmark results)")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.25, which="both")
    return fig


FIGURES = [
    ("drift", "drift", fig_drift,
     "Axial drift per pass: individual displacements, bin means with 95 % confidence "
     "intervals and the weighted polynomial fit (paper Fig. 9a)."),
    ("band", "band", fig_band, "Band centre vs tumbler rotations (paper Fig. 5)."),
    ("section_images", "sections", fig_section_images,
     "Cross sections: experiment photo and simulation render side by side (paper Fig. 2)."),
    ("section_band", "sections", fig_section_band,
     "Band edges vs depth in the yz cut planes (paper Fig. 2, measured)."),
    ("master", "master", fig_master,
     "Normalised master curves, z_max and dz_max from each side's fit (paper Fig. 13)."),
    ("bench", "bench", fig_bench, "Benchmark: error vs wall time."),
]


def main(argv):
    if len(argv) != 3:
        sys.stderr.write("usage: figures.py FIGURES.json OUT_DIR\n")
        return 2
    try:
        with open(argv[1], encoding="utf-8") as f:
            spec = json.load(f)
    except (OSError, ValueError) as e:
        sys.stderr.write(f"figures.py: {argv[1]}: {e}\n")
        return 2
    out_dir = argv[2]
    os.makedirs(out_dir, exist_ok=True)
    plt.rcParams.update({"font.size": 10, "savefig.facecolor": "white"})
    manifest = {"figures": [], "warnings": []}
    for name, key, func, caption in FIGURES:
        data = spec.get(key)
        if not data:
            continue
        try:
            fig = func(data)
            if fig is None:
                continue
            entry = _save(fig, out_dir, name)
            entry["caption"] = caption
            manifest["figures"].append(entry)
        except Exception as e:  # one bad figure must not lose the others
            plt.close("all")
            manifest["warnings"].append(f"figure '{name}' not drawn: {type(e).__name__}: {e}")
    with open(os.path.join(out_dir, "manifest.json"), "w", encoding="utf-8") as f:
        json.dump(manifest, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
