#!/usr/bin/env bash
# track_codec.sh -- the video codec as an accuracy knob of `tumbler track`: a lossless rendered
# wall video (default data_samples/rendered/wall.mkv: FFV1, 60 frames, 8 tracer colours, 3 of the
# tracers in view) re-encoded by FFmpeg at several codec settings (H.264 4:4:4 and 4:2:0 at
# several CRF, MJPG at several qualities), each tracked with the 8 colours given, each detection
# compared with the renderer's truth (the centroid of the tracer's visible coverage in that
# frame, `image_x, image_y` of VIDEO.truth.csv). Prints one table row per setting: file size,
# bit rate, detections matched, RMS per axis and the worst error (px), the track time (s).
#
# Usage: bash bench/track_codec.sh [VIDEO.mkv]   (its VIDEO.truth.csv and VIDEO.wallcam.json beside it)
# Knobs: TUMBLER (binary, default build/release/app/tumbler), W (work dir, default
#        /tmp/tumbler-track-codec), OUT (a file for the table as Markdown; default: stdout only).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TUMBLER="${TUMBLER:-$ROOT/build/release/app/tumbler}"
VIDEO="${1:-$ROOT/data_samples/rendered/wall.mkv}"
W="${W:-/tmp/tumbler-track-codec}"
PY=/usr/bin/python3
[ -x "$TUMBLER" ] || { echo "track_codec: no tumbler binary at $TUMBLER (bash scripts/setup.sh build)" >&2; exit 2; }
command -v ffmpeg > /dev/null || { echo "track_codec: needs ffmpeg (apt-get install ffmpeg)" >&2; exit 2; }
for f in "$VIDEO" "$VIDEO.truth.csv" "$VIDEO.wallcam.json"; do
  [ -f "$f" ] || { echo "track_codec: $f: no such file" >&2; exit 2; }
done
mkdir -p "$W"
# The renderer's default tracer colours, in tracer order (render --tracer-color).
COLORS=(--tracer-color 215,55,45 --tracer-color 40,170,60 --tracer-color 40,90,215 --tracer-color 215,200,40
        --tracer-color 200,50,190 --tracer-color 40,190,205 --tracer-color 235,130,30 --tracer-color 120,50,200)
SETTINGS=("lossless FFV1 (the input)|copy"
          "H.264 4:4:4 CRF 18|-c:v libx264 -pix_fmt yuv444p -crf 18"
          "H.264 4:2:0 CRF 12|-c:v libx264 -pix_fmt yuv420p -crf 12"
          "H.264 4:2:0 CRF 18|-c:v libx264 -pix_fmt yuv420p -crf 18"
          "H.264 4:2:0 CRF 23 (FFmpeg's default)|-c:v libx264 -pix_fmt yuv420p -crf 23"
          "H.264 4:2:0 CRF 28|-c:v libx264 -pix_fmt yuv420p -crf 28"
          "MJPG q 2|-c:v mjpeg -pix_fmt yuvj420p -q:v 2"
          "MJPG q 5|-c:v mjpeg -pix_fmt yuvj420p -q:v 5")
fps=$(ffprobe -v error -select_streams v:0 -show_entries stream=r_frame_rate -of csv=p=0 "$VIDEO")
frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$VIDEO")
{
  echo "| codec, setting | size (kB) | kbit/s | matched / truth | RMS per axis (px) | worst (px) | track (s) |"
  echo "|---|---|---|---|---|---|---|"
  k=0
  for s in "${SETTINGS[@]}"; do
    name="${s%%|*}"
    args="${s#*|}"
    k=$((k + 1))
    if [ "$args" = copy ]; then
      v="$VIDEO"
    else
      ext=mp4
      case "$args" in *mjpeg*) ext=avi ;; esac
      v="$W/v$k.$ext"
      # shellcheck disable=SC2086  # the setting's words are FFmpeg's options
      ffmpeg -v error -y -i "$VIDEO" $args "$v"
    fi
    t0=$(date +%s.%N)
    # no --particle-diameter: the detections stay the centroids of the beads' images (the codec's
    # effect), not moved to the image of their wall points
    "$TUMBLER" track "$v" --wall-camera "$VIDEO.wallcam.json" --rpm 30 --fill 0.3 "${COLORS[@]}" \
      -o "$W/t$k.h5" -q > /dev/null
    t1=$(date +%s.%N)
    bytes=$(stat -c %s "$v")
    $PY - "$W/t$k.h5" "$VIDEO.truth.csv" "$name" "$bytes" "$fps" "$frames" "$t0" "$t1" <<'EOF'
import csv, sys
import h5py
import numpy as np
det_file, truth_file, name, size, fps, frames, t0, t1 = sys.argv[1:]
d = h5py.File(det_file, "r")["observations/detections"]
truth = {}
for r in csv.DictReader(line for line in open(truth_file) if not line.startswith("#")):
    if r["visible"] == "1":
        truth[(int(r["frame"]), int(r["tracer"]))] = (float(r["image_x"]), float(r["image_y"]))
err = []
for fr, i, x, y in zip(d["frame"][()], d["id"][()], d["x"][()], d["y"][()]):
    t = truth.get((int(fr), int(i)))
    if t is not None and abs(x - t[0]) < 4 and abs(y - t[1]) < 4:  # beyond: a bead in front hides it
        err.append((x - t[0], y - t[1]))
e = np.array(err).reshape(-1, 2)
fps_v = float(fps.split("/")[0]) / float(fps.split("/")[1]) if "/" in fps else float(fps)
kbps = int(size) * 8 / 1000 / (int(frames) / fps_v)
rms = np.sqrt((e ** 2).mean()) if len(e) else float("nan")
worst = np.hypot(e[:, 0], e[:, 1]).max() if len(e) else float("nan")
print(f"| {name} | {int(size) / 1000:.0f} | {kbps:.0f} | {len(e)} / {len(truth)} | {rms:.3f} | {worst:.2f} | "
      f"{float(t1) - float(t0):.2f} |")
EOF
  done
} | tee "${OUT:-/dev/null}"
