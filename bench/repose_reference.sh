#!/usr/bin/env bash
# repose_reference.sh -- the independent reference of the repose test (tests/slow/repose_test.cpp):
# the test's scene (D = 4 cm smooth sphere, f = 30 %, d = 2 mm, 30 rpm, Table I material,
# dt = t_c / 10, 1.6 s of rotation, snapshots every 0.1 s) run in LIGGGHTS 3.8 (`tumbler export
# liggghts`, the same beads, contact numbers and settling rule) and, for the run-to-run spread,
# in tumbler with several seeds. Every run's angle of repose is measured the same way: `tumbler
# observe --repose` (sim/free_surface.h FitFreeSurface, the fit the test uses), the mean of the
# snapshots at t >= 0.6 s (11 of them), in degrees.
# Prints one line per run, then the LIGGGHTS mean and the spread (sd over the tumbler seeds), the
# numbers the test's comment and constants hold.
#
# Knobs: W (work dir, default /tmp/tumbler-repose-reference), TUMBLER (binary), NP (LIGGGHTS
#        ranks, default 2), SEEDS (tumbler seeds, default "11 12 13 14 15"), LIGGGHTS_SEEDS
#        (default "11 12"), NICE (10).
# Arguments: --help; --dry-run (install/find the peer and the binary, write the scene, stop).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/bench/peers_common.sh"
peers_args "$@"
W=${W:-/tmp/tumbler-repose-reference}
NP=${NP:-2}
SEEDS=${SEEDS:-"11 12 13 14 15"}
LIGGGHTS_SEEDS=${LIGGGHTS_SEEDS:-"11 12"}
NICE=${NICE:-10}
PY=/usr/bin/python3
mkdir -p "$W"
peers_install "repose_reference" liggghts mpirun
peers_require_tumbler "repose_reference"

scene() {  # the repose test's scene (tests/data/repose_scene.toml) with the given seed
  sed "s/^seed = .*/seed = $1/" "$ROOT/tests/data/repose_scene.toml"
}
scene 11 > "$W/scene_11.toml"
: > "$W/results.txt"
peers_dry_run_exit "repose_reference"

angle() {  # mean angle (deg) of the run's free_surface table at t >= 0.6 s
  "$TUMBLER" observe "$1" --repose -o "$1.obs.h5" --json -q > /dev/null
  $PY - "$1.obs.h5" <<'EOF'
import math, sys
import h5py
with h5py.File(sys.argv[1], "r") as f:
    g = f["/observations/free_surface"]
    t, a, ok = g["time"][()], g["angle"][()], g["ok"][()]
v = [math.degrees(x) for x, s, k in zip(a, t, ok) if s >= 0.6 - 1e-9 and k]
print(f"{sum(v) / len(v):.3f} {len(v)}")
EOF
}

echo "| engine | seed | angle of repose (deg) | snapshots |"
echo "|---|---|---|---|"
for s in $LIGGGHTS_SEEDS; do
  scene "$s" > "$W/scene_$s.toml"
  rm -rf "$W/lig_$s"
  "$TUMBLER" export liggghts "$W/scene_$s.toml" -o "$W/lig_$s" --ranks "$NP" --json > "$W/lig_$s.export.json"
  ( cd "$W/lig_$s" && NP="$NP" MPIRUN_FLAGS=--oversubscribe nice -n "$NICE" sh run.sh > liggghts.out 2>&1 )
  "$TUMBLER" import liggghts "$W"/lig_$s/dump.*.liggghts -o "$W/lig_$s.h5" --json > /dev/null
  read -r a n < <(angle "$W/lig_$s.h5")
  echo "| LIGGGHTS 3.8 | $s | $a | $n |" | tee -a "$W/results.txt"
done
for s in $SEEDS; do
  scene "$s" > "$W/scene_$s.toml"
  nice -n "$NICE" "$TUMBLER" sim "$W/scene_$s.toml" -o "$W/tum_$s.h5" --threads 1 --json -q > /dev/null
  read -r a n < <(angle "$W/tum_$s.h5")
  echo "| tumbler | $s | $a | $n |" | tee -a "$W/results.txt"
done
$PY - "$W/results.txt" <<'EOF'
import statistics, sys
rows = [l.split("|") for l in open(sys.argv[1]) if l.startswith("|")]
lig = [float(r[3]) for r in rows if "LIGGGHTS" in r[1]]
tum = [float(r[3]) for r in rows if "tumbler" in r[1]]
print(f"LIGGGHTS mean {statistics.mean(lig):.2f} deg over {len(lig)} seeds"
      + (f", sd {statistics.stdev(lig):.2f}" if len(lig) > 1 else ""))
print(f"tumbler  mean {statistics.mean(tum):.2f} deg over {len(tum)} seeds, sd {statistics.stdev(tum):.2f} "
      f"(run-to-run spread of one run's mean)")
EOF
