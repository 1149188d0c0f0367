#!/bin/sh
# Builds the libFuzzer targets with clang and runs each for a bounded time.
#   run_fuzz.sh SOURCE_DIR BUILD_DIR [SECONDS_PER_TARGET]
# Exit 0 when both built and found nothing, 1 on a build failure or a finding,
# 77 (SKIPPED) when clang or libFuzzer is missing.
set -u
SRC="$1"; OUT="$2"; SECS="${3:-${EXOTUNE_FUZZ_SECONDS:-20}}"
CLANGXX=$(command -v clang++ || command -v clang++-14) || { echo "SKIPPED: clang++ not installed"; exit 77; }
echo 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }' > "$OUT.probe.cpp" 2>/dev/null ||
  { mkdir -p "$(dirname "$OUT")"; echo 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }' > "$OUT.probe.cpp"; }
"$CLANGXX" -fsanitize=fuzzer "$OUT.probe.cpp" -o "$OUT.probe" 2>/dev/null || { echo "SKIPPED: $CLANGXX cannot link -fsanitize=fuzzer"; exit 77; }
rm -f "$OUT.probe" "$OUT.probe.cpp"

cmake -S "$SRC/tests/device/fuzz" -B "$OUT" -G Ninja -DCMAKE_CXX_COMPILER="$CLANGXX" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DEXOTUNE_DEVICE_DIR="$SRC/device" > "$OUT.configure.log" 2>&1 ||
  { cat "$OUT.configure.log"; echo "FAILED: configuring the fuzz targets"; exit 1; }
cmake --build "$OUT" -j 2 || { echo "FAILED: building the fuzz targets"; exit 1; }

# Seeds: golden vectors of tests/device (a reply, a command, a special frame, MIP packets).
mkdir -p "$OUT/corpus/can" "$OUT/corpus/mip"
printf '001#0180008008001900' > "$OUT/corpus/can/reply"
printf '  can0  001   [8]  7F FF 7F F0 00 00 07 FF' > "$OUT/corpus/can/candump"
printf '\001\000\000\000\000\010\377\377\377\377\377\377\377\375' > "$OUT/corpus/can/special"
printf '\165\145\001\002\002\001\340\306' > "$OUT/corpus/mip/ping"
printf '\165\145\200\034\016\004\077\200\000\000\000\000\000\000\277\200\000\000\016\005\077\000\000\000\276\200\000\000\100\000\000\000\126\070' > "$OUT/corpus/mip/sensor"

rc=0
for t in can mip; do
  echo "== fuzzing ${t} decoders for ${SECS}s"
  trc=0
  (cd "$OUT" && ./${t}_fuzz -max_total_time="$SECS" -timeout=5 -rss_limit_mb=1024 \
     -max_len=600 -print_final_stats=1 "corpus/$t") > "$OUT/$t.log" 2>&1 || trc=1
  grep -E 'stat::number_of_executed_units|Done|ERROR|SUMMARY|crash-|deadly signal' "$OUT/$t.log" | head -20
  if [ $trc -ne 0 ]; then
    rc=1
    grep -A40 'ERROR' "$OUT/$t.log" | head -60
    echo "FAILED: ${t}_fuzz found a problem (reproducer in $OUT/crash-*)"
  fi
done
exit $rc
