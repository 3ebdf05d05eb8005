#!/usr/bin/python3
"""cone_scaling.py -- what sets the double cones' drift maximum: D_e alone, or the wall slope too.

Fig. 10's inset says the cones' maximum drift per pass grows linearly with D_e, independently of
the wall angle theta. For each cone run (an observation file of `scripts/reproduce_paper.sh`) this
takes the paper's parabola (`tumbler drift --fold --degree 2 --bin-width 5 --json`: its poleward
peak with the 95 % bootstrap interval), the cone's geometry from the file's tumbler line, the mean
free-surface height under the axis h (the free_surface table), and the flowing layer's length
across the tumbler at z, L(z) = 2 sqrt(r(z)^2 - h^2) (r(z): the cone's radius at z), and fits

  D_e       dz_max = a + b D_e      to the cones of one D_p, then predicts the others (the paper's)
  slope*L   dz_max = c tan(theta) L(z_max) / d   (the paper's words, "caused by the axial slope of
            the bounding walls, while the length of the flowing layer determines its magnitude",
            read as a product), one parameter for every cone, and the same with a threshold x0:
            dz_max = c (tan(theta) L(z_max) / d - x0)

each weighted by the peak's interval, and prints the table and each model's chi^2.

Usage: /usr/bin/python3 scripts/cone_scaling.py [--tumbler BIN] [--json OUT] CONE.h5 ...
Needs python3-h5py and python3-numpy (Debian).
"""
import argparse
import json
import math
import os
import re

import h5py
import numpy as np

from tumbler_drift import drift  # scripts/tumbler_drift.py (a script's own folder is on sys.path)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def parabola_peak(tumbler, path):
    j = drift(tumbler, path, "--degree", "2", "--bin-width", "5")
    return j["peak"], j["tumbler"]


def cone(path, tumbler):
    peak, line = parabola_peak(tumbler, path)
    m = re.search(r"De = ([\d.]+) cm, Dp = ([\d.]+) cm, 2W = ([\d.]+) cm, .*d = ([\d.]+) mm.*\(w = ([\d.]+) cm\)", line)
    if not m or not peak.get("found"):
        raise SystemExit(f"cone_scaling: {path}: not a double cone with a poleward peak ({line})")
    de, dp, two_w, d_mm, w = (float(x) for x in m.groups())
    with h5py.File(path, "r") as f:
        h = float(np.mean(f["observations/free_surface/height"][:])) * 100.0  # cm
    re_, rp, half = de / 2, dp / 2, two_w / 2
    tan_theta = (re_ - rp) / half

    def length(z):  # cm
        r = re_ - (re_ - rp) * abs(z) / half
        return 2.0 * math.sqrt(max(r * r - h * h, 0.0))

    z_max = peak["z_over_w"] * w
    lo, hi = peak["dz_interval"]
    return {"file": os.path.basename(path), "De_cm": de, "Dp_cm": dp, "theta_deg": math.degrees(math.atan(tan_theta)),
            "tan_theta": tan_theta, "h_cm": h, "w_cm": w, "d_cm": d_mm / 10.0, "dz_max": peak["dz_over_d"],
            "dz_interval": [lo, hi], "sigma": (hi - lo) / (2 * 1.96), "z_max_over_w": peak["z_over_w"],
            "L_at_z_max_cm": length(z_max), "L_equator_cm": length(0.0)}


def weighted_fit(x_rows, y, s):
    a = np.array(x_rows, dtype=float) / s[:, None]
    coef, *_ = np.linalg.lstsq(a, y / s, rcond=None)
    cov = np.linalg.inv(a.T @ a)
    return coef, cov


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tumbler", default=os.path.join(ROOT, "build/release/app/tumbler"))
    ap.add_argument("--json", help="write the table and the fits here")
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    rows = [cone(p, a.tumbler) for p in a.files]
    y = np.array([r["dz_max"] for r in rows])
    s = np.array([r["sigma"] for r in rows])
    print(f"{'file':22s} {'De':>5s} {'Dp':>5s} {'theta':>6s} {'h cm':>6s} {'L(zmax)':>8s} "
          f"{'dz_max/d [95 %]':>20s} {'z/w':>5s}")
    for r in rows:
        print(f"{r['file']:22s} {r['De_cm']:5.1f} {r['Dp_cm']:5.1f} {r['theta_deg']:6.1f} {r['h_cm']:6.2f} "
              f"{r['L_at_z_max_cm']:8.2f} {r['dz_max']:6.2f} [{r['dz_interval'][0]:.2f}, {r['dz_interval'][1]:.2f}] "
              f"{r['z_max_over_w']:5.2f}")
    fits = {}
    # The paper's: linear in D_e through the cones of the most common D_p, the others predicted.
    dps = [r["Dp_cm"] for r in rows]
    base = max(set(dps), key=dps.count)
    on = np.array([r["Dp_cm"] == base for r in rows])
    if on.sum() >= 3:
        coef, cov = weighted_fit([[1.0, r["De_cm"]] for r, k in zip(rows, on) if k], y[on], s[on])
        pred = np.array([coef[0] + coef[1] * r["De_cm"] for r in rows])
        psd = np.array([math.sqrt(cov[0, 0] + 2 * cov[0, 1] * r["De_cm"] + cov[1, 1] * r["De_cm"] ** 2) for r in rows])
        chi2_on = float(np.sum(((y - pred) / s)[on] ** 2))
        off = [{"file": r["file"], "predicted": float(p), "measured": r["dz_max"],
                "z_score": float((r["dz_max"] - p) / math.hypot(sd, r["sigma"]))}
               for r, p, sd, k in zip(rows, pred, psd, on) if not k]
        fits["De"] = {"a": float(coef[0]), "b_per_cm": float(coef[1]), "b_sigma": float(math.sqrt(cov[1, 1])),
                      "chi2": chi2_on, "dof": int(on.sum()) - 2, "fitted_on_Dp_cm": base, "others": off}
        print(f"D_e:     dz_max = {coef[0]:.3f} + {coef[1]:.3f} ({math.sqrt(cov[1, 1]):.3f}) D_e/cm through D_p = "
              f"{base} cm: chi^2 {chi2_on:.2f} on {int(on.sum()) - 2} dof")
        for o in off:
            print(f"         {o['file']}: predicted {o['predicted']:.2f}, measured {o['measured']:.2f} "
                  f"({o['z_score']:+.1f} sigma)")
    x = np.array([r["tan_theta"] * r["L_at_z_max_cm"] / r["d_cm"] for r in rows])
    coef, cov = weighted_fit([[v] for v in x], y, s)
    chi2 = float(np.sum(((y - coef[0] * x) / s) ** 2))
    fits["slope_times_length"] = {"c": float(coef[0]), "c_sigma": float(math.sqrt(cov[0, 0])), "chi2": chi2,
                                  "dof": len(rows) - 1,
                                  "residuals_sigma": [float(v) for v in (y - coef[0] * x) / s]}
    print(f"slope*L: dz_max = {coef[0]:.4f} ({math.sqrt(cov[0, 0]):.4f}) tan(theta) L(z_max)/d over all: "
          f"chi^2 {chi2:.2f} on {len(rows) - 1} dof")
    # The same with a threshold: dz_max = c (tan(theta) L(z_max)/d - x0), two parameters.
    coef, cov = weighted_fit([[1.0, v] for v in x], y, s)
    chi2 = float(np.sum(((y - coef[0] - coef[1] * x) / s) ** 2))
    x0 = -coef[0] / coef[1]
    fits["slope_times_length_threshold"] = {"c": float(coef[1]), "x0": float(x0), "chi2": chi2, "dof": len(rows) - 2,
                                            "residuals_sigma": [float(v) for v in (y - coef[0] - coef[1] * x) / s]}
    print(f"slope*L with a threshold: dz_max = {coef[1]:.4f} (tan(theta) L(z_max)/d - {x0:.1f}) over all: "
          f"chi^2 {chi2:.2f} on {len(rows) - 2} dof; residuals (sigma) "
          + ", ".join(f"{r['file'].split('.')[0]} {v:+.1f}" for r, v in zip(rows, (y - coef[0] - coef[1] * x) / s)))
    # The controlled pairs: two cones of one theta (D_e and L change) or of one D_e (theta changes):
    # the measured ratio of their maxima (95 %, delta method) against what each model predicts.
    pairs = []
    for i, p in enumerate(rows):
        for q in rows[i + 1:]:
            same_theta = abs(p["theta_deg"] - q["theta_deg"]) < 0.5
            same_de = p["De_cm"] == q["De_cm"]
            if not (same_theta or same_de):
                continue
            lo_, hi_ = (p, q) if p["dz_max"] < q["dz_max"] else (q, p)
            ratio = hi_["dz_max"] / lo_["dz_max"]
            half = 1.96 * ratio * math.hypot(hi_["sigma"] / hi_["dz_max"], lo_["sigma"] / lo_["dz_max"])
            by_de = None
            if "De" in fits:
                f = fits["De"]
                by_de = (f["a"] + f["b_per_cm"] * hi_["De_cm"]) / (f["a"] + f["b_per_cm"] * lo_["De_cm"])
            by_product = (hi_["tan_theta"] * hi_["L_at_z_max_cm"]) / (lo_["tan_theta"] * lo_["L_at_z_max_cm"])
            pairs.append({"larger": hi_["file"], "smaller": lo_["file"], "held": "theta" if same_theta else "De",
                          "ratio": ratio, "ratio_interval": [ratio - half, ratio + half],
                          "predicted_by_De": by_de, "predicted_by_slope_times_length": by_product})
            print(f"pair ({'same theta' if same_theta else 'same D_e'}): {hi_['file']} / {lo_['file']} = "
                  f"{ratio:.2f} [{ratio - half:.2f}, {ratio + half:.2f}]; D_e line predicts "
                  f"{by_de if by_de is None else round(by_de, 2)}, slope*L predicts {by_product:.2f}")
    fits["pairs"] = pairs
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"cones": rows, "fits": fits}, f, indent=2)


if __name__ == "__main__":
    main()
