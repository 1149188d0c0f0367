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
# Figures are `name value` lines, the name dotted (part.figure). A figure line whose
# value is not a number, or a name printed twice, fails the run rather than vanishing
# from the table or the JSON.
python3 - "$OUT" "$JSON" <<'PY' || status=1
import json, re, sys
figure = re.compile(r"^([a-z][A-Za-z0-9_]*(?:\.[A-Za-z0-9_]+)+) (\S+)$")
number = re.compile(r"^-?(?:0|[1-9][0-9]*)(?:\.[0-9]+)?(?:[eE][-+]?[0-9]+)?$")
figures, bad = {}, []
for line in open(sys.argv[1]):
    m = figure.match(line.rstrip("\n"))
    if not m:
        continue
    name, value = m.groups()
    if not number.match(value):
        bad.append(f"{name}: '{value}' is not a number")
    elif name in figures:
        bad.append(f"{name}: printed twice ({figures[name]} and {value})")
    else:
        figures[name] = float(value) if any(c in value for c in ".eE") else int(value)
print(f"{'figure':<45} value")
for name in sorted(figures):
    print(f"{name:<45} {figures[name]}")
for b in bad:
    print(f"[bench] bad figure {b}", file=sys.stderr)
if sys.argv[2]:
    with open(sys.argv[2], "w") as f:
        json.dump(dict(sorted(figures.items())), f)
        f.write("\n")
    print(f"wrote {sys.argv[2]}", file=sys.stderr)
sys.exit(1 if bad else 0)
PY
exit $status
