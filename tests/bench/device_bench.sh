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
# plus companions (loop thread alone, wake latency, compute time), and the machine's own
# baseline, measured by cyclictest (rt-tests) with the same 4 ms period and length:
#   device.machine_wake_latency_p99_us   cyclictest wake latency p99 [us]
#   device.machine_wake_latency_max_us   its worst wake-up [us]
#   device.machine_stalls_over_period    wake-ups later than one 4 ms period: a loop on
#                                        this machine cannot have fewer overruns than this
# The runs are sequential (about 3 x SECONDS + 5 s): running them together would measure
# each other. The loop asks for SCHED_FIFO and mlockall; the figures say whether it got
# them (cyclictest asks for the same).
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
if command -v cyclictest >/dev/null; then
  # -m mlockall, -p 80 SCHED_FIFO (as the daemon asks), -i 4000 us, histogram to 100 ms.
  cyclictest -m -p 80 -i 4000 -l $((SECS * 250)) -h 100000 -q >"$WORK/cyclic.txt" 2>&1 ||
    { cat "$WORK/cyclic.txt" >&2; echo "device_bench: cyclictest failed" >&2; exit 1; }
else
  echo "device_bench: cyclictest (rt-tests) missing; ./exotune setup installs it" >&2
  : >"$WORK/cyclic.txt"
fi
python3 - "$WORK/250.json" "$WORK/1k.json" "$WORK/cyclic.txt" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))
b = json.load(open(sys.argv[2]))
hist = []  # (latency us, count) from cyclictest's histogram
for line in open(sys.argv[3]):
    f = line.split()
    if len(f) >= 2 and f[0].isdigit() and f[1].isdigit() and int(f[1]) > 0:
        hist.append((int(f[0]), int(f[1])))
if hist:
    total = sum(c for _, c in hist)
    seen, p99 = 0, None
    for lat, c in hist:
        seen += c
        if p99 is None and seen >= 0.99 * total:
            p99 = lat
    overflow = 0
    for line in open(sys.argv[3]):
        if line.startswith("# Histogram Overflows:"):
            overflow = int(line.split(":")[1].split()[0])
    print(f"device.machine_wake_latency_p99_us {p99}")
    worst = [l for l in open(sys.argv[3]) if l.startswith("# Max Latencies:")]
    print(f"device.machine_wake_latency_max_us {int(worst[0].split(':')[1].split()[0]) if worst else hist[-1][0]}")
    print(f"device.machine_stalls_over_period {sum(c for l, c in hist if l > 4000) + overflow}")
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
