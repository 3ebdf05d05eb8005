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

step "free-surface geometry of the sample tumbler (D = 14 cm, f = 30 %)"
"$TUMBLER" geometry --shape sphere --diameter 0.14 --fill 0.30 --points 11 --json > "$OUT/geometry.json"

step "camera intrinsics from the chessboard photos"
"$TUMBLER" calibrate chessboard "$S"/chessboard/left0*.jpg --pattern 9x6 --square 0.025 \
  -o "$OUT/calib.json" --json > "$OUT/calibrate.json"

step "experiment: tracer tracked through the wall in the sample video"
"$TUMBLER" track "$S/wall_video/wall.mp4" --wall-camera "$S/wall_video/wallcam.json" \
  --rpm 10 --fill 0.3 -o "$OUT/tracks.h5" --json > "$OUT/track.json"

step "experiment: band centre on the top-view photos (0, 4, 10, 25 rotations)"
"$TUMBLER" band "$S"/topview/rot_*.jpg --diameter 0.14 -o "$OUT/band.h5" --json > "$OUT/band.json"

step "experiment: cross sections segmented (labels, band edges vs depth)"
for img in "$S"/sections/section_clean.jpg "$S"/sections/section_uneven.jpg; do
  name=$(basename "${img%.*}")
  "$TUMBLER" section "$img" -o "$OUT/${name}_labels.png" --observations "$OUT/${name}.h5" --json \
    > "$OUT/${name}.json"
done

step "simulation: DEM runs of the sample scenes (two-sphere collision; 4 cm sphere with a band)"
"$TUMBLER" sim "$S/two_spheres.toml" -o "$OUT/two_spheres.h5" --json -q > "$OUT/two_spheres.json"
"$TUMBLER" sim "$S/sphere_band.toml" -o "$OUT/sphere_band.h5" --json --progress-interval 10 \
  > "$OUT/sphere_band.json"

step "what accuracy costs in time: the peak fitter's methods on NIST and synthetic bands"
BENCH_DIR="$(cd "$(dirname "$TUMBLER")/../bench" 2>/dev/null && pwd || true)"
BENCH_ARGS=()
if [ -x "$BENCH_DIR/fit_accuracy" ]; then
  "$BENCH_DIR/fit_accuracy" 3 --json "$OUT/bench_fit.json" > "$OUT/bench_fit.md"
  BENCH_ARGS=(--bench "$OUT/bench_fit.json")
fi

step "compare: experiment vs simulation report"
"$TUMBLER" compare "$OUT/tracks.h5" "$OUT/sphere_band.h5" -o "$OUT/report.html" \
  --exp-file "$OUT/band.h5" --exp-file "$OUT/section_clean.h5" \
  --exp-section "$S/sections/section_clean.jpg" "${BENCH_ARGS[@]}" --json > "$OUT/compare.json"

step "done; results in $OUT"
echo "report: $OUT/report.html"
