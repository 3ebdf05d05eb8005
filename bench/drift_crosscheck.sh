#!/usr/bin/env bash
# drift_crosscheck.sh -- the axial drift per pass of surface particles at the wall (paper Sec. IV B,
# Fig. 9a) in tumbler and in LIGGGHTS 3.8 on the SAME scene, analysed by the SAME observer.
#
# Scene: sphere D (default 4 cm), f = 30 %, d = 2 mm, 30 rpm (the paper's speed), Table I material,
# smooth wall. `tumbler sim` runs it; `tumbler export liggghts` writes the same beads, contact
# numbers and settling rule as a LIGGGHTS deck (1 rank), `tumbler import liggghts` brings the dumps
# back. Then BOTH H5MD files go through `tumbler observe --passes --repose` (sim/observe/src/observe_passes.cpp:
# fixed-bed stays at the wall, centre within 0.75 d; dz = z(next stay entry) - z(entry)), so any
# difference is the engine's, not the analysis'.
# Table: per |z|/w bin (5 bins of 0.2 w, both hemispheres folded), the mean of dz sign(z) / d
# (> 0: poleward) +- the 95 % CI half width (1.96 standard errors; passes counted as independent),
# the overall mean over 0.2 < |z|/w < 0.8, and each run's mean free-surface angle (observer
# free_surface, frames after the spin-up). Passes whose first stay began before T_SKIP (default
# 0.5 T) are not used.
# Snapshots every SNAP (default T/50 = 0.04 s at 30 rpm: the passes observer's own interval; it
# warns above 0.05 T).
#
# Knobs: W (work dir, default /tmp/tumbler-drift-crosscheck), TUMBLER (binary), D (tumbler diameter,
#        m, 0.04), WALL (smooth; rough: tumbler only, its frozen monolayer), ROTATIONS (2.5), DT (steps per collision time t_c = 1e-4 s, 10 -> dt = 1e-5 s as tests/slow; 20 -> 5e-6 s;
#        the paper: 50), SNAP (s, 0.04), T_SKIP (in T, 0.5), SEED (3), NICE (10),
#        ENGINES ("tumbler liggghts"; a subset reruns only those; existing results are reused by
#        the analysis when REUSE=1).
# Arguments: --help; --dry-run (install/find the peer and the binary, write the scene, stop).
# Peer install, binary lookup and the scene's Table I material and sphere: bench/peers_common.sh.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/bench/peers_common.sh"
peers_args "$@"
W=${W:-/tmp/tumbler-drift-crosscheck}
D=${D:-0.04}
ROTATIONS=${ROTATIONS:-2.5}
DT=${DT:-10}
SNAP=${SNAP:-0.04}
T_SKIP=${T_SKIP:-0.5}
SEED=${SEED:-3}
NICE=${NICE:-10}
ENGINES=${ENGINES:-"tumbler liggghts"}
WALL=${WALL:-smooth}
REUSE=${REUSE:-0}
PY=/usr/bin/python3
mkdir -p "$W"
case " $ENGINES " in *" liggghts "*) peers_install "drift crosscheck" liggghts mpirun ;; esac
peers_require_tumbler "drift crosscheck"

cat > "$W/scene.toml" <<EOF
# Drift cross-check scene: a sphere of D = $D m, 30 % full of 2 mm beads (Table I material), 30 rpm.
gravity = [0.0, -9.81, 0.0]
seed = $SEED
$(peers_table1_material)
$(peers_crosscheck_sphere "$D" "$WALL")
[integration]
steps_per_collision = $DT
rotations = $ROTATIONS
[output]
snapshot_interval = $SNAP
EOF
peers_dry_run_exit "drift crosscheck"

secs() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN{printf "%.0f", b-a}'; }
for e in $ENGINES; do
  if [ "$REUSE" = 1 ] && [ -f "$W/$e.obs.h5" ]; then continue; fi
  start=$(date +%s.%N)
  case $e in
    tumbler)
      echo "== tumbler sim (1 thread, nice $NICE)" >&2
      nice -n "$NICE" "$TUMBLER" sim "$W/scene.toml" -o "$W/tumbler.h5" --threads 1 --json -q > "$W/tumbler_sim.json" ;;
    liggghts)
      echo "== LIGGGHTS (1 rank, nice $NICE)" >&2
      rm -rf "$W/liggghts"
      "$TUMBLER" export liggghts "$W/scene.toml" -o "$W/liggghts" --ranks 1 --json > "$W/export.json"
      ( cd "$W/liggghts" && NP=1 nice -n "$NICE" sh run.sh > liggghts.out 2>&1 )
      "$TUMBLER" import liggghts "$W"/liggghts/dump.*.liggghts -o "$W/liggghts.h5" --json > "$W/import.json"
      rm -f "$W"/liggghts/dump.*.liggghts ;;
    *) echo "drift crosscheck: unknown engine '$e' (tumbler, liggghts)" >&2; exit 2 ;;
  esac
  echo "$(secs "$start")" > "$W/$e.seconds"
  # the same observer on both runs (stored snapshots -> passes + free surface)
  nice -n "$NICE" "$TUMBLER" observe "$W/$e.h5" --passes --repose -o "$W/$e.obs.h5" --json > "$W/$e.observe.json"
done

$PY - "$W" "$D" "$T_SKIP" "$DT" "$ROTATIONS" "$SNAP" "$WALL" <<'EOF'
import json, math, sys
import h5py
import numpy as np
W, D, t_skip, spc, rot, snap = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6]
wall_kind = sys.argv[7]
d, T = 0.002, 2.0
R = D / 2

def level_for_fill(f):
    # sphere: fill = cap volume below y = h over the sphere's volume; solve for h
    lo, hi = -R, R
    for _ in range(100):
        h = 0.5 * (lo + hi)
        v = math.pi * (h + R) ** 2 * (3 * R - (h + R)) / 3 / (4 / 3 * math.pi * R ** 3)
        lo, hi = (h, hi) if v < f else (lo, h)
    return h

h = level_for_fill(0.30)
w = math.sqrt(R * R - h * h)
edges = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]

def stat(v):
    v = np.asarray(v)
    if len(v) < 2:
        return float("nan"), float("nan"), len(v)
    return v.mean(), 1.96 * v.std(ddof=1) / math.sqrt(len(v)), len(v)

# rough wall: the wall particles' centres lie ON the geometric wall, so the wall the beads
# touch is d/2 further in; the re-analysis measures 0.75 d from there
wall_offset = 0.5 if wall_kind == "rough" else 0.0

def independent_passes(path, tol=0.25, depth=0.3, band=0.75, min_stay=0.05):
    # Per bead and frame: in the bed = |v - omega x r| <= tol omega R, or deeper than depth R below
    # the frame's free surface (least-squares plane through the top bead of each d x d column);
    # at the wall = R - |r| <= band d. A stay = a run of consecutive in-bed frames (its start
    # seen, >= min_stay T long, closed by a flowing frame); a wall stay = at the wall in every
    # frame; a pass = two consecutive stays of a bead, both wall stays: dz = z(entry 2) - z(entry 1).
    omega = 2 * math.pi / T
    with h5py.File(path, "r") as f:
        t = f["/particles/all/position/time"][()]
        X = f["/particles/all/position/value"][()]
        V = f["/particles/all/velocity/value"][()]
        sp = f["/particles/all/species"]  # time-independent (N); per frame in files before it
        sp = sp["value"][()] if isinstance(sp, h5py.Group) else sp[()]
    mobile = (sp[0] if sp.ndim > 1 else sp) >= 0  # rough wall: its frozen beads have species < 0
    X, V = X[:, mobile], V[:, mobile]
    nf, n = X.shape[0], X.shape[1]
    bed = np.zeros((nf, n), bool)
    wall = np.zeros((nf, n), bool)
    for k in range(nf):
        x, v = X[k], V[k]
        sb = np.stack([-omega * x[:, 1], omega * x[:, 0], np.zeros(n)], 1)
        dev = np.linalg.norm(v - sb, axis=1)
        key = np.floor(x[:, 0] / d).astype(int) * 100000 + np.floor(x[:, 2] / d).astype(int)
        order = np.lexsort((-x[:, 1], key))
        first = np.ones(n, bool)
        first[1:] = key[order][1:] != key[order][:-1]
        top = x[order][first]
        A = np.stack([np.ones(len(top)), top[:, 0], top[:, 2]], 1)
        c = np.linalg.lstsq(A, top[:, 1], rcond=None)[0]
        below = (c[0] + c[1] * x[:, 0] + c[2] * x[:, 2] - x[:, 1]) / math.sqrt(1 + c[1] ** 2 + c[2] ** 2)
        bed[k] = (dev <= tol * omega * R) | (below > depth * R)
        wall[k] = R - np.linalg.norm(x, axis=1) <= (band + wall_offset) * d
    zs, dzs = [], []
    for i in range(n):
        stays = []  # (t_entry, z_entry, all at wall)
        k = 1
        while k < nf:
            if bed[k, i] and not bed[k - 1, i]:
                j = k
                while j < nf and bed[j, i]:
                    j += 1
                if j < nf and t[j - 1] - t[k] + (t[1] - t[0]) >= min_stay * T:
                    stays.append((t[k], X[k, i, 2], bool(wall[k:j, i].all())))
                k = j
            else:
                k += 1
        for s1, s2 in zip(stays[:-1], stays[1:]):
            if s1[2] and s2[2] and s1[0] >= t_skip * T:
                zs.append(s1[1])
                dzs.append(s2[1] - s1[1])
    return np.array(zs), np.array(dzs)

rows = []
for e, label in (("tumbler", "tumbler"), ("liggghts", "LIGGGHTS 3.8 (1 rank)")):
    path = "%s/%s.obs.h5" % (W, e)
    try:
        f = h5py.File(path, "r")
    except OSError:
        continue
    p = f["/observations/passes"]
    z, dz, t1 = p["z"][()], p["dz"][()], p["t_first"][()]
    keep = t1 >= t_skip * T
    z, dz = z[keep], dz[keep]
    pole = dz * np.sign(z) / d
    a = np.abs(z) / w
    bins = [stat(pole[(a >= lo) & (a < hi)]) for lo, hi in zip(edges[:-1], edges[1:])]
    mid = stat(pole[(a >= 0.2) & (a < 0.8)])
    fs = f["/observations/free_surface"]
    ok = (fs["time"][()] >= t_skip * T) & (fs["ok"][()] != 0)
    ang = np.degrees(fs["angle"][()][ok])
    try:
        sec = open("%s/%s.seconds" % (W, e)).read().strip()
    except OSError:
        sec = "?"
    rows.append((label, len(z), bins, mid, ang.mean() if len(ang) else float("nan"), sec))
    # the same definition re-implemented here from the snapshots (a check of the observer)
    z2, dz2 = independent_passes("%s/%s.h5" % (W, e))
    pole2, a2 = dz2 * np.sign(z2) / d, np.abs(z2) / w
    bins2 = [stat(pole2[(a2 >= lo) & (a2 < hi)]) for lo, hi in zip(edges[:-1], edges[1:])]
    rows.append(("%s, re-analysed (numpy)" % label, len(z2), bins2, stat(pole2[(a2 >= 0.2) & (a2 < 0.8)]),
                 float("nan"), "-"))

print("Scene: sphere D = %.3g m, f = 30 %%, d = 2 mm, 30 rpm, Table I material; dt = t_c/%s; "
      "%s wall; %s rotations; snapshots every %s s; passes after %.2g T; w = %.2f d" % (D, spc, wall_kind, rot, snap, t_skip, w / d))
print("dz sign(z) / d per pass of surface particles at the wall (> 0: poleward), mean +- 95 % CI (n)")
print()
hdr = "| engine | passes used | " + " | ".join("%.1f-%.1f" % (lo, hi) for lo, hi in zip(edges[:-1], edges[1:])) + \
      " | 0.2 < abs(z)/w < 0.8 | free-surface angle (deg) | wall s |"
print(hdr.replace("| 0.0-0.2", "| abs(z)/w: 0.0-0.2"))
print("|" + "---|" * (len(edges) + 4))
for label, n, bins, mid, ang, sec in rows:
    cells = ["%+.2f +- %.2f (%d)" % b for b in bins]
    print("| %s | %d | %s | %+.2f +- %.2f (%d) | %.1f | %s |" % (label, n, " | ".join(cells), mid[0], mid[1], mid[2],
                                                                 ang, sec))
if len(rows) == 4:
    m1, m2 = rows[0][3], rows[2][3]
    diff, ci = m1[0] - m2[0], math.hypot(m1[1], m2[1])
    print()
    print("tumbler - LIGGGHTS over 0.2 < abs(z)/w < 0.8: %+.2f +- %.2f d (95 %% CI)%s" %
          (diff, ci, " -- consistent" if abs(diff) <= ci else " -- DIFFERENT"))
EOF
