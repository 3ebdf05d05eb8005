#!/usr/bin/env bash
# dem_vs_peers.sh -- tumbler's DEM engine side by side with LIGGGHTS 3.8 and LAMMPS (GRANULAR)
# on the paper's rotating sphere: D = 4 and 8 cm, d = 2 mm, Table I material with
# k_n and damping from t_c = 1e-4 s, e = 0.87 (appendix B), k_t = 2/7 k_n, f = 30 %, 15 rpm,
# dt = 2e-6 s, 10,000 timed steps from the SAME settled, rotating bed, output off.
#
#   bash bench/dem_vs_peers.sh            (from a fresh Debian 12 machine, as root)
#
# 1. installs the peers through the project's set-up (bash scripts/setup.sh peers) when missing;
# 2. runs the peers on the decks in bench/peers/ (LIGGGHTS: fill.liggghts pours and spins up the
#    bed, NPREP = 100,000 steps at dt = 1e-5 s on 1 rank, untimed; rotate.liggghts is the timed
#    run from its restart; LAMMPS: rotate.lammps from the same bed converted to a data file,
#    an analytic turning-sphere wall);
# 3. runs `tumbler sim` on the same bed: the LIGGGHTS spin-up state converted to an explicit
#    tumbler scene ([[particle]] entries with positions, velocities, spins; a [[wall]] sphere
#    turning at 15 rpm), axes turned from the peers' (rotation y, gravity -z) to tumbler's
#    (rotation z, gravity -y) by (x, y, z) -> (-x, z, y);
# 4. prints ONE table: particle-steps/s (median of REPS, the engine's own rotation-phase timer:
#    LIGGGHTS/LAMMPS "Loop time", tumbler `particle_steps_per_second`), per core, peak RSS
#    (/usr/bin/time -v, the largest process), ratio to each peer at the same core count;
#    and the physics check: mean translational kinetic energy over the timed window (sampled
#    every 1000 steps) and the free-surface angle at its end, tumbler vs LIGGGHTS, within 10 %.
#
# Knobs: W (work dir, default /tmp/tumbler-dem-vs-peers), REPS=3, SIZES="4 8", THREADS="1 2",
#        NSTEPS=10000, TUMBLER (binary; default build/release/app/tumbler, else build/*/app/tumbler),
#        SKIP_PEERS=1 (reuse $W/peers), NICE=0 (niceness of every run),
#        NPREP=100000, DTPREP=1e-5 (the untimed LIGGGHTS fill + spin-up, 1 rank),
#        PEER_RANKS (default THREADS), PEER_ENGINES="liggghts lammps" (which peer runs to (re)do).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
W=${W:-/tmp/tumbler-dem-vs-peers}
REPS=${REPS:-3}
SIZES=${SIZES:-"4 8"}
THREADS=${THREADS:-"1 2"}
NSTEPS=${NSTEPS:-10000}
NICE=${NICE:-0}
PY=/usr/bin/python3
mkdir -p "$W/tumbler"

DECKS="$ROOT/bench/peers"

# ---- 1. peers installed? -------------------------------------------------------------------
if ! command -v liggghts >/dev/null || ! command -v lmp >/dev/null || ! command -v mpirun >/dev/null \
   || [ ! -x /usr/bin/time ]; then
  echo "dem_vs_peers: installing the peers (bash scripts/setup.sh peers)" >&2
  bash "$ROOT/scripts/setup.sh" peers
fi
if [ -z "${TUMBLER:-}" ]; then
  for t in "$ROOT/build/release/app/tumbler" "$ROOT"/build/*/app/tumbler; do [ -x "$t" ] && TUMBLER="$t" && break; done
fi
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)" | tee "$W/versions.txt"

# ---- 2. the peers -----------------------------------------------------------------------------
# The fill + spin-up (not timed) runs on ONE rank: on a shared machine two busy-polling MPI ranks
# slow the untimed part by orders of magnitude. Then, per size, engine, rank count and repetition,
# the timed rotation from the same bed, under /usr/bin/time -v (peak RSS).
MPIRUN=(mpirun --allow-run-as-root)
if [ "${SKIP_PEERS:-0}" != 1 ]; then
  mkdir -p "$W/peers"
  {
    echo "liggghts: $(dpkg-query -W -f='${Version}' liggghts 2>/dev/null)"
    echo "lammps:   $(dpkg-query -W -f='${Version}' lammps 2>/dev/null)"
    echo "cpu:      $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //') x $(nproc)"
  } >> "$W/versions.txt"
  for S in $SIZES; do
    D=$(awk -v s="$S" 'BEGIN{printf "%.6g", s/100}')
    R=$(awk -v d="$D" 'BEGIN{printf "%.6g", d/2}')
    N=$(awk -v d="$D" 'BEGIN{printf "%d", 0.30*0.6*(d/0.002)^3 + 0.5}')   # f * packing * (D/d)^3
    [ -f "$W/peers/sphere_D$S.stl" ] || $PY "$DECKS/peer_tools.py" stl "$R" "$W/peers/sphere_D$S.stl"
    if [ ! -f "$W/peers/prep_D$S.restart" ]; then
      echo "-- fill + spin-up D$S: $N beads, ${NPREP:-100000} steps at ${DTPREP:-1e-5} s, 1 rank" >&2
      ( cd "$DECKS" && nice -n "$NICE" liggghts -in fill.liggghts -var D "$D" -var N "$N" -var stl "$W/peers/sphere_D$S.stl" \
          -var rpm 15 -var dt "${DTPREP:-1e-5}" -var nsteps "${NPREP:-100000}" -var restart "$W/peers/prep_D$S.restart" \
          -var state "$W/peers/state_D$S.dump" -log "$W/peers/prep_D$S.log" > "$W/peers/prep_D$S.out" 2>&1 ) \
        || { echo "dem_vs_peers: LIGGGHTS fill failed (D$S): $W/peers/prep_D$S.out" >&2; continue; }
    fi
    $PY "$DECKS/peer_tools.py" lmpdata "$W/peers/state_D$S.dump" "$W/peers/state_D$S.data" \
      "$(awk -v r="$R" 'BEGIN{printf "%.6g", 1.05*r}')"
    for E in ${PEER_ENGINES:-liggghts lammps}; do
      for NP in ${PEER_RANKS:-$THREADS}; do
        for REP in $(seq 1 "$REPS"); do
          tag="bench_${E}_D${S}_np${NP}_r${REP}"
          launch=(); [ "$NP" = 1 ] || launch=("${MPIRUN[@]}" -np "$NP")
          final=(-var dump 0)   # the first 1-rank run also writes its end state (the physics check)
          if [ "$NP" = 1 ] && [ "$REP" = 1 ]; then final=(-var dump 1 -var final "$W/peers/${E}_end_D$S.dump"); fi
          if [ "$E" = liggghts ]; then
            cmd=("${launch[@]}" liggghts -in rotate.liggghts -var restart "$W/peers/prep_D$S.restart"
                 -var stl "$W/peers/sphere_D$S.stl" -var rpm 15 -var nsteps "$NSTEPS" "${final[@]}" -log "$W/peers/$tag.log")
          else
            cmd=("${launch[@]}" lmp -in rotate.lammps -var data "$W/peers/state_D$S.data" -var D "$D"
                 -var rpm 15 -var nsteps "$NSTEPS" "${final[@]}" -log "$W/peers/$tag.log")
          fi
          echo "-- $tag" >&2
          ( cd "$DECKS" && nice -n "$NICE" /usr/bin/time -v -o "$W/peers/$tag.time" timeout 1800 "${cmd[@]}" \
              > "$W/peers/$tag.out" 2>&1 ) || echo "   FAILED (see $W/peers/$tag.out)" >&2
        done
      done
    done
  done
fi

# ---- 3. tumbler on the same bed ---------------------------------------------------------------
[ -x "${TUMBLER:-}" ] || { echo "dem_vs_peers: no tumbler binary (bash scripts/setup.sh build); set TUMBLER=" >&2; exit 2; }
echo "tumbler: $TUMBLER ($("$TUMBLER" --version 2>/dev/null || true))" | tee -a "$W/versions.txt"
for S in $SIZES; do
  D=$(awk -v s="$S" 'BEGIN{printf "%.6g", s/100}')
  [ -f "$W/peers/state_D$S.dump" ] || { echo "no LIGGGHTS state for D$S ($W/peers/state_D$S.dump)" >&2; continue; }
  for kind in timed phys; do
    $PY - "$W/peers/state_D$S.dump" "$D" "$NSTEPS" "$kind" > "$W/tumbler/scene_D${S}_$kind.toml" <<'EOF'
import sys
path, D, nsteps, kind = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
lines = open(path).read().splitlines()
start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
n = int(lines[max(i for i, l in enumerate(lines) if l.startswith("ITEM: NUMBER OF ATOMS")) + 1])
cols = lines[start].split()[2:]
c = {k: j for j, k in enumerate(cols)}
rows = sorted((lines[start + 1 + k].split() for k in range(n)), key=lambda r: int(r[c["id"]]))
dt = 2e-6
print("# The peers' settled, rotating bed (LIGGGHTS prep restart) as an explicit tumbler scene.")
print("# Axes: peers (rotation y, gravity -z) -> tumbler (rotation z, gravity -y): (x, y, z) -> (-x, z, y).")
print("gravity = [0.0, -9.81, 0.0]\nseed = 1\n[material]\ndensity = 1308.0\nfriction = 0.7\nrestitution = 0.87")
print("collision_time = 1e-4\n[integration]\ndt = %.17g\nduration = %.17g" % (dt, nsteps * dt))
print("[output]")
if kind == "phys":
    print("snapshot_interval = %.17g" % (1000 * dt))
print("[[wall]]\ntype = \"sphere\"\ndiameter = %.17g\nrpm = 15.0" % D)
def t(r, a, b, cc):
    x, y, z = float(r[c[a]]), float(r[c[b]]), float(r[c[cc]])
    return "[%.17g, %.17g, %.17g]" % (-x, z, y)
for r in rows:
    print("[[particle]]\nposition = %s\nvelocity = %s\nangular_velocity = %s\ndiameter = %.17g" % (
        t(r, "x", "y", "z"), t(r, "vx", "vy", "vz"), t(r, "omegax", "omegay", "omegaz"), 2 * float(r[c["radius"]])))
EOF
  done
  for T in $THREADS; do
    for REP in $(seq 1 "$REPS"); do
      tag="tumbler_D${S}_t${T}_r${REP}"
      echo "-- $tag" >&2
      nice -n "$NICE" /usr/bin/time -v -o "$W/tumbler/$tag.time" "$TUMBLER" sim "$W/tumbler/scene_D${S}_timed.toml" \
        -o "$W/tumbler/$tag.h5" --threads "$T" --json -q > "$W/tumbler/$tag.json" 2> "$W/tumbler/$tag.err" \
        || echo "   FAILED (see $W/tumbler/$tag.err)" >&2
      rm -f "$W/tumbler/$tag.h5" "$W/tumbler/$tag.xdmf"
    done
  done
  nice -n "$NICE" "$TUMBLER" sim "$W/tumbler/scene_D${S}_phys.toml" -o "$W/tumbler/phys_D$S.h5" --threads 1 --json -q \
    > "$W/tumbler/phys_D$S.json" 2> "$W/tumbler/phys_D$S.err" || echo "   physics run FAILED (D$S)" >&2
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$W/versions.txt"

# ---- 4. one table + the physics check -------------------------------------------------------------
$PY - "$W" "$SIZES" "$THREADS" <<'EOF'
import glob, json, math, os, re, statistics, sys
W, sizes, threads = sys.argv[1], sys.argv[2].split(), [int(t) for t in sys.argv[3].split()]
RHO, DP = 1308.0, 0.002

def rss_mb(path):
    try:
        m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(path).read())
        return int(m.group(1)) / 1024.0 if m else float("nan")
    except OSError:
        return float("nan")

def peer(engine, S, np_):
    vals, rss = [], []
    for log in glob.glob(os.path.join(W, "peers", "bench_%s_D%s_np%d_r*.log" % (engine, S, np_))):
        loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", open(log).read())
        if not loops:
            continue
        t, _, steps, atoms = loops[-1]
        vals.append(int(atoms) * int(steps) / float(t))
        rss.append(rss_mb(log[:-4] + ".time"))
    return vals, rss

def tumbler(S, T):
    vals, rss = [], []
    for js in glob.glob(os.path.join(W, "tumbler", "tumbler_D%s_t%d_r*.json" % (S, T))):
        try:
            j = json.load(open(js))
        except (OSError, ValueError):
            continue
        vals.append(float(j["particle_steps_per_second"]))
        rss.append(rss_mb(js[:-5] + ".time"))
    return vals, rss

med = lambda v: statistics.median(v) if v else float("nan")
rows, best = [], {}
for S in sizes:
    for T in threads:
        for eng in ("tumbler", "liggghts", "lammps"):
            v, r = tumbler(S, T) if eng == "tumbler" else peer(eng, S, T)
            best[(eng, S, T)] = med(v)
            rows.append((eng, S, T, len(v), med(v), med(v) / T, max(r) if r else float("nan"),
                         (min(v), max(v)) if v else (float("nan"), float("nan"))))
print("| engine | D (cm) | threads/ranks | runs | particle-steps/s (median) | per core | peak RSS MB | "
      "tumbler / this peer | spread (min-max) |")
print("|---|---|---|---|---|---|---|---|---|")
for eng, S, T, n, pss, pc, rss, (lo, hi) in rows:
    ratio = "-" if eng == "tumbler" else "%.2f" % (best[("tumbler", S, T)] / pss if pss == pss and pss > 0 else float("nan"))
    print("| %s | %s | %d | %d | %.3g | %.3g | %.0f | %s | %.3g-%.3g |" % (eng, S, T, n, pss, pc, rss, ratio, lo, hi))

# ---- physics: same bed, same window ----------------------------------------------------------------
def surface_angle(pts, R):
    """pts: (x, y, z) in tumbler axes. Mid slab |z| < 0.3 R, top bead per dp-wide x bin over the
    central 70 % of the occupied x range, least-squares line y = a x + b: |atan a| in degrees."""
    slab = [p for p in pts if abs(p[2]) < 0.3 * R]
    xs = [p[0] for p in slab]
    x0, x1 = min(xs), max(xs)
    top = {}
    for p in slab:
        b = int((p[0] - x0) / DP)
        if b not in top or p[1] > top[b][1]:
            top[b] = (p[0], p[1])
    span = x1 - x0
    q = [v for v in top.values() if x0 + 0.15 * span <= v[0] <= x1 - 0.15 * span]
    mx = sum(v[0] for v in q) / len(q); my = sum(v[1] for v in q) / len(q)
    a = sum((v[0] - mx) * (v[1] - my) for v in q) / sum((v[0] - mx) ** 2 for v in q)
    return abs(math.degrees(math.atan(a)))

def dump_points(path):
    lines = open(path).read().splitlines()
    s = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    n = int(lines[max(i for i, l in enumerate(lines) if l.startswith("ITEM: NUMBER OF ATOMS")) + 1])
    cols = lines[s].split()[2:]
    c = {k: j for j, k in enumerate(cols)}
    out = []
    for k in range(n):
        r = lines[s + 1 + k].split()
        out.append((-float(r[c["x"]]), float(r[c["z"]]), float(r[c["y"]])))
    return out

def liggghts_ke(log):
    """mean of the thermo 'KinEng' column over the last run (steps 0..N every 1000)."""
    txt = open(log).read()
    blk = txt[txt.rfind("Step Atoms KinEng"):] if "Step Atoms KinEng" in txt else txt[txt.rfind("Step"):]
    vals = []
    for line in blk.splitlines()[1:]:
        f = line.split()
        if len(f) >= 3 and f[0].isdigit():
            vals.append(float(f[2]))
        elif line.startswith("Loop time"):
            break
    return statistics.mean(vals) if vals else float("nan"), len(vals)

print()
print("Physics over the timed window (same bed, same spin-up; tumbler snapshots every 1000 steps, LIGGGHTS thermo every 1000):")
print()
print("| D (cm) | quantity | tumbler | LIGGGHTS | LAMMPS | tumbler vs LIGGGHTS | within 10 %? |")
print("|---|---|---|---|---|---|---|")
try:
    import h5py, numpy as np
except ImportError:
    h5py = None
for S in sizes:
    R = float(S) / 200.0
    h5 = os.path.join(W, "tumbler", "phys_D%s.h5" % S)
    lg = os.path.join(W, "peers", "bench_liggghts_D%s_np1_r1.log" % S)
    ke_t = ang_t = ke_l = ang_l = ang_m = float("nan")
    if h5py and os.path.exists(h5):
        with h5py.File(h5, "r") as f:
            v = f["/particles/all/velocity/value"][()]
            x = f["/particles/all/position/value"][()]
            d = f["/particles/all/diameter"]  # time-independent (N); per frame in files before it
            d = d["value"][()] if isinstance(d, h5py.Group) else np.broadcast_to(d[()], x.shape[:2])
        m = RHO * math.pi * d ** 3 / 6.0
        ke = (0.5 * m[:, :, None] * v ** 2).sum(axis=(1, 2))
        ke_t = float(ke.mean())
        ang_t = surface_angle([tuple(p) for p in x[-1]], R)
    if os.path.exists(lg):
        ke_l, _ = liggghts_ke(lg)
    le = os.path.join(W, "peers", "liggghts_end_D%s.dump" % S)
    if os.path.exists(le):
        ang_l = surface_angle(dump_points(le), R)
    me = os.path.join(W, "peers", "lammps_end_D%s.dump" % S)
    if os.path.exists(me):
        ang_m = surface_angle(dump_points(me), R)
    for name, a, b, c in (("mean KE (J)", ke_t, ke_l, float("nan")), ("surface angle (deg)", ang_t, ang_l, ang_m)):
        rel = (a - b) / b if b == b and b != 0 else float("nan")
        ok = "yes" if abs(rel) <= 0.10 else ("no" if rel == rel else "n/a")
        print("| %s | %s | %.4g | %.4g | %s | %+.1f %% | %s |" % (S, name, a, b, "-" if c != c else "%.4g" % c, 100 * rel, ok))
EOF
