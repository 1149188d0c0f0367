#!/usr/bin/env bash
# ./exotune demo: the main job on its embedded default.
# Until the console and the simulated device daemon land (issues 4, 5, 7), the demo is
# the in-silico evaluation of the shipped default profile over the shipped normative
# data: the paper's Table I for this build.
set -euo pipefail
BIN="$1"; shift
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
echo "exotune demo: in-silico evaluation of the default profile (console: issue 7)"
exec "$BIN/exotune-design" evaluate --data "$ROOT/assets/normative" "$@"
