#!/usr/bin/env bash
# Regenerate the golden screenshots after a deliberate change to the UI:
#   tests/ui/regen_goldens.sh [BIN_DIR]      (default: build/release/bin)
# Runs every tests/ui/scripts/*.txt offscreen and writes their screenshots into
# assets/golden/. Look at them (and at `git diff --stat`) before committing.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BIN="${1:-$ROOT/build/release/bin}"
[ -x "$BIN/exotune" ] || { echo "no $BIN/exotune: build first" >&2; exit 1; }
mkdir -p "$ROOT/assets/golden"
for s in "$ROOT"/tests/ui/scripts/*.txt; do
  echo "[golden] $(basename "$s")"
  "$BIN/exotune" --offscreen --local-sim --memory --size 1280x800 --script "$s" --screenshots "$ROOT/assets/golden"
done
