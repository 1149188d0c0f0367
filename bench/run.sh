#!/usr/bin/env bash
# ./exotune bench [--json FILE]: run every benchmark, print a table of figures and,
# with --json, write one flat JSON object {"figure.name": number, ...}.
# Each part contributes a script bench/<part>_bench.sh BIN_DIR printing
# `figure.name value` lines; the controller's figures come from its benchmark binary.
set -uo pipefail
BIN="$1"; shift
JSON=""
while [ $# -gt 0 ]; do
  case "$1" in
    --json) JSON="$2"; shift 2 ;;
    *) echo "usage: ./exotune bench [--json FILE]" >&2; exit 2 ;;
  esac
done
HERE="$(cd "$(dirname "$0")" && pwd)"
OUT="$(mktemp)"; trap 'rm -f "$OUT"' EXIT
status=0
"$BIN/exotune_bench_controller" --figures >>"$OUT" || status=1
for s in "$HERE"/*_bench.sh; do
  [ -e "$s" ] || continue
  echo "[bench] $(basename "$s")" >&2
  bash "$s" "$BIN" >>"$OUT" || { echo "[bench] $(basename "$s") failed" >&2; status=1; }
done
printf '%-45s %s\n' "figure" "value"
grep -E '^[A-Za-z0-9_.]+ [-+0-9.eE]+$' "$OUT" | sort | awk '{printf "%-45s %s\n", $1, $2}'
if [ -n "$JSON" ]; then
  grep -E '^[A-Za-z0-9_.]+ [-+0-9.eE]+$' "$OUT" | sort |
    awk 'BEGIN{printf "{"} {printf "%s\"%s\": %s", (NR>1?", ":""), $1, $2} END{print "}"}' >"$JSON"
  echo "wrote $JSON" >&2
fi
exit $status
