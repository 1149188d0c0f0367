#!/usr/bin/env bash
# The evaluator as a user reaches it: exotune-design evaluate, text and --json, and
# its errors on bad parameter files and data folders.
set -euo pipefail
BIN="$1"; SRC="$2"
T="$(mktemp -d)"; trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$BIN/exotune-design" evaluate --data "$SRC/assets/normative" --json >"$T/out.json"
python3 - "$T/out.json" <<'PY' || fail "JSON contract"
import json, sys
d = json.load(open(sys.argv[1]))
acts = d["activities"]
assert len(acts) == 9, len(acts)
keys = ["name", "sim_power", "sim_torque", "exo_positive_work_J_per_kg",
        "bio_positive_work_reduction_pct", "hs_detection_rate", "hs_timing_error_ms"]
for a in acts:
    for k in keys:
        assert k in a, (a["name"], k)
    assert -1.0 <= a["sim_power"] <= 1.0
walk = [a for a in acts if "walk" in a["name"]]
assert len(walk) == 5 and all(a["hs_detection_rate"] >= 0.9 for a in walk)
sts = [a for a in acts if a["name"] == "opencap_sit_to_stand"][0]
assert sts["hs_detection_rate"] is None
PY

"$BIN/exotune-design" evaluate --data "$SRC/assets/normative" >"$T/out.txt"
grep -q "Hip-intensive activities" "$T/out.txt" || fail "table header"
grep -q "against an estimated moment" "$T/out.txt" || fail "STS label"

# A parameter file with a value out of range: exit 1, the parameter named.
"$BIN/exotune-design" params --json >"$T/table.json"
python3 - "$T/table.json" "$T/bad.json" <<'PY'
import json, sys
t = json.load(open(sys.argv[1]))
json.dump({"schema_hash": t["schema_hash"], "params": {"descent.lambda": 3.0}}, open(sys.argv[2], "w"))
PY
if "$BIN/exotune-design" evaluate --params "$T/bad.json" 2>"$T/err.txt"; then fail "accepted lambda 3"; fi
grep -q "descent.lambda" "$T/err.txt" || fail "error does not name descent.lambda: $(cat "$T/err.txt")"

# A folder with no normative file: a clear error, non-zero.
mkdir "$T/empty"
if "$BIN/exotune-design" evaluate --data "$T/empty" 2>"$T/err2.txt"; then fail "empty data accepted"; fi
grep -q "no normative activity" "$T/err2.txt" || fail "empty-folder message"
# Bad usage: exit 2.
set +e; "$BIN/exotune-design" evaluate --loa 7 >/dev/null 2>&1; rc=$?; set -e
[ "$rc" = 2 ] || fail "--loa 7 gave $rc, not 2"
echo "evaluate CLI ok"
