#!/usr/bin/env bash
# wall_beads_cost.sh -- what the rough wall's monolayer of fixed beads costs per step.
# The paper's cones have a rough wall: a monolayer of beads identical to the bed's, fixed to the
# wall (never integrated: the engine keeps them out of the moving range, and their cells need no
# rebuild). This runs the same small double cone (a half-size cone_De08_Dp025: D_e = 4 cm,
# D_p = 1.25 cm, 2W = 7.5 cm, f = 30 %, 30 rpm) with wall = "rough" and wall = "smooth" for
# ROTATIONS rotations on one thread and prints, per wall: moving beads, wall beads, CPU seconds of
# the whole run, particle-steps per second of the moving beads (per wall second of the rotation
# phase), and the time per step split into pair / wall / integrate / neighbour; then the ratio.
# The same bed count is not guaranteed (the fill is matched to the level in each), so the cost is
# also given per moving bead-step.
#
# Knobs: TUMBLER (binary), W (work folder, default /tmp/tumbler-wall-beads-cost), ROTATIONS
#        (default 0.5). Time it on an idle machine: it prints wall-clock rates.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TUMBLER="${TUMBLER:-$ROOT/build/release/app/tumbler}"
W=${W:-/tmp/tumbler-wall-beads-cost}
ROTATIONS=${ROTATIONS:-0.5}
PY=/usr/bin/python3
[ "${1:-}" = "--help" ] && { sed -n 2,15p "$0"; exit 0; }
[ -x "$TUMBLER" ] || { echo "wall_beads_cost: no tumbler binary at $TUMBLER" >&2; exit 2; }
mkdir -p "$W"
for wall in rough smooth; do
  sed -e 's/^equator_diameter = .*/equator_diameter = 0.04/' -e 's/^pole_diameter = .*/pole_diameter = 0.0125/' \
    -e 's/^width = .*/width = 0.075/' -e "s/^wall = .*/wall = \"$wall\"/" -e "s/^rotations = .*/rotations = $ROTATIONS/" \
    -e '/^field = /d' -e 's/^snapshot_interval = .*/snapshot_interval = 0.1/' -e '/^checkpoint_interval/d' \
    "$ROOT/scenes/paper/cone_De08_Dp025.toml" > "$W/cone_$wall.toml"
  rm -f "$W/cone_$wall.h5"
  /usr/bin/time -f "%U %S" -o "$W/cone_$wall.time" \
    "$TUMBLER" sim "$W/cone_$wall.toml" -o "$W/cone_$wall.h5" --threads 1 --json -q > "$W/cone_$wall.json"
done
"$PY" - "$W" <<'PYEOF'
import json, sys
w = sys.argv[1]
rows = {}
print("| wall | moving beads | wall beads | steps | CPU s (run) | p-steps/s (moving, rotation) | s per 1e6 moving bead-steps: pair / wall / integrate / neighbour / total |")
print("|---|---|---|---|---|---|---|")
for wall in ("rough", "smooth"):
    j = json.load(open(f"{w}/cone_{wall}.json"))
    cpu = sum(float(x) for x in open(f"{w}/cone_{wall}.time").read().split())
    t = j["timing"]
    per = 1e6 / (j["particles"] * j["steps"])
    parts = [t["pair"] * per, t["wall"] * per, t["integrate"] * per, t["neighbor"] * per]
    rows[wall] = (j, sum(parts))
    print(f"| {wall} | {j['particles']} | {j.get('wall_particles', 0)} | {j['steps']} | {cpu:.1f} | "
          f"{j['particle_steps_per_second']:.3g} | " + " / ".join(f"{p:.3f}" for p in parts) + f" / {sum(parts):.3f} |")
r, s = rows["rough"], rows["smooth"]
print(f"\nrough / smooth, per moving bead-step: {r[1] / s[1]:.2f} "
      f"({r[0].get('wall_particles', 0)} wall beads beside {r[0]['particles']} moving)")
PYEOF
