#!/usr/bin/env bash
# ui.frame_ms_p50 / ui.frame_ms_p99: the console offscreen (OSMesa, llvmpipe) at
# 1280x800, every panel open, twelve live traces (eight of them angle, torque and
# power) with 60 s of 250 Hz telemetry in a 60 s window. Wall time of whole frames:
# model update, views, rasterising and glFinish. Best of three runs of 300 frames
# (the machine is shared; the best run is the least disturbed one).
#
#   bench/ui_bench.sh BIN_DIR
#
# LP_NUM_THREADS is left as the caller has it (llvmpipe's default: a raster thread a
# core). Measured 2025-12-13 on the 2-core CI machine, idle: default 11.6 ms p50,
# LP_NUM_THREADS=0 16.3 ms; under a load average of 10 the threaded default fell to
# 130 ms while LP_NUM_THREADS=0 held about 50 ms (ui/README.md).
set -euo pipefail
BIN="${1:?usage: ui_bench.sh BIN_DIR}"
EXE="$BIN/exotune"
[ -x "$EXE" ] || { echo "ui_bench: $EXE not built" >&2; exit 1; }
best50=""; best99=""
for run in 1 2 3; do
  out="$("$EXE" --offscreen --local-sim --memory --size 1280x800 --bench-frames 300)"
  p50=$(awk '$1 == "ui.frame_ms_p50" { print $2 }' <<<"$out")
  p99=$(awk '$1 == "ui.frame_ms_p99" { print $2 }' <<<"$out")
  if [ -z "$best50" ] || awk -v a="$p50" -v b="$best50" 'BEGIN { exit !(a < b) }'; then
    best50="$p50"; best99="$p99"
  fi
done
echo "ui.frame_ms_p50 $best50"
echo "ui.frame_ms_p99 $best99"
