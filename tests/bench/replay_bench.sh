#!/usr/bin/env bash
# replay.ticks_per_s: exotune-design replay over a synthetic 10-minute, two-sided,
# 250 Hz log (150 000 ticks), timed inside the tool (bench/README: figures, not tests).
#
#   bench/replay_bench.sh BIN_DIR [SECONDS]
#
# Prints, one figure a line (ticks per second of wall time, or of CPU time: all threads):
#   replay.ticks_per_s                 end to end: read + parse + law + write every
#                                      intermediate exactly (the default output)
#   replay.ticks_per_cpu_s             the same per CPU-second
#   replay.decimals6_ticks_per_s       end to end with --decimals 6
#   replay.decimals6_ticks_per_cpu_s
#   replay.law_ticks_per_s             the law loop alone over the parsed log
#   replay.law_ticks_per_cpu_s
#   replay.parse_ticks_per_s           reading and parsing the log alone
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

# Best of three runs of each mode; CPU-time figures too, as the machine may be shared.
best() { sort -g | tail -1; }
run_mode() {  # $1: extra options; prints the timing lines of three runs
  for run in 1 2 3; do
    # A new output file each run: truncating the last run's 107 MB (freeing its page
    # cache) inside the timed open would bill this run for the previous one's output.
    rm -f "$WORK/out.csv"
    "$EXE" replay --input "$WORK/log.csv" --out "$WORK/out.csv" --timing $1 2>"$WORK/err.txt" ||
      { cat "$WORK/err.txt" >&2; exit 1; }
    cat "$WORK/err.txt"
  done
}
figure() {  # $1: timing lines, $2: key; rows / seconds, best run
  awk -v k="$2" '$1 == "timing:" && $2 == "rows" { rows = $3 }
                 $1 == "timing:" && $2 == k { printf "%.0f\n", rows / $3 }' <<<"$1" | best
}
exact=$(run_mode "")
rounded=$(run_mode "--decimals 6")
echo "replay.ticks_per_s $(figure "$exact" end_to_end_s)"
echo "replay.ticks_per_cpu_s $(figure "$exact" end_to_end_cpu_s)"
echo "replay.decimals6_ticks_per_s $(figure "$rounded" end_to_end_s)"
echo "replay.decimals6_ticks_per_cpu_s $(figure "$rounded" end_to_end_cpu_s)"
echo "replay.law_ticks_per_s $(figure "$exact" law_only_s)"
echo "replay.law_ticks_per_cpu_s $(figure "$exact" law_only_cpu_s)"
echo "replay.parse_ticks_per_s $(figure "$exact" read_parse_s)"
echo "replay_bench: $(nproc) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg)" >&2
