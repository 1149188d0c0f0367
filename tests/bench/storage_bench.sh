#!/usr/bin/env bash
# Storage figures (issue 6), one "figure.name value" line each:
#   storage.profile_save_p50_us storage.profile_save_p99_us
#   storage.recording_rate_x_realtime storage.recording_MB_per_hour
# Usage: bench/storage_bench.sh [BINDIR] [--dir DIR] [--saves N] [--minutes M]
# BINDIR defaults to build/release/bin. The database goes to a scratch folder next to
# the binaries (on the disk a real database would use) and is removed afterwards.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BINDIR="$ROOT/build/release/bin"
if [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; then BINDIR="$1"; shift; fi
EXE="$BINDIR/exotune-storage-bench"
[ -x "$EXE" ] || { echo "storage_bench.sh: $EXE is not built" >&2; exit 1; }
"$EXE" "$@"
