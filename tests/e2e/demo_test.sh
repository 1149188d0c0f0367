#!/usr/bin/env bash
# `./exotune demo`'s job (app/demo.sh) as a user meets it, in a scratch data directory:
#   1. without a display: the scripted acclimation runs to its end, writes its
#      screenshots and its records, and stops the device;
#   2. with a display (Xvfb): Ctrl-C (SIGINT to the whole process group, as a terminal
#      sends it) stops the console and the device cleanly.
#   demo_test.sh ROOT BIN_DIR
set -uo pipefail
ROOT="$1"; BIN="$2"
H="$(mktemp -d "${TMPDIR:-/tmp}/exotune-demo-test.XXXXXX")"
PGID=""
cleanup() { [ -n "$PGID" ] && kill -KILL -- "-$PGID" 2>/dev/null; rm -rf "$H"; }
trap cleanup EXIT
export XDG_DATA_HOME="$H"
export EXOTUNE_DEMO_DOMAIN=175
D="$H/exotune"
fail=0
ok() { echo "ok   $1"; }
bad() { echo "FAIL $1" >&2; fail=1; }
leftover() { pgrep -f "exo-sim --domain $EXOTUNE_DEMO_DOMAIN" >/dev/null; }

# 1. Offscreen.
env -u DISPLAY -u WAYLAND_DISPLAY timeout 150 bash "$ROOT/app/demo.sh" "$BIN" >"$H/offscreen.out" 2>&1
rc=$?
[ $rc -eq 0 ] && ok "offscreen demo exits 0" || { bad "offscreen demo exit $rc"; tail -30 "$H/offscreen.out" >&2; }
for s in demo_ramping demo_holding demo_stride_view; do
  [ -s "$D/demo-screenshots/$s.png" ] && ok "screenshot $s.png" || bad "no screenshot $s.png"
done
grep -q "screenshots written to $D/demo-screenshots" "$H/offscreen.out" && ok "it says where the screenshots are" || bad "no word on the screenshots"
"$BIN/exotune-db" --db "$D/demo.db" participants 2>&1 | grep -q DEMO01 && ok "DEMO01 is in demo.db" || bad "DEMO01 not in demo.db"
grep -q '"kind":"calibrate","result":"accepted"' "$D/demo-device-commands.jsonl" && ok "the device calibrated (its command log)" || bad "no calibrate in the device's command log"
grep -q "device stopped: .*fault=0" "$H/offscreen.out" && ok "the device stopped without a fault" || bad "the device did not stop cleanly"
leftover && bad "a daemon is left running" || ok "no daemon left"

# 2. Desktop on Xvfb, then Ctrl-C.
if ! command -v xvfb-run >/dev/null; then
  echo "xvfb-run not installed: the Ctrl-C case did not run" >&2
  exit $([ $fail -eq 0 ] && echo 77 || echo 1)
fi
setsid xvfb-run -a bash "$ROOT/app/demo.sh" "$BIN" >"$H/desktop.out" 2>&1 &
PGID=$!
for _ in $(seq 1 100); do grep -q "console in a window" "$H/desktop.out" && break; sleep 0.2; done
sleep 6  # the console connects and draws
kill -INT -- "-$PGID"
for _ in $(seq 1 75); do kill -0 "$PGID" 2>/dev/null || break; sleep 0.2; done
if kill -0 "$PGID" 2>/dev/null; then bad "Ctrl-C did not stop the demo within 15 s"; else ok "Ctrl-C stopped the demo"; fi
PGID=""
grep -qE "(SIGINT|SIGTERM): ramping to zero, leaving motor mode" "$D/demo-device.log" && ok "the device ramped to zero and left motor mode" || { bad "the device was not stopped cleanly"; tail -5 "$D/demo-device.log" >&2; }
sleep 1
leftover && bad "a daemon is left running" || ok "no daemon left"
exit $fail
