#!/usr/bin/env bash
# Regenerates data_samples/rendered/: pictures of a simulated run, rendered by `tumbler render`
# through the project's camera models, each with its ground truth, plus what the imaging
# commands measure on them (results/*.json) and which commit of the engine made them
# (results/made_by.json).
#
#   scripts/make_samples.sh [RUN.h5] [OUT_DIR]
#
# RUN.h5: a run of data_samples/sphere_sample.toml (4 cm sphere, 30 % fill, 2 mm beads, band,
# 8 tracers, 30 rpm, 24 rotations, snapshots at 30 fps). Without it the scene is simulated first
# (about 6 min on one core) into $WORK (default: a temporary folder).
# OUT_DIR defaults to data_samples/rendered. TUMBLER (default build/release/app/tumbler) is the
# binary; CLEAN_FRAMES (default 30:90) the snapshots of the short clean FFV1 clip, WALL_FRAMES
# (default 30:, i.e. from 1 s after the rotation start to the end) those of the long H.264 video
# with sensor noise the main job tracks; RPM, FILL (30, 0.3) the scene's, for the passes of `track`.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
TUMBLER=${TUMBLER:-$ROOT/build/release/app/tumbler}
TUMBLER=$(cd "$(dirname "$TUMBLER")" && pwd)/$(basename "$TUMBLER")
RUN=${1:-}
OUT=${2:-$ROOT/data_samples/rendered}
WALL_FRAMES=${WALL_FRAMES:-30:}
CLEAN_FRAMES=${CLEAN_FRAMES:-30:90}
[ -x "$TUMBLER" ] || { echo "make_samples: no tumbler binary at $TUMBLER (set TUMBLER=...)" >&2; exit 2; }

if [ -z "$RUN" ]; then
  WORK=${WORK:-$(mktemp -d)}
  RUN=$WORK/sphere_sample.h5
  echo "make_samples: simulating data_samples/sphere_sample.toml -> $RUN" >&2
  "$TUMBLER" sim "$ROOT/data_samples/sphere_sample.toml" -o "$RUN" --json > "$WORK/sim.json"
fi
[ -f "$RUN" ] || { echo "make_samples: $RUN: no such run" >&2; exit 2; }
RUN=$(cd "$(dirname "$RUN")" && pwd)/$(basename "$RUN")
mkdir -p "$OUT/results"
cd "$OUT"  # relative names in every file written below
q() { "$TUMBLER" "$@" --json -q; }

# (a) wall videos: the camera below the sphere through the 3 mm acrylic shell (refraction on),
#     a short clean FFV1 clip (lossless: the tracker's truth test) and the long H.264 video with
#     shading, sensor noise and vignetting (a camera's file; the main job's experiment input).
#     Every tracer in its default colour (red, green, blue, yellow, magenta, cyan, orange, violet).
q render "$RUN" --view wall --frames "$CLEAN_FRAMES" --width 320 --height 240 -o "wall.mkv" > "results/render_wall.json"
q render "$RUN" --view wall --frames "$WALL_FRAMES" --width 320 --height 240 --shading --noise 2 --vignetting 0.2 \
  -o "wall_noisy.mp4" > "results/render_wall_noisy.json"
RPM=${RPM:-30}
FILL=${FILL:-0.3}
# The clean clip: the tracer colours found by the tracker itself; the lossy video: the 8 colours
# the renderer used (from its truth), as the main job gives them.
q track "wall.mkv" --wall-camera "wall.mkv.wallcam.json" --rpm "$RPM" --fill "$FILL" -o results/tracks_wall.h5 \
  > "results/track_wall.json"
COLORS=$(/usr/bin/env python3 -c "import json,sys; print(' '.join('--tracer-color %g,%g,%g' % tuple(t['rgb']) for t in json.load(open(sys.argv[1]))['tracers']))" "wall_noisy.mp4.truth.json")
# shellcheck disable=SC2086
q track "wall_noisy.mp4" --wall-camera "wall_noisy.mp4.wallcam.json" --rpm "$RPM" --fill "$FILL" $COLORS \
  --particle-diameter 0.002 > "results/track_wall_noisy.json"

# (b) top views of the free surface at rotations 0, 1, 2, 5, 10 (file names carry the rotation).
q render "$RUN" --view top --rotations 0,1,2,5,10 -o "top_rot_%03d.png" > "results/render_top.json"
RIM=$(/usr/bin/env python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['rim_diameter_m'])" "top_rot_000.png.truth.json" 2>/dev/null || echo 0.046)
q band top_rot_*.png --diameter "$RIM" > "results/band_top.json"

# (c) gelatin sections through the axis (x = 0) and 5 mm off it, at the run's end (its last snapshot).
for X in 0 0.005; do
  q render "$RUN" --view section --frames -1 --plane-x "$X" -o "section_x$X.png" > "results/render_section_x$X.json"
  CUT=$(/usr/bin/env python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['cut_diameter_m'])" "section_x$X.png.truth.json" 2>/dev/null || echo 0.04)
  q section "section_x$X.png" --diameter "$CUT" --plane-x "$X" -o "results/section_x${X}_segmented.png" \
    > "results/section_x$X.json"
done
# No path of this machine in a committed file: the run by its file name.
sed -i "s|$RUN|$(basename "$RUN")|g" results/*.json
# Which engine made them: the commit of the checkout (and whether it had local changes).
COMMIT=$(git -C "$ROOT" rev-parse HEAD 2>/dev/null || echo unknown)
DIRTY=$( [ -n "$(git -C "$ROOT" status --porcelain -- sim core render imaging app 2>/dev/null)" ] && echo true || echo false)
printf '{\n  "commit": "%s",\n  "uncommitted_changes_in_sources": %s,\n  "run": "%s",\n  "scene": "data_samples/sphere_sample.toml",\n  "made": "%s"\n}\n' \
  "$COMMIT" "$DIRTY" "$(basename "$RUN")" "$(date -u +%Y-%m-%d)" > results/made_by.json
du -sh . >&2
