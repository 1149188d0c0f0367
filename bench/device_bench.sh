#!/usr/bin/env bash
# Device figures (issue 4): the daemon's loop on the simulated exoskeleton, 60 s each.
#
#   bench/device_bench.sh BIN_DIR [SECONDS]
#
# Prints, one figure a line:
#   device.loop_jitter_p99_us        period jitter p99 at 250 Hz [us]: |period - 4 ms|
#   device.loop_jitter_p99_us_1khz   the same at 1 kHz
#   device.overruns                  ticks at 250 Hz whose work ended after the next deadline
#   device.cpu_pct                   the daemon's CPU at 250 Hz, % of one core (the whole
#                                    process: loop, simulated exoskeleton, main thread)
# plus companions (loop thread alone, wake latency, compute time). The runs are
# sequential (about 2 x SECONDS + 5 s): running them together would measure each other.
# The loop asks for SCHED_FIFO and mlockall; the figures say whether it got them.
set -euo pipefail
BIN="${1:?usage: device_bench.sh BIN_DIR [SECONDS]}"
SECS="${2:-60}"
EXE="$BIN/exotune-controller"
[ -x "$EXE" ] || { echo "device_bench: $EXE not built" >&2; exit 1; }
WORK="$(mktemp -d "${TMPDIR:-/tmp}/exotune-device-bench.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT

run() {  # $1 rate, $2 output json
  "$EXE" --sim --start --loa 0.4 --rate "$1" --duration "$SECS" --stats-json "$2" \
    2>"$WORK/err.txt" || { cat "$WORK/err.txt" >&2; exit 1; }
}
run 250 "$WORK/250.json"
run 1000 "$WORK/1k.json"
python3 - "$WORK/250.json" "$WORK/1k.json" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))
b = json.load(open(sys.argv[2]))
print(f"device.loop_jitter_p99_us {a['jitter_us']['p99']:.0f}")
print(f"device.loop_jitter_p99_us_1khz {b['jitter_us']['p99']:.0f}")
print(f"device.overruns {a['overruns']}")
print(f"device.cpu_pct {a['cpu_pct']['process']:.2f}")
print(f"device.loop_thread_cpu_pct {a['cpu_pct']['loop_thread']:.2f}")
print(f"device.wake_latency_p99_us {a['wake_latency_us']['p99']:.0f}")
print(f"device.compute_p99_us {a['compute_us']['p99']:.0f}")
print(f"device.overruns_1khz {b['overruns']}")
print(f"device.cpu_pct_1khz {b['cpu_pct']['process']:.2f}")
rt = "SCHED_FIFO" if a["realtime"] else "no real-time priority"
print(f"device_bench: {rt}, mlockall {'yes' if a['memory_locked'] else 'no'}; "
      f"jitter max {a['jitter_us']['max']:.0f} us (250 Hz), {b['jitter_us']['max']:.0f} us (1 kHz)",
      file=sys.stderr)
PY
echo "device_bench: $(nproc) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg)" >&2
