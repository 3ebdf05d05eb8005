#!/usr/bin/env bash
# fit_material_twin.sh -- what the material fit recovers, and what its accuracy costs in time.
# Twin experiments: `tumbler sim` of bench/fit_material_scene.toml with known, non-default
# friction and restitution (and a seed no run of the fit uses) is the synthetic experiment; its
# drift per pass and angle of repose are fitted back with `tumbler fit-material --vary
# friction=0.2:1.0 --vary restitution=0.4:0.95` at several budgets (levels per parameter x
# rotations per run). With RENDERED (default "5x3"), the same twins once more through the cameras:
# the experiment's end views rendered (`tumbler render --view end`) and measured by `tumbler
# repose`, its drift left out, so the fit sees what a photo of the bed gives. Prints one table row
# per fit: truth, fitted value, 95 % interval and its width per parameter, runs, CPU seconds;
# writes the rows to $OUT/fit_material_twin.json and the figure of interval width against CPU
# time to $OUT/fit_material_twin.png (OUT default $W). With SEARCH_BUDGETS (default "3x3 5x3"), the
# same simulation twins fitted once more by each of SEARCHES (default "bobyqa nelder-mead": NLopt
# choosing the runs, as many as the factorial's levels^2, the same estimator on them): the method
# comparison, at equal CPU. With SPEED_TWINS (default "0.9,0.6 0.8,0.9"), high-friction twins
# fitted over friction=0.6:1.0 (5x3) twice: from the drift and the repose angle alone, and with the
# surface beads' downhill speed as well (the observable that separates restitution from friction
# where the angle alone cannot). With WALL_TWINS (default "0.5,0.6,0.3:0.7 0.8,0.85,0.6:1.0":
# mu,e,friction range), each twin once more as a camera sees it: a run with 8 tracer beads,
# WALL_ROTATIONS (default 16) rotations filmed through the wall at 30 fps (`tumbler render --view
# wall`, shading, noise), tracked by `tumbler track` (its passes: the drift and the tracers' wall
# cycle), and its end views measured by `tumbler repose`; fitted over that friction range x
# restitution 0.4:0.95 (5x3) from the drift and the photos' angle, then with the wall cycle too.
#
# Knobs: W (work dir, default /tmp/tumbler-fit-material-twin; runs are cached there, so a rerun
#        costs nothing), TUMBLER (binary), THREADS (per run, default 1), BUDGETS (default
#        "3x1.5 3x3 5x1.5 5x3": levels x rotations), TWINS (default "0.5,0.6 0.8,0.85": mu,e),
#        SEARCHES, SEARCH_BUDGETS (above; SEARCH_BUDGETS="" skips the comparison), SPEED_TWINS
#        ("" skips them), WALL_TWINS, WALL_ROTATIONS (above; WALL_TWINS="" skips them). The rows
#        above SPEED_TWINS fit the drift and the repose angle only.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TUMBLER="${TUMBLER:-$ROOT/build/release/app/tumbler}"
W=${W:-/tmp/tumbler-fit-material-twin}
THREADS=${THREADS:-1}
BUDGETS=${BUDGETS:-"3x1.5 3x3 5x1.5 5x3"}
TWINS=${TWINS:-"0.5,0.6 0.8,0.85"}
RENDERED=${RENDERED:-"5x3"}
SEARCHES=${SEARCHES:-"bobyqa nelder-mead"}
SEARCH_BUDGETS=${SEARCH_BUDGETS-"3x3 5x3"}
SPEED_TWINS=${SPEED_TWINS-"0.9,0.6 0.8,0.9"}
WALL_TWINS=${WALL_TWINS-"0.5,0.6,0.3:0.7 0.8,0.85,0.6:1.0"}
WALL_ROTATIONS=${WALL_ROTATIONS:-16}
OUT=${OUT:-$W}
SCENE="$ROOT/bench/fit_material_scene.toml"
PY=/usr/bin/python3
[ "${1:-}" = "--help" ] && { sed -n 2,30p "$0"; exit 0; }
[ -x "$TUMBLER" ] || { echo "fit_material_twin: no tumbler binary at $TUMBLER" >&2; exit 2; }
mkdir -p "$W" "$OUT"
rows="$W/rows.jsonl"
: > "$rows"
row() {  # row FIT.json MU E LEVELS ROT KIND [METHOD [OBSERVABLES]]: one JSON line of the table
  "$PY" - "$@" >> "$rows" <<'PYEOF'
import json, sys
j = json.load(open(sys.argv[1]))
truth = {"friction": float(sys.argv[2]), "restitution": float(sys.argv[3])}
row = {"truth": truth, "levels": int(sys.argv[4]), "rotations": float(sys.argv[5]), "experiment": sys.argv[6],
       "method": sys.argv[7] if len(sys.argv) > 7 else "factorial", "search_best": j.get("search", {}).get("best"),
       "families": sys.argv[8] if len(sys.argv) > 8 else "drift,repose", "ranges": {k: p["range"] for k, p in j["parameters"].items()},
       "runs": len(j["evaluations"]), "cpu_seconds": sum(e["cpu_seconds"] for e in j["evaluations"]),
       "observables": len(j["observables"]), "chi2_min": j["chi2_min"], "dof": j["dof"], "parameters": {}}
for k, p in j["parameters"].items():
    lo, hi = p["interval"]
    row["parameters"][k] = {"value": p["value"], "interval": [lo, hi], "width": hi - lo,
                            "covers": lo <= truth[k] <= hi, "identifiable": p["identifiable"]}
print(json.dumps(row))
PYEOF
}
experiment() {  # experiment MU E ROT: the synthetic experiment's run (cached)
  local tag="mu$1_e$2_rot$3"
  if [ ! -f "$W/exp_$tag.h5" ]; then  # as long as each run: the same statistics on both sides
    sed -e "s/^friction = .*/friction = $1/" -e "s/^restitution = .*/restitution = $2/" \
      -e "s/^seed = .*/seed = 424242/" -e "s/^rotations = .*/rotations = $3/" "$SCENE" > "$W/truth_$tag.toml"
    "$TUMBLER" sim "$W/truth_$tag.toml" -o "$W/exp_$tag.h5" --threads "$THREADS" -q > /dev/null
  fi
  echo "$W/exp_$tag.h5"
}
fit() {  # fit EXP.h5 LEVELS ROT OUT.json [METHOD [OBSERVABLES [FRICTION_RANGE]]]
  "$TUMBLER" fit-material "$1" --scene "$SCENE" --vary "friction=${7:-0.2:1.0}" --vary restitution=0.4:0.95 \
    --levels "$2" --rotations "$3" --threads "$THREADS" --cache "$W/runs" -o "$4" --report "${4%.json}.html" \
    --method "${5:-factorial}" --observables "${6:-drift,repose}" -q > /dev/null
}
for twin in $TWINS; do
  mu=${twin%,*}
  e=${twin#*,}
  for budget in $BUDGETS; do
    levels=${budget%x*}
    rot=${budget#*x}
    exp=$(experiment "$mu" "$e" "$rot")
    out="$W/fit_mu${mu}_e${e}_rot${rot}_L$levels.json"
    fit "$exp" "$levels" "$rot" "$out"
    row "$out" "$mu" "$e" "$levels" "$rot" simulation
  done
  for budget in $SEARCH_BUDGETS; do
    levels=${budget%x*}
    rot=${budget#*x}
    exp=$(experiment "$mu" "$e" "$rot")
    for method in $SEARCHES; do
      out="$W/fit_mu${mu}_e${e}_rot${rot}_L${levels}_$method.json"
      fit "$exp" "$levels" "$rot" "$out" "$method"
      row "$out" "$mu" "$e" "$levels" "$rot" simulation "$method"
    done
  done
  for budget in $RENDERED; do
    levels=${budget%x*}
    rot=${budget#*x}
    exp=$(experiment "$mu" "$e" "$rot")
    photos="${exp%.h5}_photos"
    if [ ! -f "$photos/repose.h5" ]; then
      mkdir -p "$photos"
      "$TUMBLER" render "$exp" --view end --frames 10: --width 320 --height 320 -o "$photos/end_%03d.png" -q > /dev/null
      rpm=$(awk -F= '/^rpm/ {sub(/^[ \t]+/, "", $2); sub(/[ \t#].*/, "", $2); print $2; exit}' "$SCENE")
      interval=$(awk -F= '/^snapshot_interval/ {sub(/^[ \t]+/, "", $2); sub(/[ \t#].*/, "", $2); print $2; exit}' "$SCENE")
      "$TUMBLER" repose "$photos"/end_*.png --diameter 0.03 --fill 0.3 --rpm "$rpm" --particle-diameter 0.002 \
        --interval "$interval" -o "$photos/repose.h5" -q > /dev/null
    fi
    out="$W/fit_mu${mu}_e${e}_rot${rot}_L${levels}_rendered.json"
    fit "$photos/repose.h5" "$levels" "$rot" "$out"
    row "$out" "$mu" "$e" "$levels" "$rot" rendered
  done
done
for twin in $SPEED_TWINS; do
  mu=${twin%,*}
  e=${twin#*,}
  exp=$(experiment "$mu" "$e" 3)
  for families in drift,repose drift,repose,surface_speed; do
    out="$W/fit_mu${mu}_e${e}_rot3_L5_high_${families//,/_}.json"
    fit "$exp" 5 3 "$out" factorial "$families" 0.6:1.0
    row "$out" "$mu" "$e" 5 3 simulation factorial "$families"
  done
done
filmed() {  # filmed MU E: the twin filmed through the wall and end on, tracked and measured (cached)
  local tag="mu$1_e$2_wall$WALL_ROTATIONS"
  local dir="$W/exp_$tag"
  if [ ! -f "$dir/repose.h5" ]; then
    mkdir -p "$dir"
    sed -e "s/^friction = .*/friction = $1/" -e "s/^restitution = .*/restitution = $2/" \
      -e "s/^seed = .*/seed = 424242/" -e "s/^rotations = .*/rotations = $WALL_ROTATIONS/" \
      -e "s/^snapshot_interval = .*/snapshot_interval = 0.0333333333333333/" \
      -e "s/^diameter = 0.002$/diameter = 0.002\ntracer_diameter = 0.002\ntracers = 8/" "$SCENE" > "$dir/truth.toml"
    "$TUMBLER" sim "$dir/truth.toml" -o "$dir/run.h5" --threads "$THREADS" -q > /dev/null
    (cd "$dir" && "$TUMBLER" render run.h5 --view wall --frames 30: --width 320 --height 240 --shading --noise 2 \
      --vignetting 0.2 -o wall.mp4 -q > /dev/null)
    local colors
    colors=$("$PY" -c "import json,sys; print(' '.join('--tracer-color %g,%g,%g' % tuple(t['rgb']) for t in json.load(open(sys.argv[1]))['tracers']))" "$dir/wall.mp4.truth.json")
    local rpm
    rpm=$(awk -F= '/^rpm/ {sub(/^[ \t]+/, "", $2); sub(/[ \t#].*/, "", $2); print $2; exit}' "$SCENE")
    # shellcheck disable=SC2086
    "$TUMBLER" track "$dir/wall.mp4" --wall-camera "$dir/wall.mp4.wallcam.json" --rpm "$rpm" --fill 0.3 $colors \
      --particle-diameter 0.002 -o "$dir/tracks.h5" --json -q > "$dir/track.json"
    mkdir -p "$dir/end"
    "$TUMBLER" render "$dir/run.h5" --view end --frames 10: --width 320 --height 320 -o "$dir/end/end_%03d.png" -q > /dev/null
    "$TUMBLER" repose "$dir"/end/end_*.png --diameter 0.03 --fill 0.3 --rpm "$rpm" --particle-diameter 0.002 \
      --interval 0.0333333333333333 -o "$dir/repose.h5" -q > /dev/null
    rm -rf "$dir/end" "$dir/run.h5" "$dir/run.xdmf"  # the pictures' measurements stay, the bulk goes
  fi
  echo "$dir"
}
for twin in $WALL_TWINS; do
  IFS=, read -r mu e range <<< "$twin"
  dir=$(filmed "$mu" "$e")
  for families in drift,repose drift,repose,wall_cycle; do
    out="$W/fit_mu${mu}_e${e}_filmed_${families//,/_}.json"
    "$TUMBLER" fit-material "$dir/tracks.h5" "$dir/repose.h5" --scene "$SCENE" --vary "friction=$range" \
      --vary restitution=0.4:0.95 --levels 5 --rotations 3 --threads "$THREADS" --cache "$W/runs" -o "$out" \
      --report "${out%.json}.html" --observables "$families" -q > /dev/null
    row "$out" "$mu" "$e" 5 3 filmed factorial "$families"
  done
done
"$PY" - "$rows" "$OUT/fit_material_twin.json" "$OUT/fit_material_twin.png" <<'PYEOF'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
json.dump(rows, open(sys.argv[2], "w"), indent=2)
print("| mu, e (truth) | experiment | runs chosen by | friction range | levels x rotations | runs | CPU s | observables | friction [95 %] (width) | restitution [95 %] (width) | optimiser's lowest-misfit run |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
def cell(p, t):
    if not p["identifiable"]:
        return "not identifiable"
    ok = "" if p["covers"] else " **misses**"
    return f"{p['value']:.3f} [{p['interval'][0]:.3f}, {p['interval'][1]:.3f}] ({p['width']:.3f}){ok}"
for r in rows:
    t = r["truth"]
    best = r.get("search_best")
    best = f"mu {best['friction']:.3f}, e {best['restitution']:.3f}" if best else ""
    fr = r["ranges"]["friction"]
    obs = f"{r['observables']} ({'+ surface speed' if 'surface_speed' in r['families'] else r['families'].replace(',', ', ')})"
    if r["experiment"] == "rendered":
        obs = f"{r['observables']} (repose from photos)"
    if r["experiment"] == "filmed":
        obs = f"{r['observables']} (tracked drift, repose from photos{', wall cycle' if 'wall_cycle' in r['families'] else ''})"
    print(f"| {t['friction']}, {t['restitution']} | {r['experiment']} | {r['method']} | {fr[0]:g}-{fr[1]:g} | {r['levels']} x {r['rotations']:g} | {r['runs']} | "
          f"{r['cpu_seconds']:.0f} | {obs} | {cell(r['parameters']['friction'], t)} | {cell(r['parameters']['restitution'], t)} | {best} |")
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
fig, ax = plt.subplots(figsize=(6, 4))
for truth in sorted({(r["truth"]["friction"], r["truth"]["restitution"]) for r in rows}):
    for kind, method, marker in (("simulation", "factorial", "o-"), ("rendered", "factorial", "s"),
                                 ("simulation", "bobyqa", "^--"), ("simulation", "nelder-mead", "v:")):
        pts = sorted((r["cpu_seconds"], r["parameters"]["friction"]["width"]) for r in rows
                     if (r["truth"]["friction"], r["truth"]["restitution"]) == truth and r["experiment"] == kind
                     and r["method"] == method and r["ranges"]["friction"] == [0.2, 1.0])
        if pts:
            what = "photos" if kind == "rendered" else ("simulation" if method == "factorial" else method)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker, label=f"mu = {truth[0]}, e = {truth[1]} ({what})")
ax.set_xlabel("CPU seconds of the fit's runs (levels^2 runs x rotations)")
ax.set_ylabel("width of the 95 % interval of friction")
ax.set_title("What the material fit's accuracy costs (D = 3 cm twin)")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[3], dpi=110)
PYEOF
