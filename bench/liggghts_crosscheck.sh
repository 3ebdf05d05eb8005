#!/usr/bin/env bash
# liggghts_crosscheck.sh -- the same small rotating-sphere scene in tumbler and in LIGGGHTS
# (`tumbler sim` and `tumbler export liggghts` + Debian's LIGGGHTS 3.8 +
# `tumbler import liggghts`, then the same analysis of both H5MD files:
#   - dynamic angle of repose: free-surface slope in the mid slab |z| < 0.3 R (top bead of each
#     d-wide x bin over the central 70 % of the surface, least squares), mean over the frames;
#   - streamwise velocity profile at the equator: beads with |z| < 1.5 d and |x| < 2 d, mean vx
#     in d-high bins of y, mean over the frames: the surface speed and the RMS difference of
#     the two profiles;
#   - tau/T at the equator: the fraction of the wall circle (|z| < 0.3 R, beads within 1.5 d of
#     the wall, 10-degree bins of the angle about z) occupied by beads moving with the wall,
#     next to the core geometry's 1/2 + asin(h/R)/pi.
# Frames: every 0.05 s from t = T_SKIP (default 0.4 s) of rotation to the end. Both engines start
# from the same lattice of beads (the exporter writes tumbler's own fill) and settle by the
# same rule; then the flows are statistically, not bitwise, alike.
# Tolerances (stated, per quantity): angle of repose within 3 degrees; surface speed within
# 25 %; profile RMS difference <= 0.2 of the larger surface speed; tau/T within 0.05.
#
# Knobs: W (work dir, default /tmp/tumbler-liggghts-crosscheck), TUMBLER (binary), NP (LIGGGHTS
#        ranks, default 2), THREADS (tumbler threads, default 1), DURATION (s of rotation, 1.0),
#        T_SKIP (0.4), NICE (10).
# Arguments: --help; --dry-run (install/find the peer and the binary, write the scene, stop).
# Peer install, binary lookup and the scene's Table I material and sphere: bench/peers_common.sh.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/bench/peers_common.sh"
peers_args "$@"
W=${W:-/tmp/tumbler-liggghts-crosscheck}
NP=${NP:-2}
THREADS=${THREADS:-1}
DURATION=${DURATION:-1.0}
T_SKIP=${T_SKIP:-0.4}
NICE=${NICE:-10}
PY=/usr/bin/python3
mkdir -p "$W"
peers_install "crosscheck" liggghts mpirun
peers_require_tumbler "crosscheck"

cat > "$W/scene.toml" <<EOF
# Cross-check scene: a 4 cm sphere, 30 % full of 2 mm beads (Table I material), 30 rpm.
gravity = [0.0, -9.81, 0.0]
seed = 3
$(peers_table1_material)
$(peers_crosscheck_sphere 0.04 smooth)
[integration]
steps_per_collision = 10   # dt = 1e-5 s in both engines
duration = $DURATION
[output]
snapshot_interval = 0.05
EOF
peers_dry_run_exit "crosscheck"

echo "== tumbler sim ($THREADS thread(s))" >&2
start=$(date +%s.%N)
nice -n "$NICE" "$TUMBLER" sim "$W/scene.toml" -o "$W/tumbler.h5" --threads "$THREADS" --json -q > "$W/tumbler_sim.json"
t_tumbler=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}')

echo "== LIGGGHTS ($NP rank(s))" >&2
rm -rf "$W/liggghts"
"$TUMBLER" export liggghts "$W/scene.toml" -o "$W/liggghts" --ranks "$NP" --json > "$W/export.json"
start=$(date +%s.%N)
( cd "$W/liggghts" && NP="$NP" MPIRUN_FLAGS=--oversubscribe nice -n "$NICE" sh run.sh > liggghts.out 2>&1 )
t_liggghts=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}')
"$TUMBLER" import liggghts "$W"/liggghts/dump.*.liggghts -o "$W/liggghts.h5" --json > "$W/import.json"
"$TUMBLER" geometry --shape sphere --diameter 0.04 --fill 0.30 --points 3 --json > "$W/geometry.json"

$PY - "$W" "$T_SKIP" "$t_tumbler" "$t_liggghts" <<'EOF'
import json, math, sys
import h5py
import numpy as np
W, t_skip, t_tum, t_lig = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4]
R, d = 0.02, 0.002
omega = 30.0 * 2 * math.pi / 60.0
geo = json.load(open(W + "/geometry.json"))
prof = geo["profile"]
tau_pred = min(prof, key=lambda p: abs(p["z"]))["tau_over_T"]

def frames(path):
    with h5py.File(path, "r") as f:
        t = f["/particles/all/position/time"][()]
        x = f["/particles/all/position/value"][()]
        v = f["/particles/all/velocity/value"][()]
        sp = f["/particles/all/species"]  # time-independent (N); per frame in files before it
        sp = sp["value"][()] if isinstance(sp, h5py.Group) else np.broadcast_to(sp[()], x.shape[:2])
    keep = t >= t_skip - 1e-9
    return t[keep], x[keep], v[keep], sp[keep]

def angle(x):
    s = x[np.abs(x[:, 2]) < 0.3 * R]
    x0, x1 = s[:, 0].min(), s[:, 0].max()
    b = ((s[:, 0] - x0) / d).astype(int)
    top = {}
    for k, p in zip(b, s):
        if k not in top or p[1] > top[k][1]:
            top[k] = p
    span = x1 - x0
    q = np.array([p for p in top.values() if x0 + 0.15 * span <= p[0] <= x1 - 0.15 * span])
    a = np.polyfit(q[:, 0], q[:, 1], 1)[0]
    return math.degrees(math.atan(a))

def profile(x, v):
    m = (np.abs(x[:, 2]) < 1.5 * d) & (np.abs(x[:, 0]) < 2 * d)
    ybins = np.arange(-R, R + d, d)
    idx = np.digitize(x[m, 1], ybins)
    sums = np.zeros(len(ybins) + 1); cnt = np.zeros(len(ybins) + 1)
    np.add.at(sums, idx, v[m, 0]); np.add.at(cnt, idx, 1)
    return sums, cnt, ybins

def tau(x, v):
    r = np.linalg.norm(x, axis=1)
    rho = np.hypot(x[:, 0], x[:, 1])
    m = (r > R - 1.5 * d) & (np.abs(x[:, 2]) < 0.3 * R)
    th = np.arctan2(x[m, 1], x[m, 0])
    # tangential speed along omega z^ x r (counterclockwise): v . (-y, x)/rho
    vt = (-v[m, 0] * x[m, 1] + v[m, 1] * x[m, 0]) / rho[m]
    co = vt > 0.5 * omega * rho[m]
    bins = np.floor((th + math.pi) / (2 * math.pi) * 36).astype(int) % 36
    occ = np.zeros(36, bool)
    occ[bins[co]] = True
    return occ.mean()

res = {}
for name, path in (("tumbler", W + "/tumbler.h5"), ("LIGGGHTS", W + "/liggghts.h5")):
    t, X, V, _ = frames(path)
    ang = [angle(x) for x in X]
    S = None; C = None
    for x, v in zip(X, V):
        s, c, yb = profile(x, v)
        S = s if S is None else S + s
        C = c if C is None else C + c
    with np.errstate(invalid="ignore", divide="ignore"):
        vx = np.where(C >= 3, S / np.maximum(C, 1), np.nan)
    taus = [tau(x, v) for x, v in zip(X, V)]
    ke = [float((0.5 * 1308 * math.pi * d ** 3 / 6 * (v ** 2).sum())) for v in V]
    top = np.max(np.where(~np.isnan(vx))[0])
    res[name] = dict(frames=len(t), t0=t[0], t1=t[-1], angle=np.mean(ang), angle_sd=np.std(ang), vx=vx,
                     vsurf=vx[top], ysurf=yb[top - 1] + d / 2 if top > 0 else float("nan"),
                     tau=np.mean(taus), tau_sd=np.std(taus), ke=np.mean(ke), n=X.shape[1])
a, b = res["tumbler"], res["LIGGGHTS"]
both = ~np.isnan(a["vx"]) & ~np.isnan(b["vx"])
rms = float(np.sqrt(np.mean((a["vx"][both] - b["vx"][both]) ** 2)))
vref = max(abs(a["vsurf"]), abs(b["vsurf"]))
rows = [
    ("dynamic angle of repose (deg)", a["angle"], b["angle"], abs(a["angle"] - b["angle"]) <= 3.0, "abs. diff <= 3 deg"),
    ("surface speed at the equator, vx (m/s)", a["vsurf"], b["vsurf"],
     abs(a["vsurf"] - b["vsurf"]) <= 0.25 * vref, "within 25 %"),
    ("equator profile RMS difference / surface speed", rms / vref, 0.0, rms <= 0.2 * vref, "<= 0.2"),
    ("tau/T at the equator (geometry: %.3f)" % tau_pred, a["tau"], b["tau"], abs(a["tau"] - b["tau"]) <= 0.05,
     "abs. diff <= 0.05"),
    ("mean kinetic energy (J, translational)", a["ke"], b["ke"], True, "(reported)"),
]
print("Scene: sphere D = 4 cm, f = 0.30, d = 2 mm, 30 rpm, dt = 1e-5 s; %d beads (tumbler) / %d (LIGGGHTS);"
      % (a["n"], b["n"]))
print("frames t = %.2f..%.2f s of rotation (%d each); wall time: tumbler %s s, LIGGGHTS %s s" %
      (a["t0"], a["t1"], a["frames"], t_tum, t_lig))
print()
print("| quantity | tumbler | LIGGGHTS | tolerance | pass |")
print("|---|---|---|---|---|")
for q, x, y, ok, tol in rows:
    print("| %s | %.4g | %s | %s | %s |" % (q, x, "-" if q.startswith("equator profile") else "%.4g" % y, tol,
                                           "yes" if ok else "NO"))
print()
print("angle sd over frames: tumbler %.2f, LIGGGHTS %.2f deg; tau/T sd: %.3f, %.3f" %
      (a["angle_sd"], b["angle_sd"], a["tau_sd"], b["tau_sd"]))
print("equator profile (y bin centre mm: tumbler vx, LIGGGHTS vx in m/s):")
yb = np.arange(-R, R + d, d)
for k in range(1, len(yb)):
    if both[k] or (not np.isnan(a["vx"][k])) or (not np.isnan(b["vx"][k])):
        print("  %6.1f: %8.4f %8.4f" % (1e3 * (yb[k - 1] + d / 2), a["vx"][k], b["vx"][k]))
EOF
