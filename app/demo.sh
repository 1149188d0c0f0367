#!/usr/bin/env bash
# ./exotune demo [--duration S]: the main job on its embedded default.
#
# 1. The in-silico evaluation of the shipped default profile (the paper's Table I).
# 2. The simulated exoskeleton, `exotune-controller --sim` (a scenario touring the
#    activities: walking at three speeds, stairs, sitting down and standing up), and
#    the console connected to it over the DDS link, secured with a development PKI
#    (made once in the user's data directory with app/link/make-dev-pki.sh). DDS stays
#    on this machine (loopback) unless CYCLONEDDS_URI says otherwise.
#    With a display: the console in a window, recording into the user's database.
#    Without one: an offscreen scripted acclimation that writes screenshots and says
#    where they are, recording into a fresh demo database.
# Ctrl-C stops both cleanly (the device ramps its torque to zero and leaves motor
# mode); --duration S ends it by itself.
set -euo pipefail
BIN="$1"; shift
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
DURATION=""
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION="$2"; shift 2 ;;
    *) echo "usage: ./exotune demo [--duration S]" >&2; exit 2 ;;
  esac
done
echo "== exotune demo: in-silico evaluation of the default profile =="
"$BIN/exotune-design" evaluate --data "$ROOT/assets/normative"
echo
if [ ! -x "$BIN/exotune" ] || [ ! -x "$BIN/exotune-controller" ]; then
  echo "(the console or the daemon is not built on this machine; the evaluation above is the demo)"
  exit 0
fi
DATA_HOME="${XDG_DATA_HOME:-$HOME/.local/share}/exotune"
mkdir -p "$DATA_HOME"

# The development PKI: a clinic CA and the device, console and observer identities.
PKI="$DATA_HOME/pki"
if [ ! -f "$PKI/console.permissions.p7s" ] || [ ! -f "$PKI/device.permissions.p7s" ]; then
  echo "== making a development PKI in $PKI (openssl) =="
  bash "$ROOT/app/link/make-dev-pki.sh" "$PKI" >/dev/null
fi
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-<General><Interfaces><NetworkInterface name='lo'/></Interfaces></General>}"
DOMAIN="${EXOTUNE_DEMO_DOMAIN:-42}"
DEVICE=exo-sim

echo "== the simulated exoskeleton: exotune-controller --sim as device $DEVICE (DDS domain $DOMAIN, secured) =="
# --overrun-fault-ms 500: a virtual machine can stall the loop for ~100 ms now and then
# (measured here: wake latency max 102 ms under SCHED_FIFO on an idle VM), and a real
# device rightly latches that as a fault at 20 ms. The simulated device of the demo
# drives no motors, so it tolerates such stalls and the demo runs through.
dev_args=(--sim --scenario "$ROOT/assets/scripts/demo_tour.scenario" --device-id "$DEVICE" --domain "$DOMAIN" --pki "$PKI" --overrun-fault-ms 500
  --command-log "$DATA_HOME/demo-device-commands.jsonl")
# A background job of a script ignores SIGINT; the daemon is stopped with SIGTERM.
"$BIN/exotune-controller" "${dev_args[@]}" >"$DATA_HOME/demo-device.log" 2>&1 &
DEV_PID=$!
CON_PID=""
stop_all() {
  [ -n "$CON_PID" ] && kill -TERM "$CON_PID" 2>/dev/null || true
  if kill -0 "$DEV_PID" 2>/dev/null; then
    kill -TERM "$DEV_PID" 2>/dev/null || true
    wait "$DEV_PID" 2>/dev/null || true
    echo "device stopped: $(tail -1 "$DATA_HOME/demo-device.log")"
  fi
}
trap stop_all EXIT
trap 'echo; echo "Ctrl-C: stopping the console and the device"; exit 130' INT TERM

con_args=(--device "$DEVICE" --domain "$DOMAIN" --pki "$PKI" --wait 20)
if [ -n "${DISPLAY:-}" ]; then
  echo "== the console in a window (close it, or Ctrl-C, to stop) =="
  # --duration S ends the window by itself (the scripted run below ends with its script).
  [ -n "$DURATION" ] && con_args+=(--duration "$DURATION")
  "$BIN/exotune" "${con_args[@]}" &
  CON_PID=$!
  wait "$CON_PID" || true
  CON_PID=""
  exit 0
fi
SHOTS="$DATA_HOME/demo-screenshots"
mkdir -p "$SHOTS"
echo "== no display: a scripted acclimation offscreen =="
# The script creates participant DEMO01: its own database, fresh each run (a second run
# on the same file would find DEMO01 taken and record nothing).
DEMO_DB="$DATA_HOME/demo.db"
rm -f "$DEMO_DB" "$DEMO_DB-wal" "$DEMO_DB-shm"
"$BIN/exotune" --offscreen --db "$DEMO_DB" --size 1280x800 "${con_args[@]}" \
  --script "$ROOT/assets/scripts/demo_acclimation.txt" --screenshots "$SHOTS" &
CON_PID=$!
rc=0
wait "$CON_PID" || rc=$?
CON_PID=""
[ $rc -eq 0 ] || { echo "the console exited with $rc" >&2; exit $rc; }
echo "screenshots written to $SHOTS:"
ls -1 "$SHOTS"/demo_*.png
echo "records in $DEMO_DB (./exotune db --db $DEMO_DB participants)"
echo "the device's command log: $DATA_HOME/demo-device-commands.jsonl"
