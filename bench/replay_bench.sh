#!/usr/bin/env bash
# replay.ticks_per_s: exotune-design replay over a synthetic 10-minute, two-sided,
# 250 Hz log (150 000 ticks), timed inside the tool (bench/README: figures, not tests).
#
#   bench/replay_bench.sh BIN_DIR [SECONDS]
#
# Prints, one figure a line:
#   replay.ticks_per_s VALUE           end to end: read + parse + law + write the output CSV
#   replay.law_ticks_per_s VALUE       the law loop alone over the parsed log
#   replay.parse_ticks_per_s VALUE     reading and parsing the log alone
# The log is walking at 1 Hz strides with heel-strike spikes on the thigh-normal
# accelerations, so the detector, the descent attenuation and the blend all work.
set -euo pipefail
BIN="${1:?usage: replay_bench.sh BIN_DIR [SECONDS]}"
SECONDS_LOG="${2:-600}"
EXE="$BIN/exotune-design"
[ -x "$EXE" ] || { echo "replay_bench: $EXE not built" >&2; exit 1; }
WORK="$(mktemp -d "${TMPDIR:-/tmp}/exotune-replay-bench.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT

awk -v secs="$SECONDS_LOG" 'BEGIN {
  rate = 250; n = secs * rate; pi = 3.14159265358979;
  print "time_s,thigh_l_rad,thigh_r_rad,torso_rad,accel_normal_l_mps2,accel_normal_r_mps2,accel_vertical_torso_mps2";
  for (i = 0; i < n; i++) {
    t = i / rate; ph = t - int(t);               # stride phase, 1 s strides
    l = 0.1 + 0.35 * sin(2 * pi * t);            # left thigh, right half a stride later
    r = 0.1 - 0.35 * sin(2 * pi * t);
    al = 0.5 * sin(2 * pi * 3 * t); ar = -al; az = 9.81;
    if (ph >= 0.25 && ph < 0.27) al += 30;       # left heel strike near its peak flexion
    if (ph >= 0.75 && ph < 0.77) ar += 30;
    if (ph >= 0.25 && ph < 0.27 || ph >= 0.75 && ph < 0.77) az += 3;
    printf "%.3f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f\n", t, l, r, 0.05 + 0.02 * sin(4 * pi * t), al, ar, az;
  }
}' >"$WORK/log.csv"

best_e2e=0; best_law=0; best_parse=0
for run in 1 2 3; do
  "$EXE" replay --input "$WORK/log.csv" --out "$WORK/out.csv" --timing 2>"$WORK/err.txt" ||
    { cat "$WORK/err.txt" >&2; exit 1; }
  get() { awk -v k="$1" '$1 == "timing:" && $2 == k { print $3 }' "$WORK/err.txt"; }
  rows=$(get rows); e2e=$(get end_to_end_ticks_per_s); law=$(get law_only_ticks_per_s)
  parse=$(awk -v r="$rows" -v s="$(get read_parse_s)" 'BEGIN { printf "%.0f", r / s }')
  best_e2e=$(awk -v a="$best_e2e" -v b="$e2e" 'BEGIN { print (b > a ? b : a) }')
  best_law=$(awk -v a="$best_law" -v b="$law" 'BEGIN { print (b > a ? b : a) }')
  best_parse=$(awk -v a="$best_parse" -v b="$parse" 'BEGIN { print (b > a ? b : a) }')
done
echo "replay.ticks_per_s $best_e2e"
echo "replay.law_ticks_per_s $best_law"
echo "replay.parse_ticks_per_s $best_parse"
