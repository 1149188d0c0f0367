#!/usr/bin/env bash
# One screenshot test: run a script offscreen, compare every screenshot it took with
# its golden. screenshot_test.sh EXOTUNE COMPARE SCRIPT GOLDEN_DIR OUT_DIR
# On failure OUT_DIR keeps NAME.png (actual) and NAME.diff.png for each mismatch.
set -uo pipefail
EXE="$1"; COMPARE="$2"; SCRIPT="$3"; GOLDEN="$4"; OUT="$5"
rm -rf "$OUT"; mkdir -p "$OUT"
"$EXE" --offscreen --local-sim --memory --size 1280x800 --script "$SCRIPT" --screenshots "$OUT" || {
  echo "script failed: $SCRIPT" >&2; exit 1; }
status=0; n=0
for png in "$OUT"/*.png; do
  [ -e "$png" ] || continue
  name="$(basename "$png" .png)"
  case "$name" in *.diff) continue ;; esac
  n=$((n + 1))
  if [ ! -f "$GOLDEN/$name.png" ]; then
    echo "no golden for $name: run tests/ui/regen_goldens.sh BIN_DIR" >&2; status=1; continue
  fi
  "$COMPARE" "$GOLDEN/$name.png" "$png" "$OUT/$name.diff.png" || {
    echo "MISMATCH $name: actual $png, diff $OUT/$name.diff.png" >&2; status=1; }
done
[ "$n" -gt 0 ] || { echo "the script took no screenshot" >&2; exit 1; }
exit $status
