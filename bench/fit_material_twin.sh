#!/usr/bin/env bash
# fit_material_twin.sh -- what the material fit recovers, and what its accuracy costs in time.
# Twin experiments: `tumbler sim` of bench/fit_material_scene.toml with known, non-default
# friction and restitution (and a seed no run of the fit uses) is the synthetic experiment; its
# drift per pass and angle of repose are fitted back with `tumbler fit-material --vary
# friction=0.2:1.0 --vary restitution=0.4:0.95` at several budgets (levels per parameter x
# rotations per run). Prints one table row per fit: truth, fitted value, 95 % interval and its
# width per parameter, runs, CPU seconds; writes the rows to $W/fit_material_twin.json.
#
# Knobs: W (work dir, default /tmp/tumbler-fit-material-twin; runs are cached there, so a rerun
#        costs nothing), TUMBLER (binary), THREADS (per run, default 1), BUDGETS (default
#        "3x1.5 3x3 5x1.5 5x3": levels x rotations), TWINS (default "0.5,0.6 0.8,0.85": mu,e).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TUMBLER="${TUMBLER:-$ROOT/build/release/app/tumbler}"
W=${W:-/tmp/tumbler-fit-material-twin}
THREADS=${THREADS:-1}
BUDGETS=${BUDGETS:-"3x1.5 3x3 5x1.5 5x3"}
TWINS=${TWINS:-"0.5,0.6 0.8,0.85"}
SCENE="$ROOT/bench/fit_material_scene.toml"
PY=/usr/bin/python3
[ "${1:-}" = "--help" ] && { sed -n 2,13p "$0"; exit 0; }
[ -x "$TUMBLER" ] || { echo "fit_material_twin: no tumbler binary at $TUMBLER" >&2; exit 2; }
mkdir -p "$W"
rows="$W/rows.jsonl"
: > "$rows"
for twin in $TWINS; do
  mu=${twin%,*}
  e=${twin#*,}
  for budget in $BUDGETS; do
    levels=${budget%x*}
    rot=${budget#*x}
    tag="mu${mu}_e${e}_rot${rot}"
    exp="$W/exp_$tag.h5"
    if [ ! -f "$exp" ]; then  # the experiment as long as each run: the same statistics on both sides
      sed -e "s/^friction = .*/friction = $mu/" -e "s/^restitution = .*/restitution = $e/" \
        -e "s/^seed = .*/seed = 424242/" -e "s/^rotations = .*/rotations = $rot/" "$SCENE" > "$W/truth_$tag.toml"
      "$TUMBLER" sim "$W/truth_$tag.toml" -o "$exp" --threads "$THREADS" -q
    fi
    out="$W/fit_${tag}_L$levels.json"
    /usr/bin/time -f '%e' -o "$W/time" "$TUMBLER" fit-material "$exp" --scene "$SCENE" \
      --vary friction=0.2:1.0 --vary restitution=0.4:0.95 --levels "$levels" --rotations "$rot" \
      --threads "$THREADS" --cache "$W/runs" -o "$out" --report "${out%.json}.html" -q > /dev/null
    "$PY" - "$out" "$mu" "$e" "$levels" "$rot" >> "$rows" <<'PYEOF'
import json, sys
j = json.load(open(sys.argv[1]))
truth = {"friction": float(sys.argv[2]), "restitution": float(sys.argv[3])}
row = {"truth": truth, "levels": int(sys.argv[4]), "rotations": float(sys.argv[5]),
       "runs": len(j["evaluations"]), "cpu_seconds": sum(e["cpu_seconds"] for e in j["evaluations"]),
       "observables": len(j["observables"]), "chi2_min": j["chi2_min"], "dof": j["dof"], "parameters": {}}
for k, p in j["parameters"].items():
    lo, hi = p["interval"]
    row["parameters"][k] = {"value": p["value"], "interval": [lo, hi], "width": hi - lo,
                            "covers": lo <= truth[k] <= hi, "identifiable": p["identifiable"]}
print(json.dumps(row))
PYEOF
  done
done
"$PY" - "$rows" "$W/fit_material_twin.json" <<'PYEOF'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
json.dump(rows, open(sys.argv[2], "w"), indent=2)
print("| mu, e (truth) | levels x rotations | runs | CPU s | observables | friction [95 %] (width) | restitution [95 %] (width) |")
print("|---|---|---|---|---|---|---|")
def cell(p, t):
    if not p["identifiable"]:
        return "not identifiable"
    ok = "" if p["covers"] else " **misses**"
    return f"{p['value']:.3f} [{p['interval'][0]:.3f}, {p['interval'][1]:.3f}] ({p['width']:.3f}){ok}"
for r in rows:
    t = r["truth"]
    print(f"| {t['friction']}, {t['restitution']} | {r['levels']} x {r['rotations']:g} | {r['runs']} | {r['cpu_seconds']:.0f} | "
          f"{r['observables']} | {cell(r['parameters']['friction'], t)} | {cell(r['parameters']['restitution'], t)} |")
PYEOF
