#!/usr/bin/env bash
# The end-to-end session (issue 7): real processes, real link, real database.
#
#   e2e_session.sh BIN_DIR PKI_DIR OUT_DIR DOMAIN
#
# 1. exotune-controller --sim walks (walk.scenario) and serves the secured DDS link, with
#    its command log (every ack it sent, JSON lines). It tolerates loop stalls up to
#    500 ms (a VM stalls ~100 ms now and then; app/demo.sh says more): this test is
#    about the session, the overrun fault has its own tests.
# 2. The console, offscreen, connects to it and runs session.txt against a fresh SQLite
#    file: create participant, start session, auto-ramp to a torque target, two
#    parameter edits with feedback, apply, apply, revert, e-stop, release, end session.
# 3. exotune_e2e_check reads the database with the storage library and the device's
#    command log, and checks that they hold exactly what the session did, and agree.
set -uo pipefail
BIN="$1"; PKI="$2"; OUT="$3"; DOMAIN="$4"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$HERE/../.."
# DDS stays on loopback in tests (tests/CMakeLists.txt sets this for ctest).
case "${CYCLONEDDS_URI:-}" in
  *"name='lo'"*) ;;
  *) echo "e2e: CYCLONEDDS_URI does not pin DDS to lo; refusing to talk on the network" >&2
     exit 1 ;;
esac
rm -rf "$OUT"; mkdir -p "$OUT"
DEV_PID=""
cleanup() { [ -n "$DEV_PID" ] && kill -9 "$DEV_PID" 2>/dev/null; wait 2>/dev/null; }
trap cleanup EXIT

"$BIN/exotune-controller" --sim --scenario "$HERE/walk.scenario" \
  --normative "$ROOT/assets/normative" --device-id e2e-exo --domain "$DOMAIN" --pki "$PKI" \
  --participant unset --overrun-fault-ms 500 --command-log "$OUT/device-commands.jsonl" \
  --stats-json "$OUT/device-stats.json" >"$OUT/device.out" 2>"$OUT/device.err" &
DEV_PID=$!

"$BIN/exotune" --offscreen --size 1280x800 --device e2e-exo --domain "$DOMAIN" --pki "$PKI" \
  --db "$OUT/e2e.db" --script "$HERE/session.txt" --screenshots "$OUT/shots" \
  >"$OUT/console.out" 2>"$OUT/console.err"
rc=$?
cat "$OUT/console.out"
if [ $rc -ne 0 ]; then
  echo "e2e: the console script failed (exit $rc):" >&2
  cat "$OUT/console.err" >&2
  echo "--- device" >&2; tail -20 "$OUT/device.err" >&2
  exit 1
fi
kill -INT "$DEV_PID"
wait "$DEV_PID"; drc=$?
DEV_PID=""
if [ $drc -ne 0 ]; then
  echo "e2e: the device exited with $drc" >&2; cat "$OUT/device.err" >&2; exit 1
fi
"$BIN/exotune_e2e_check" --db "$OUT/e2e.db" --device-log "$OUT/device-commands.jsonl" \
  --participant E2E01
