#!/usr/bin/env bash
# tests/bench/run.sh collects figures into a table and a flat JSON object, and fails loudly on a
# figure that is not a number or is printed twice (arch.bench_run_collects_figures).
set -euo pipefail
SRC="${1:?usage: bench_run_check.sh SOURCE_DIR}"
W="$(mktemp -d)"; trap 'rm -rf "$W"' EXIT
mkdir -p "$W/bench" "$W/bin"
cp "$SRC/tests/bench/run.sh" "$W/bench/run.sh"
printf '#!/bin/sh\necho "controller.tick_ns 120.5"\necho "controller.allocations_per_tick 0.000000"\n' \
  >"$W/bin/exotune_bench_controller"
chmod +x "$W/bin/exotune_bench_controller"
cat >"$W/bench/good_bench.sh" <<'G'
echo "Benchmark   Time   CPU"
echo "BM_Tick/repeats:9_median 181 ns 119 ns 9"
echo "part.count 3"
echo "part.rate_x 1.5e3"
echo "part.neg -2.25"
G
bash "$W/bench/run.sh" "$W/bin" --json "$W/good.json" >"$W/table.txt" 2>"$W/err.txt" ||
  { echo "FAIL: good figures rejected"; cat "$W/err.txt"; exit 1; }
python3 - "$W/good.json" <<'PY'
import json, sys
got = json.load(open(sys.argv[1]))
want = {"controller.tick_ns": 120.5, "controller.allocations_per_tick": 0.0,
        "part.count": 3, "part.rate_x": 1500.0, "part.neg": -2.25}
assert got == want, f"JSON {got} != {want}"
PY
grep -q '^part.count  *3$' "$W/table.txt" || { echo "FAIL: table lacks part.count"; exit 1; }
cat >"$W/bench/bad_bench.sh" <<'B'
echo "part.plus +1"
echo "part.count 4"
B
if bash "$W/bench/run.sh" "$W/bin" --json "$W/bad.json" >/dev/null 2>"$W/err.txt"; then
  echo "FAIL: a bad figure and a duplicate passed"; exit 1
fi
grep -q "part.plus: '+1' is not a number" "$W/err.txt" || { echo "FAIL: no message for +1"; cat "$W/err.txt"; exit 1; }
grep -q "part.count: printed twice" "$W/err.txt" || { echo "FAIL: no message for the duplicate"; exit 1; }
echo "tests/bench/run.sh: figures collected, bad ones refused"
