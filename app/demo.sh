#!/usr/bin/env bash
# ./exotune demo [--duration S]: the main job on its embedded default.
#
# 1. The in-silico evaluation of the shipped default profile (the paper's Table I).
# 2. The console on the simulated exoskeleton: a desktop window when a display is
#    there, else an offscreen scripted acclimation that writes screenshots and says
#    where they are. The console still runs its own in-process simulation (labelled
#    LOCAL SIMULATION); the DDS link to `exotune-controller --sim` is issue 5/7 work.
# Ctrl-C stops it; --duration S ends it by itself.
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
if [ ! -x "$BIN/exotune" ]; then
  echo "(the console is not built on this machine; the evaluation above is the demo)"
  exit 0
fi
DATA_HOME="${XDG_DATA_HOME:-$HOME/.local/share}/exotune"
mkdir -p "$DATA_HOME"
args=()
[ -n "$DURATION" ] && args+=(--duration "$DURATION")
if [ -n "${DISPLAY:-}" ]; then
  echo "== the console in a window (close it, or Ctrl-C, to stop) =="
  exec "$BIN/exotune" "${args[@]}"
fi
SHOTS="$DATA_HOME/demo-screenshots"
mkdir -p "$SHOTS"
echo "== no display: a scripted acclimation offscreen =="
# The script creates participant DEMO01: its own database, fresh each run (a second run
# on the same file would find DEMO01 taken and record nothing).
DEMO_DB="$DATA_HOME/demo.db"
rm -f "$DEMO_DB" "$DEMO_DB-wal" "$DEMO_DB-shm"
"$BIN/exotune" --offscreen --db "$DEMO_DB" --size 1280x800 \
  --script "$ROOT/assets/scripts/demo_acclimation.txt" --screenshots "$SHOTS" "${args[@]}"
echo "screenshots written to $SHOTS:"
ls -1 "$SHOTS"/demo_*.png
echo "records in $DEMO_DB (./exotune db --db $DEMO_DB sessions)"
