#!/usr/bin/env bash
# Phase-1 design figures (issue 3), one "figure.name value" line each:
#   design.fit_s                    wall time of a full fit (all activities, default settings)
#   design.sim_power.<activity>     power SIM of the fitted set, per activity (file stem)
# Usage: bench/design_bench.sh BINDIR [--seed N]
# The fitted set goes to a scratch file that is removed afterwards; nothing in assets/
# changes. design.fit_s is the fit's own wall time (the "wall_s" of `fit --json`).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BINDIR="${1:-$ROOT/build/release/bin}"
[ $# -gt 0 ] && shift
EXE="$BINDIR/exotune-design"
[ -x "$EXE" ] || { echo "design_bench.sh: $EXE is not built" >&2; exit 1; }
command -v jq >/dev/null || { echo "design_bench.sh: needs jq" >&2; exit 1; }
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
"$EXE" fit --json --out "$TMP/fit.json" "$@" >"$TMP/summary.json"
jq -r '"design.fit_s \(.wall_s)"' "$TMP/summary.json"
jq -r '.activities[] | select(.sim_power != null) | "design.sim_power.\(.name) \(.sim_power)"' "$TMP/summary.json"
