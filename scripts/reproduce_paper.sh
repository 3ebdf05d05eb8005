#!/usr/bin/env bash
# Runs the paper's own scenes (scenes/paper/, in the order of what they decide), resumably, and
# writes the compact results under results/paper/ (observation tables + /meta, no snapshots).
#
#   bash scripts/reproduce_paper.sh [NAME ...]     (default: every sphere scene, in ORDER below)
#
# Per scene NAME (scenes/paper/NAME.toml; e.g. causes/D04_dt50 for scenes/paper/causes/):
#   1. `tumbler sim` into $WORK/NAME.h5 with checkpoints; a run that was stopped continues from
#      its checkpoint (--resume); a finished run is not run again;
#   2. `tumbler observe` of the stored snapshots after SKIP rotations (the flow's start-up) into
#      results/paper/NAME.h5 (tables + /meta only): passes and repose, and residence when the
#      scene asks for it;
#   3. `tumbler drift --fold` of it into results/paper/NAME.drift.json;
#   4. for a scene with [observe] field, `tumbler trajectory` (Fig. 9: 35 rotations from 0.6 mm
#      below the surface under the axis at z/W = 0.53) into results/paper/NAME.trajectory.h5.
# Progress (with ETA) comes on stderr from tumbler sim; each scene's cost (wall and CPU seconds,
# beads) goes to results/paper/NAME.cost.json and the total is printed at the end.
#
# Knobs: THREADS (default 1: the other core stays free), WORK (default $HOME/tumbler-paper-runs:
# the snapshots, several GB at D = 14 cm), SKIP (rotations left out at the start, default 0.5),
# TUMBLER (the binary; default build/release/app/tumbler), KEEP=0 removes a run's snapshots
# once its results are written.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TUMBLER="${TUMBLER:-$ROOT/build/release/app/tumbler}"
THREADS="${THREADS:-1}"
WORK="${WORK:-$HOME/tumbler-paper-runs}"
SKIP="${SKIP:-0.5}"
KEEP="${KEEP:-1}"
OUT="$ROOT/results/paper"
ORDER=(sphere_D04_f50 sphere_D06_f50 sphere_D08_f50 sphere_D10_f50 sphere_D14_f50 sphere_D14_f30 sphere_D14_f70)
[ -x "$TUMBLER" ] || { echo "reproduce_paper: no tumbler binary at $TUMBLER (bash scripts/setup.sh build)" >&2; exit 2; }
TUMBLER="$(cd "$(dirname "$TUMBLER")" && pwd)/$(basename "$TUMBLER")"  # absolute: step 4 runs in $WORK
mkdir -p "$WORK" "$OUT"
cd "$ROOT"  # scenes by their path in the repository: /meta names them so
names=("$@")
[ ${#names[@]} -gt 0 ] || names=("${ORDER[@]}")
total_wall=0
total_cpu=0
for name in "${names[@]}"; do
  scene="scenes/paper/$name.toml"
  [ -f "$scene" ] || { echo "reproduce_paper: $scene: no such scene" >&2; exit 2; }
  run="$WORK/$name.h5"
  mkdir -p "$(dirname "$run")" "$(dirname "$OUT/$name")"
  if [ -f "$OUT/$name.cost.json" ] && [ -f "$OUT/$name.drift.json" ]; then
    echo "reproduce_paper: $name: done already ($OUT/$name.h5)" >&2
  else
    if [ ! -f "$run" ]; then
      echo "reproduce_paper: $name: simulating ($THREADS thread(s)) -> $run" >&2
      /usr/bin/time -f '%e %U %S %M' -o "$WORK/$name.time" \
        "$TUMBLER" sim "$scene" -o "$run" --threads "$THREADS" --resume --progress-interval 60 --json \
        > "$WORK/$name.sim.json"
      # the run's JSON without this machine's paths (the output file by its name)
      /usr/bin/python3 -c "import json,os,sys; j=json.load(open(sys.argv[1])); j['output']=os.path.basename(j.get('output','')); json.dump(j,open(sys.argv[2],'w'),indent=2)" \
        "$WORK/$name.sim.json" "$OUT/$name.sim.json"
      echo "reproduce_paper: $name: simulated in $(cut -d' ' -f1 "$WORK/$name.time") s" >&2
    fi
    rpm=$(awk -F= '/^rpm/ {sub(/^[ \t]+/, "", $2); sub(/[ \t#].*/, "", $2); print $2; exit}' "$scene")
    rpm=${rpm:-30}
    skip_s=$(awk -v r="$rpm" -v k="$SKIP" 'BEGIN{printf "%.6g", k*60/r}')
    residence=()  # the tracers' residence times, when the scene asks for them (Table II)
    if grep -q '^residence *= *true' "$scene"; then residence=(--residence); fi
    "$TUMBLER" observe "$run" -o "$OUT/$name.h5.tmp" --passes --repose "${residence[@]}" --skip-before "$skip_s" --json \
      > "$WORK/$name.observe.json"
    mv "$OUT/$name.h5.tmp" "$OUT/$name.h5"
    "$TUMBLER" drift "${OUT#"$ROOT"/}/$name.h5" --fold --region 0.2,0.8 --json > "$OUT/$name.drift.json"  # named relative to the repository
    if grep -q '^field *=' "$scene"; then  # the run (not its observe copy) holds the field
      rm -f "$OUT/$name.trajectory.h5"
      (cd "$(dirname "$run")" && "$TUMBLER" trajectory "$(basename "$run")" -o "$OUT/$name.trajectory.h5" -q >&2)
    fi
    /usr/bin/python3 - "$WORK/$name.sim.json" "$WORK/$name.time" "$OUT/$name.cost.json" "$SKIP" <<'EOF'
import json, sys
sim = json.load(open(sys.argv[1]))
parts = open(sys.argv[2]).read().split() if sys.argv[2] else []
wall, user, system, rss = (float(p) for p in parts[-4:]) if len(parts) >= 4 else (float("nan"),) * 4
json.dump({"beads": sim.get("particles"), "steps": sim.get("steps"), "dt": sim.get("dt"),
           "rotation_seconds_simulated": sim.get("simulated_time"),
           "skip_rotations": float(sys.argv[4]),
           "wall_seconds": wall, "cpu_seconds": user + system, "peak_rss_kb": rss,
           "particle_steps_per_second": sim.get("particle_steps_per_second"),  # per WALL second, rotation phase
           # per CPU second over the whole run (settling too): the engine's cost on a shared machine
           "particle_steps_per_cpu_second": (sim.get("particles") or 0) * (sim.get("steps") or 0) / (user + system)
                                            if user + system > 0 else float("nan"),
           "achieved_fill": sim.get("achieved_fill"), "fill_settles": sim.get("fill_settles"),
           "warnings": sim.get("warnings", {}).get("messages", [])},
          open(sys.argv[3], "w"), indent=2)
EOF
    [ "$KEEP" = 1 ] || rm -f "$run" "${run%.h5}.xdmf"
  fi
  read -r w c < <(/usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print(j['wall_seconds'], j['cpu_seconds'])" "$OUT/$name.cost.json")
  total_wall=$(awk -v a="$total_wall" -v b="$w" 'BEGIN{print a+b}')
  total_cpu=$(awk -v a="$total_cpu" -v b="$c" 'BEGIN{print a+b}')
  "$TUMBLER" drift "$OUT/$name.h5" --fold --region 0.2,0.8 | sed "s|^|$name: |" >&2 || true
done
echo "reproduce_paper: total cost of the scenes above: $total_wall s wall, $total_cpu s CPU" >&2
