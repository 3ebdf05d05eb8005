#!/usr/bin/env bash
# The main job on data_samples/: the longest end-to-end path that exists so far.
# Called by `bash scripts/setup.sh main` with TUMBLER set to the built binary.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TUMBLER="${TUMBLER:-$ROOT/build/release/app/tumbler}"
OUT="${OUT:-$ROOT/out}"
mkdir -p "$OUT"
echo "main job: free-surface geometry of the sample tumbler" >&2
"$TUMBLER" geometry --shape sphere --diameter 0.14 --fill 0.30 --points 11 --json > "$OUT/geometry.json"
echo "main job: DEM runs of the sample scenes (two-sphere collision; 4 cm sphere with a band)" >&2
"$TUMBLER" sim "$ROOT/data_samples/two_spheres.toml" -o "$OUT/two_spheres.h5" --json -q > "$OUT/two_spheres.json"
"$TUMBLER" sim "$ROOT/data_samples/sphere_band.toml" -o "$OUT/sphere_band.h5" --json --progress-interval 10 > "$OUT/sphere_band.json"
echo "main job: results in $OUT" >&2
