#!/usr/bin/env bash
# The link's figures (issue 5), DDS Security on, device and console as separate
# processes on this host (loopback). The device is the daemon, `exotune-controller --sim`
# (the simulated exoskeleton behind the real runtime: its telemetry path, its commands at
# tick boundaries, its AK80-9 frames on the simulated CAN bus, where --estop-log notes when
# each e-stop's zero-torque frame went onto the bus); the console is
# exotune_link_test_client.
#
#   bench/link_bench.sh BIN_DIR [TELEMETRY_SECONDS]      (default 60; about 100 s in all)
#
# Prints, one figure a line:
#   link.telemetry_latency_p50_us   tick -> console receive, reliable (the chosen QoS)
#   link.telemetry_latency_p99_us
#   link.telemetry_loss             samples lost of those sent over TELEMETRY_SECONDS
#   link.telemetry_sent             samples the device sent in that window
#   link.ack_p99_ms                 set_loa sent -> ack received (includes the wait for the
#                                   loop's next tick boundary: the ack says what it did)
#   link.estop_p99_ms               e-stop sent -> zero-torque frame on the daemon's CAN bus
#   link.telemetry_be_latency_p50_us / _p99_us / link.telemetry_be_loss   best effort, 10 s
#   link.telemetry_batch10_latency_p50_us / _p99_us   reliable, flushed every 10 samples, 10 s
set -euo pipefail
BIN="${1:?usage: link_bench.sh BIN_DIR [TELEMETRY_SECONDS]}"
SECS="${2:-60}"
HERE="$(cd "$(dirname "$0")" && pwd)"
DEV="$BIN/exotune-controller"
CLI="$BIN/exotune_link_test_client"
for x in "$DEV" "$CLI"; do [ -x "$x" ] || { echo "link_bench: $x not built" >&2; exit 1; }; done
# On loopback (the goals are loopback figures; and nothing goes onto the network).
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-<General><Interfaces><NetworkInterface name='lo'/></Interfaces></General>}"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/exotune-link-bench.XXXXXX")"
DEV_PID=""
cleanup() { [ -n "$DEV_PID" ] && kill "$DEV_PID" 2>/dev/null; wait 2>/dev/null; rm -rf "$WORK"; }
trap cleanup EXIT
bash "$HERE/../../app/link/make-dev-pki.sh" "$WORK/pki" 2>/dev/null
DOMAIN=$((200 + RANDOM % 30))
# The console's Cyclone receive thread (it delivers the telemetry) at SCHED_FIFO 50 when
# this user may (root, or an rtprio limit), as the daemon's loop and bridge are; under the
# machine's load its wake-up was most of what was left of the tail (app/link/README.md
# "Measured"). LINK_BENCH_CONSOLE_RT=0: a normal thread.
CLI_RT=""
if [ "${LINK_BENCH_CONSOLE_RT:-1}" != 0 ] && chrt -f 1 true 2>/dev/null; then
  CLI_RT="--receive-priority 50"
fi
echo "[link_bench] console receive thread: ${CLI_RT:-normal}" >&2

# run_case NAME DEVICE_FLAGS CLIENT_FLAGS SCRIPT -> client output in $WORK/NAME.out
run_case() {
  local name="$1" dflags="$2" cflags="$3" script="$4"
  # --overrun-fault-ms 500: a loop stall of this shared machine (~100 ms now and then)
  # must not latch the overrun fault in the middle of a figure (app/controller/README.md).
  # shellcheck disable=SC2086
  "$DEV" --sim --device-id bench --domain "$DOMAIN" --pki "$WORK/pki" --command-rate-limit 1000 \
    --overrun-fault-ms 500 --estop-log "$WORK/estop.log" $dflags \
    >"$WORK/$name.dev" 2>"$WORK/$name.dev.err" &
  DEV_PID=$!
  # shellcheck disable=SC2086
  printf '%s\nquit\n' "$script" | "$CLI" --domain "$DOMAIN" --pki "$WORK/pki" $CLI_RT $cflags \
    >"$WORK/$name.out" 2>"$WORK/$name.err" || true
  kill "$DEV_PID" 2>/dev/null || true
  wait "$DEV_PID" 2>/dev/null || true
  DEV_PID=""
  DOMAIN=$((DOMAIN + 1))
}
field() { sed -n "s/.*[ ]$2=\([^ ]*\).*/\1/p" "$WORK/$1.out" | grep -m1 . || echo nan; }
line() { grep -m1 "^$2" "$WORK/$1.out" >"$WORK/$1.$2" || true; sed -n "s/.*[ ]$3=\([^ ]*\).*/\1/p" "$WORK/$1.$2" | head -1; }

echo "[link_bench] reliable telemetry for ${SECS} s, acks, e-stops (security on)" >&2
run_case main "" "" "wait-state bench idle 20000
sleep 1000
telemetry bench $SECS
ack-bench bench 300
estop-bench bench 50 $WORK/estop.log"
grep -q '^ok' "$WORK/main.out" || { echo "link_bench: device not discovered or not ready" >&2; cat "$WORK/main.err" "$WORK/main.dev.err" >&2; exit 1; }
echo "[link_bench] best-effort and batched telemetry, 10 s each" >&2
run_case be "--telemetry-best-effort" "--best-effort" "wait-state bench idle 20000
sleep 1000
telemetry bench 10"
run_case batch "--telemetry-batch 10" "" "wait-state bench idle 20000
sleep 1000
telemetry bench 10"

echo "link.telemetry_latency_p50_us $(line main telemetry p50_us)"
echo "link.telemetry_latency_p99_us $(line main telemetry p99_us)"
echo "link.telemetry_loss $(line main telemetry lost)"
echo "link.telemetry_sent $(line main telemetry sent)"
echo "link.ack_p99_ms $(line main ackbench p99_ms)"
echo "link.estop_p99_ms $(line main estop p99_ms)"
echo "link.telemetry_be_latency_p50_us $(line be telemetry p50_us)"
echo "link.telemetry_be_latency_p99_us $(line be telemetry p99_us)"
echo "link.telemetry_be_loss $(line be telemetry lost)"
echo "link.telemetry_batch10_latency_p50_us $(line batch telemetry p50_us)"
echo "link.telemetry_batch10_latency_p99_us $(line batch telemetry p99_us)"
grep -h -E "^(ackbench|estop) " "$WORK/main.out" | sed "s/^/[link_bench] /" >&2 || true
