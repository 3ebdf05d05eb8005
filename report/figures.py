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
  drift.paper, band.paper, repose.paper, residence.paper: {label, conditions, differs: [...],
                + the series (x/y; rotations/center_cm; value_deg; rows of Table II);
                drift.paper.points: true for stated points (the cones) rather than a curve}
  band.replicas: [{label, rotations, center_cm, err_cm}]
  repose:   {runs: [{label, role, mean_deg, ci_deg, frames}], paper}
  residence:{experiment|simulation: {label, rpm, tau, tau_sd, tau_fl, tau_fl_sd, passes}, paper}
  spread:   {drift|band: {x, exp_sim, exp_sim_u, sim_sim: [[...] per replica], sim_sim_u,
                replica_labels, chance_ratio, inflation, z}}
  trajectory: {experiment|simulation: {label, x_cm, y_cm, z_cm, rotations, pass_rotations, passes, start}}
  knobs:    [{figure, benchmark, key, name, unit, time_label, time_unit,
              metrics: [{key, label, unit, kind}],
              rows: [{value, time, default, reference, metrics: {key: v}, ci: {key: v}}]}]
"""
import json
import os
import sys
import textwrap

import matplotlib
import matplotlib.text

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
PAPER_COLOR = "#2b6cb0"
REPLICA_COLOR = "#8e5bb5"


def _paper_label(paper):
    """'paper, Fig. 8a (...): sphere D = 14 cm, ...' plus what differs in the run."""
    lab = paper.get("label") or "paper"
    diff = paper.get("differs") or []
    if diff:
        lab += " (this run differs: " + "; ".join(diff) + ")"
    return textwrap.fill(lab, 60)  # a long label must not squeeze the axes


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
    """Paper Fig. 8a: individual displacements, bin means with 95 % CIs, weighted cubic fit."""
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
    paper = data.get("paper")
    if paper and paper.get("x") and paper.get("points"):  # statements (the cones), not a curve
        ax.plot(_arr(paper["x"]), _arr(paper["y"]), "*", color=PAPER_COLOR, ms=13, zorder=7,
                label=_paper_label(paper))
    elif paper and paper.get("x"):
        ax.plot(_arr(paper["x"]), _arr(paper["y"]), color=PAPER_COLOR, ls="-.", lw=2.0, zorder=6,
                label=_paper_label(paper))
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(r"normalised axial position $z/w$ (1)")
    ax.set_ylabel(r"axial drift per pass $\Delta z/d$ (1)")
    ax.set_title("Axial surface drift per pass")
    ys = [abs(v) for side in SIDES if data.get(side)
          for v in (data[side].get("points") or {}).get("y", []) if v is not None and np.isfinite(v)]
    if paper and paper.get("y"):
        ys += [abs(v) for v in paper["y"]]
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
    for r in data.get("replicas") or []:
        ax.errorbar(_arr(r["rotations"]), _arr(r["center_cm"]), yerr=_arr(r.get("err_cm")),
                    fmt="D:", color=REPLICA_COLOR, mfc="white", ms=5, capsize=3, lw=1.0,
                    label=f"{r.get('label', 'replica')}: band centre")
    paper = data.get("paper")
    if paper and paper.get("rotations"):
        ax.plot(_arr(paper["rotations"]), _arr(paper["center_cm"]), "^-.", color=PAPER_COLOR,
                ms=6, lw=1.5, label=_paper_label(paper))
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
    """Paper Fig. 12: normalised master curves dz/dz_max vs z/z_max."""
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


def fig_repose(data):
    """Dynamic angle of repose of each run (95 % interval from the frames), the paper's 23 deg."""
    runs = data.get("runs") or []
    if not runs:
        return None
    fig, ax = plt.subplots(figsize=(8.0, 1.6 + 0.55 * (len(runs) + 1)), constrained_layout=True)
    colors = {"experiment": STYLE["experiment"]["color"], "simulation": STYLE["simulation"]["color"],
              "replica": REPLICA_COLOR}
    for i, r in enumerate(runs):
        ci = r.get("ci_deg")
        ax.errorbar([r["mean_deg"]], [i], xerr=[ci] if _finite(ci) else None, fmt="o",
                    color=colors.get(r.get("role"), "0.3"), ms=7, capsize=4, lw=1.5)
    ticks = [f"{r['label']} ({r.get('frames', 0)} frames)" for r in runs]
    paper = data.get("paper")
    if paper and _finite(paper.get("value_deg")):
        ax.axvline(paper["value_deg"], color=PAPER_COLOR, ls="-.", lw=1.8, label=_paper_label(paper))
        ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.35), frameon=False)
    ax.set_yticks(range(len(runs)))
    ax.set_yticklabels(ticks, fontsize=8)
    ax.set_ylim(-0.7, len(runs) - 0.3)
    ax.invert_yaxis()
    ax.set_xlabel(r"dynamic angle of repose $\beta$ (deg)")
    ax.set_title("Dynamic angle of repose (mean over frames, 95 % interval)")
    ax.grid(alpha=0.25, axis="x")
    return fig


def fig_trajectory(data):
    """The mean trajectory of each side: side view (x, y) and top view (z, x), coloured by rotations."""
    have = [side for side in SIDES if data.get(side) and data[side].get("x_cm")]
    if not have:
        return None
    fig, axes = plt.subplots(len(have), 2, figsize=(10.0, 4.2 * len(have)), squeeze=False,
                             constrained_layout=True)
    for row, side in zip(axes, have):
        d = data[side]
        x, y, z = _arr(d["x_cm"]), _arr(d["y_cm"]), _arr(d["z_cm"])
        rot = _arr(d.get("rotations"))
        colour = rot if rot.size == x.size and np.all(np.isfinite(rot)) else np.arange(x.size)
        for ax, (u, v, lu, lv) in zip(row, ((x, y, "x (cm)", "y (cm)"), (z, x, "z (cm)", "x (cm)"))):
            sc = ax.scatter(u, v, c=colour, s=1.5, cmap="viridis", rasterized=True)
            ax.plot(u[:1], v[:1], "k*", ms=10, label="start")
            ax.set_xlabel(lu)
            ax.set_ylabel(lv)
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(alpha=0.25)
        total = colour[-1] if colour.size else 0
        row[0].set_title(f"{d.get('label', side)}: side view", fontsize=9)
        row[1].set_title(f"top view; {d.get('passes', 0)} passes in {total:.3g} rotations", fontsize=9)
        row[0].legend(fontsize=7, loc="upper right")
        fig.colorbar(sc, ax=row[1], label="rotations" if colour is rot else "point")
    return fig


def fig_residence(data):
    """Residence times vs rotation speed: this run's sides and the paper's Table II."""
    have = [side for side in SIDES if data.get(side)]
    if not have:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.4), constrained_layout=True)
    paper = data.get("paper")
    for ax, key, title in ((axes[0], "tau", r"$\tau/T$"), (axes[1], "tau_fl", r"$\tau_{fl}/T$")):
        if paper:
            for method, marker, ls in (("simulation", "s", "-."), ("experiment", "o", ":")):
                rows = [r for r in paper.get("rows", []) if r["method"] == method and not r["rough_wall"]]
                if rows:
                    ax.errorbar([r["rpm"] for r in rows], [r[key] for r in rows],
                                yerr=[r[key + "_sd"] for r in rows], fmt=marker + ls,
                                color=PAPER_COLOR, mfc="white", ms=5, capsize=3, lw=1.2,
                                label=f"paper {method} (Table II, $\\pm\\sigma$)")
            rough = [r for r in paper.get("rows", []) if r["rough_wall"]]
            if rough:
                ax.errorbar([r["rpm"] for r in rough], [r[key] for r in rough],
                            yerr=[r[key + "_sd"] for r in rough], fmt="x", color=PAPER_COLOR,
                            ms=7, capsize=3, label="paper simulation, rough wall")
        for side in have:
            d = data[side]
            v, sd = d.get(key), d.get(key + "_sd")
            if not _finite(v):
                continue
            st = STYLE[side]
            ax.errorbar([d["rpm"]], [v], yerr=[sd] if _finite(sd) else None, fmt=st["marker"],
                        color=st["color"], ms=8, capsize=4, lw=1.5, zorder=5,
                        label=f"{_label(d, side)} ($\\pm\\sigma$, {d.get('passes', 0)} passes)")
        ax.set_xlabel(r"rotation speed $\omega$ (rpm)")
        ax.set_ylabel(title + " (1)")
        ax.set_title(title)
        ax.grid(alpha=0.25)
    handles, labels = axes[0].get_legend_handles_labels()
    axes[0].legend(handles, labels, fontsize=7, loc="best")
    if paper:
        fig.suptitle("Residence times; " + _paper_label(paper).replace("\n", " "), fontsize=8.5)
    return fig


def fig_spread(data):
    """Seed spread: replica - simulation next to simulation - experiment, per drift bin and per
    band rotation, each with its combined uncertainty (the z*u band shaded for the replicas)."""
    panels = [(f, data[f]) for f in ("drift", "band") if data.get(f) and data[f].get("x")]
    if not panels:
        return None
    fig, axes = plt.subplots(1, len(panels), figsize=(6.0 * len(panels), 4.6),
                             constrained_layout=True, squeeze=False)
    for ax, (family, d) in zip(axes[0], panels):
        x = _arr(d["x"])
        width = (np.min(np.diff(np.sort(x))) if x.size > 1 else 1.0) * 0.18
        es, eu = _arr(d["exp_sim"]), _arr(d["exp_sim_u"])
        z = d.get("z", 1.96)
        ok = np.isfinite(es)
        if ok.any():
            ax.errorbar(x[ok] - width, es[ok], yerr=z * eu[ok], fmt="o", color="#1a1a1a",
                        mfc="white", ms=6, capsize=3, label=f"simulation $-$ experiment ($\\pm${z:.2f} u)")
        for k, (ss, su) in enumerate(zip(d.get("sim_sim", []), d.get("sim_sim_u", []))):
            ss, su = _arr(ss), _arr(su)
            good = np.isfinite(ss)
            if not good.any():
                continue
            lab = (d.get("replica_labels") or ["replica"] * (k + 1))[k]
            ax.errorbar(x[good] + width * (1 + k), ss[good], yerr=z * su[good], fmt="D",
                        color=REPLICA_COLOR, mfc="white", ms=5, capsize=3,
                        label=f"{lab} $-$ simulation ($\\pm${z:.2f} u)")
        ax.axhline(0.0, color="0.6", lw=0.8)
        r = d.get("chance_ratio")
        rtxt = f"chance ratio R = {r:.2f}" if _finite(r) else "no replica pair"
        if family == "drift":
            ax.set_xlabel(r"bin centre $z/w$ (1)")
            ax.set_ylabel(r"difference in mean $\Delta z/d$ (1)")
            ax.set_title(f"Drift per pass, bin by bin ({rtxt})", fontsize=10)
        else:
            ax.set_xlabel("tumbler rotations (1)")
            ax.set_ylabel("difference in band centre (cm)")
            ax.set_title(f"Band centre ({rtxt})", fontsize=10)
        ax.legend(fontsize=7.5, loc="best")
        ax.grid(alpha=0.25)
    return fig


# ---- accuracy vs time, one figure per knob ----------------------------------------------------

# Label offsets tried around a point (points; near ones first), then farther ones with a
# leader line.
_NEAR = [(9, 5), (9, -14), (-9, 5), (-9, -14), (0, 10), (0, -18)]
_FAR = [(18, 18), (18, -24), (-18, 18), (-18, -24), (0, 26), (0, -32), (34, 4), (-34, 4),
        (30, 30), (30, -36), (-30, 30), (-30, -36), (0, 42), (0, -48)]


def _overlaps(bb, boxes, pad=1.0):
    for o in boxes:
        if (bb.x0 - pad < o.x1 and bb.x1 + pad > o.x0 and
                bb.y0 - pad < o.y1 and bb.y1 + pad > o.y0):
            return True
    return False


def place_labels(ax, xs, ys, texts, fontsize=8, obstacles=None, big=None, segments=None):
    """Labels each point (xs[i], ys[i]) with texts[i] where the label collides with no other
    label, no point and no legend, and stays inside the axes: near offsets first, then farther
    ones with a leader line. A label that fits nowhere is left out (the table beside the figure
    names every value). Returns the number of labels left out."""
    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    axbox = ax.get_window_extent(renderer)
    boxes = list(obstacles or [])
    leg = ax.get_legend()
    if leg is not None:
        boxes.append(leg.get_window_extent(renderer))
    # Every point is an obstacle (a square of ~5 px around it), and so is the line joining
    # them (small squares every few pixels along each segment).
    pts = ax.transData.transform(np.column_stack([xs, ys])) if len(xs) else np.zeros((0, 2))
    from matplotlib.transforms import Bbox
    r = 5.0 * fig.dpi / 100.0
    for i, (px, py) in enumerate(pts):
        rr = 1.6 * r if big is not None and big[i] else r
        boxes.append(Bbox([[px - rr, py - rr], [px + rr, py + rr]]))
    q = 1.5 * fig.dpi / 100.0
    lines = list(zip(pts[:-1], pts[1:]))
    for (a, b) in segments or []:
        lines.append(tuple(ax.transData.transform(np.array([a, b], dtype=float))))
    for (x0, y0), (x1, y1) in lines:
        n = int(np.hypot(x1 - x0, y1 - y0) / (3 * q)) + 1
        for t in np.linspace(0.0, 1.0, n + 1):
            cx, cy = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
            boxes.append(Bbox([[cx - q, cy - q], [cx + q, cy + q]]))
    left_out = 0
    for x, y, t in zip(xs, ys, texts):
        placed = False
        for far, offsets in ((False, _NEAR), (True, _FAR)):
            for dx, dy in offsets:
                ha = "left" if dx > 0 else ("right" if dx < 0 else "center")
                kw = {}
                if far:
                    kw["arrowprops"] = dict(arrowstyle="-", color="0.45", lw=0.7,
                                            shrinkA=0, shrinkB=3)
                a = ax.annotate(t, (x, y), xytext=(dx, dy), textcoords="offset points",
                                fontsize=fontsize, ha=ha, va="bottom", zorder=8,
                                bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none",
                                          alpha=0.85), **kw)
                a.set_in_layout(False)
                # The text's own box (an Annotation's extent includes its leader line).
                a.update_positions(renderer)
                bb = matplotlib.text.Text.get_window_extent(a, renderer)
                inside = (bb.x0 >= axbox.x0 + 1 and bb.x1 <= axbox.x1 - 1 and
                          bb.y0 >= axbox.y0 + 1 and bb.y1 <= axbox.y1 - 1)
                if inside and not _overlaps(bb, boxes):
                    boxes.append(bb)
                    placed = True
                    break
                a.remove()
            if placed:
                break
        left_out += 0 if placed else 1
    return left_out


def _log_ticks(axis, lo, hi):
    """Readable ticks on a log axis: 1-2-5 steps as plain numbers when it spans < 3 decades."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
    if lo > 0 and hi / lo < 1e3:
        axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())


def _finite(v):
    return isinstance(v, (int, float)) and np.isfinite(v)


def _log_range(vals, ratio):
    v = [x for x in vals if _finite(x)]
    return bool(v) and min(v) > 0 and max(v) / min(v) > ratio


def fig_knob(k):
    """One knob: each metric against the time metric, points in knob order, the default ringed,
    reference costs (e.g. one engine step) as vertical lines."""
    metrics = k.get("metrics") or []
    rows = k.get("rows") or []
    if not metrics or not rows:
        return None
    n = len(metrics)
    ncols = 1 if n <= 2 else 2
    nrows = (n + ncols - 1) // ncols
    width = 7.4 if ncols == 1 else 11.0
    height = (4.3 if n == 1 else 3.7) * nrows + 0.4
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height), constrained_layout=True,
                             squeeze=False)
    unit = f" ({k.get('time_unit')})" if k.get("time_unit") else ""
    tlabel = (k.get("time_label") or "time") + unit
    refs = [r for r in rows if r.get("reference") and _finite(r.get("time"))]
    vals = [r for r in rows if not r.get("reference")]
    times = [r.get("time") for r in rows if _finite(r.get("time"))]
    xlog = _log_range(times, 2.0)  # log time axis (the issue: log axes) unless the times lie within 2x
    # One time axis for every panel (the same knob values cost the same), with room for labels.
    xlim = None
    if times:
        lo, hi = min(times), max(times)
        if xlog:
            f = (hi / lo) ** 0.12
            xlim = (lo / f, hi * f)
        else:
            span = hi - lo if hi > lo else (abs(hi) or 1.0)
            xlim = (lo - 0.12 * span, hi + 0.12 * span)
    knob_unit = f" [{k['unit']}]" if k.get("unit") else ""
    for i, m in enumerate(metrics):
        ax = axes[i // ncols][i % ncols]
        key = m["key"]
        pts = [(r["time"], r["metrics"].get(key), (r.get("ci") or {}).get(key), r)
               for r in vals if _finite(r.get("time")) and _finite(r["metrics"].get(key))]
        munit = f" ({m['unit']})" if m.get("unit") else ""
        ax.set_title(textwrap.fill(m.get("label", key) + munit, 60), fontsize=9.5)
        ax.set_xlabel(textwrap.fill(tlabel, 70), fontsize=9)
        ax.set_ylabel(("error" if m.get("kind", "error") == "error" else "value") + munit, fontsize=9)
        ax.grid(alpha=0.25, which="both")
        if xlog:
            ax.set_xscale("log")
        for r in refs:
            ax.axvline(r["time"], color="#2b6cb0", ls="--", lw=1.1, zorder=1,
                       label=f"reference: {r['value']}")
        if xlim:
            ax.set_xlim(*xlim)
            if xlog:
                _log_ticks(ax.xaxis, *xlim)
        if not pts:
            ax.text(0.5, 0.5, "not measured", transform=ax.transAxes, ha="center", va="center",
                    color="0.4")
            continue
        x = np.array([p[0] for p in pts], dtype=float)
        y = np.array([p[1] for p in pts], dtype=float)
        ci = np.array([p[2] if _finite(p[2]) else 0.0 for p in pts], dtype=float)
        is_error = m.get("kind", "error") == "error"
        ylog = is_error and _log_range(list(y), 20.0) and np.all(y - ci > 0)
        if ylog:
            ax.set_yscale("log")
        ax.plot(x, y, "-", color="#d9730d", lw=1.3, zorder=3)
        if np.any(ci > 0):
            ax.errorbar(x, y, yerr=ci, fmt="none", ecolor="#d9730d", elinewidth=1.0, capsize=3,
                        zorder=3, label="95 % interval")
        ax.plot(x, y, "o", color="#d9730d", mec="#7a3a00", ms=5.5, zorder=4)
        defaults = [p for p in pts if p[3].get("default")]
        for p in defaults:
            ax.plot([p[0]], [p[1]], "o", ms=14, mfc="none", mec="#1a1a1a", mew=1.6, zorder=5,
                    label=f"default: {p[3]['value']}")
        # Room for the labels: 12 % margins (in log space on log axes).
        def pad(lo, hi, log):
            if log:
                return lo / (hi / lo) ** 0.14 if hi > lo else lo / 3, hi * (hi / lo) ** 0.14 if hi > lo else hi * 3
            span = hi - lo if hi > lo else (abs(hi) if hi else 1.0)
            return lo - 0.14 * span, hi + 0.14 * span
        ylo, yhi = float(np.min(y - ci)), float(np.max(y + ci))
        if ylog:
            ylo, yhi = float(np.min(y)), float(np.max(y))
        ax.set_ylim(*pad(ylo, yhi, ylog))
        if ylog:
            _log_ticks(ax.yaxis, *ax.get_ylim())
        if defaults or refs or np.any(ci > 0):
            # Below the axes: the plot area stays free for the points and their labels.
            ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3,
                      frameon=False)
        missing = [r["value"] for r in vals if not (_finite(r.get("time")) and _finite(r["metrics"].get(key)))]
        obstacles = []
        if missing:
            t = ax.text(0.99, 0.015, textwrap.fill("not measured: " + ", ".join(missing), 50),
                        transform=ax.transAxes, ha="right", va="bottom", fontsize=7, color="0.35")
            fig.canvas.draw()
            obstacles.append(t.get_window_extent(fig.canvas.get_renderer()))
        bars = [((p[0], p[1] - c), (p[0], p[1] + c)) for p, c in zip(pts, ci) if c > 0]
        place_labels(ax, x, y, [p[3]["value"] for p in pts], obstacles=obstacles,
                     big=[bool(p[3].get("default")) for p in pts], segments=bars)
    for j in range(n, nrows * ncols):
        axes[j // ncols][j % ncols].set_visible(False)
    fig.suptitle(f"{k.get('benchmark', '')}: {k.get('name', '')}{knob_unit}", fontsize=11)
    return fig


FIGURES = [
    ("drift", "drift", fig_drift,
     "Axial drift per pass: individual displacements, bin means with 95 % confidence "
     "intervals and the weighted polynomial fit (paper Fig. 8a)."),
    ("band", "band", fig_band, "Band centre vs tumbler rotations (paper Fig. 5)."),
    ("section_images", "sections", fig_section_images,
     "Cross sections: experiment photo and simulation render side by side (paper Fig. 2)."),
    ("section_band", "sections", fig_section_band,
     "Band edges vs depth in the yz cut planes (paper Fig. 2, measured)."),
    ("master", "master", fig_master,
     "Normalised master curves, z_max and dz_max from each side's fit (paper Fig. 12)."),
    ("residence", "residence", fig_residence,
     "Residence times tau/T and tau_fl/T (mean +- sd over passes) against the rotation speed, "
     "with the paper's Table II."),
    ("repose", "repose", fig_repose,
     "Dynamic angle of repose of each run, with the paper's value."),
    ("trajectory", "trajectory", fig_trajectory,
     "Mean trajectory through the run's mean velocity field, side and top views, coloured by "
     "rotations (paper Figs. 6 and 9)."),
    ("spread", "spread", fig_spread,
     "Seed spread: replica - simulation (chance alone) next to simulation - experiment."),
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
    jobs = [(name, func, spec.get(key), caption) for name, key, func, caption in FIGURES]
    for k in spec.get("knobs") or []:
        jobs.append((k["figure"], fig_knob, k,
                     f"{k.get('benchmark', '')}: {k.get('name', '')} - each value's error against "
                     f"{k.get('time_label', 'time')}, joined in knob order; the default ringed."))
    for name, func, data, caption in jobs:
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
