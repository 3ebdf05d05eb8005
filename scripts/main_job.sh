#!/usr/bin/env bash
# The main job on data_samples/: every end-to-end path that exists so far, in the order a
# researcher would run them. Called by `bash scripts/setup.sh main` with TUMBLER set to the
# built binary. Outputs go to $OUT (default out/); the report path is printed at the end.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TUMBLER="${TUMBLER:-$ROOT/build/release/app/tumbler}"
OUT="${OUT:-$ROOT/out}"
S="$ROOT/data_samples"
mkdir -p "$OUT"
step() { echo "main job: $*" >&2; }

step "free-surface geometry of the sample tumbler (D = 4 cm, f = 30 %)"
"$TUMBLER" geometry --shape sphere --diameter 0.04 --fill 0.30 --points 11 --json > "$OUT/geometry.json"

step "camera intrinsics from the chessboard photos"
"$TUMBLER" calibrate chessboard "$S"/chessboard/left0*.jpg --pattern 9x6 --square 0.025 \
  -o "$OUT/calib.json" --json > "$OUT/calibrate.json"

step "sample photos (D = 14 cm): tracer through the wall, band on top views, cross sections"
"$TUMBLER" track "$S/wall_video/wall.mp4" --wall-camera "$S/wall_video/wallcam.json" \
  --rpm 10 --fill 0.3 -o "$OUT/photos_tracks.h5" --json > "$OUT/photos_track.json"
"$TUMBLER" band "$S"/topview/rot_*.jpg --diameter 0.14 -o "$OUT/photos_band.h5" --json > "$OUT/photos_band.json"
for img in "$S"/sections/section_clean.jpg "$S"/sections/section_uneven.jpg; do
  name=$(basename "${img%.*}")
  "$TUMBLER" section "$img" -o "$OUT/photos_${name}_labels.png" --observations "$OUT/photos_${name}.h5" \
    --json > "$OUT/photos_${name}.json"
done

R="$S/rendered"
step "experiment: the rendered sample pictures (D = 4 cm, data_samples/rendered): 8-tracer video, top views, section"
# The 8 tracers' colours as the renderer drew them (red, green, blue, yellow, magenta, cyan,
# orange, violet; tracer id = position in this list).
TRACERS=(--tracer-color 215,55,45 --tracer-color 40,170,60 --tracer-color 40,90,215 --tracer-color 215,200,40
         --tracer-color 200,50,190 --tracer-color 40,190,205 --tracer-color 235,130,30 --tracer-color 120,50,200)
"$TUMBLER" track "$R/wall_noisy.mp4" --wall-camera "$R/wall_noisy.mp4.wallcam.json" --rpm 30 --fill 0.3 \
  "${TRACERS[@]}" --particle-diameter 0.002 -o "$OUT/tracks.h5" --json > "$OUT/track.json"
"$TUMBLER" band "$R"/top_rot_*.png --diameter 0.046 -o "$OUT/band.h5" --json > "$OUT/band.json"
"$TUMBLER" section "$R/section_x0.png" --diameter 0.04 --plane-x 0 -o "$OUT/section_labels.png" \
  --observations "$OUT/section.h5" --json > "$OUT/section.json"

step "simulation: DEM runs (two-sphere collision; the sample tumbler for 2 rotations, observers on)"
"$TUMBLER" sim "$S/two_spheres.toml" -o "$OUT/two_spheres.h5" --json -q > "$OUT/two_spheres.json"
"$TUMBLER" sim "$S/sphere_band.toml" -o "$OUT/sphere_band.h5" --threads "${THREADS:-2}" --json \
  --progress-interval 10 > "$OUT/sphere_band.json"

step "simulation: the same scene with another seed (the spread chance alone gives, the null of the verdicts)"
"$TUMBLER" sim "$S/sphere_band.toml" -o "$OUT/sphere_band_seed12.h5" --seed 12 --threads "${THREADS:-2}" \
  --json --progress-interval 10 > "$OUT/sphere_band_seed12.json"

step "simulation: its cross section at x = 0 and its top view, rendered (the side-by-side pictures)"
"$TUMBLER" render "$OUT/sphere_band.h5" --view section --frames -1 --plane-x 0 \
  -o "$OUT/sim_section_x0.png" --json -q > "$OUT/render_section.json"
"$TUMBLER" render "$OUT/sphere_band.h5" --view top --frames -1 -o "$OUT/sim_top_end.png" \
  --json -q > "$OUT/render_top.json"

step "what accuracy costs in time: every benchmark's knobs at a size of seconds (out/bench_*.json)"
BENCH_DIR="$(cd "$(dirname "$TUMBLER")/../bench" 2>/dev/null && pwd || true)"
BENCH_ARGS=()
bench() {  # bench NAME ARGS...: runs bench/NAME with --json out/bench_NAME.json, its table in .md
  local name=$1
  shift
  if [ -x "$BENCH_DIR/$name" ]; then
    "$BENCH_DIR/$name" "$@" --json "$OUT/bench_$name.json" > "$OUT/bench_$name.md"
    BENCH_ARGS+=(--bench "$OUT/bench_$name.json")
  else
    echo "main job: $BENCH_DIR/$name not built: its figure is left out" >&2
  fi
}
bench dem_timestep --quick --threads "${THREADS:-2}"
bench track_accuracy --quick --knobs
bench track_throughput --quick --reps 1 --knobs
bench band_accuracy --images 2 --knobs
bench section_accuracy --quick --knobs
bench fit_accuracy 3
bench observe_cost --n 1440
bench render_cost --quick

step "material fit: friction from the angle of repose (a twin: end views of a run at friction 0.45, measured by repose)"
sed -e 's/^friction = .*/friction = 0.45/' -e 's/^seed = .*/seed = 4321/' "$S/fit_material_scene.toml" \
  > "$OUT/fit_truth.toml"
"$TUMBLER" sim "$OUT/fit_truth.toml" -o "$OUT/fit_truth.h5" --threads "${THREADS:-2}" -q > /dev/null
mkdir -p "$OUT/fit_photos"
"$TUMBLER" render "$OUT/fit_truth.h5" --view end --frames 10: --width 320 --height 320 \
  -o "$OUT/fit_photos/end_%03d.png" -q > /dev/null
"$TUMBLER" repose "$OUT"/fit_photos/end_*.png --diameter 0.03 --fill 0.3 --rpm 40 --particle-diameter 0.002 \
  --interval 0.03 -o "$OUT/fit_repose.h5" --json -q > "$OUT/repose.json"
"$TUMBLER" fit-material "$OUT/fit_repose.h5" --scene "$S/fit_material_scene.toml" --vary friction=0.2:1.0 \
  --levels 5 --threads "${THREADS:-2}" -o "$OUT/fit_material.json" --report "$OUT/fit_material.html" \
  --cache "$OUT/fit_material.runs"
step "compare: experiment vs simulation report"
"$TUMBLER" compare "$OUT/tracks.h5" "$OUT/sphere_band.h5" -o "$OUT/report.html" \
  --exp-file "$OUT/band.h5" --exp-file "$OUT/section.h5" --sim-replica "$OUT/sphere_band_seed12.h5" \
  --exp-section "$R/section_x0.png" --sim-section "$OUT/sim_section_x0.png" \
  "${BENCH_ARGS[@]}" --json > "$OUT/compare.json"

step "done; results in $OUT"
echo "report: $OUT/report.html"
echo "material fit: $OUT/fit_material.html"
