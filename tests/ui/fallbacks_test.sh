#!/usr/bin/env bash
# What the console does without its fonts, without a display, and on a real (virtual)
# display: clear messages, a fallback, or a working desktop window.
#   fallbacks_test.sh EXOTUNE
set -uo pipefail
EXE="$1"
fail=0
# 1. No DejaVu fonts: the built-in font, said so, and the console still runs.
err="$(EXOTUNE_FONT_DIR=/nonexistent "$EXE" --offscreen --local-sim --memory --frames 3 2>&1 >/dev/null)"
rc=$?
if [ $rc -ne 0 ] || [[ "$err" != *"using the built-in font"* ]]; then
  echo "FAIL missing fonts: rc=$rc, stderr: $err" >&2; fail=1
else echo "ok   missing fonts fall back to the built-in font"; fi
# 2. Desktop without a display: exit 1 with a message that says what to do.
err="$(env -u DISPLAY -u WAYLAND_DISPLAY "$EXE" --local-sim --memory --frames 3 2>&1 >/dev/null)"
rc=$?
if [ $rc -ne 1 ] || [[ "$err" != *"no display"*"--offscreen"* ]]; then
  echo "FAIL no display: rc=$rc, stderr: $err" >&2; fail=1
else echo "ok   no display: a clear message and exit 1"; fi
# 2b. Bad usage: exit 2 naming the option (a DDS priority out of 0-99, an unknown flag).
for bad in "--dds-receive-priority 100" "--dds-receive-priority x" "--no-such-flag"; do
  # shellcheck disable=SC2086
  err="$("$EXE" --offscreen --local-sim --memory --frames 3 $bad 2>&1 >/dev/null)"
  rc=$?
  opt="${bad%% *}"
  if [ $rc -ne 2 ] || [[ "$err" != *"$opt"* ]]; then
    echo "FAIL bad usage '$bad': rc=$rc, stderr: $err" >&2; fail=1
  else echo "ok   bad usage '$bad': exit 2 naming $opt"; fi
done
# 3. The desktop path (GLFW + OpenGL) on a virtual X display, when Xvfb is there.
if command -v xvfb-run >/dev/null; then
  # Under the sanitizer build, leak checking is off for this one run: Mesa's GLX driver
  # (dlopen'ed, no frame pointers, unsymbolizable) keeps 112 bytes per display
  # connection at exit. Leaks of exotune's own code are checked by every other test.
  err="$(ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0" \
    xvfb-run -a "$EXE" --local-sim --memory --frames 30 2>&1 >/dev/null)"
  rc=$?
  if [ $rc -ne 0 ]; then echo "FAIL desktop on Xvfb: rc=$rc, stderr: $err" >&2; fail=1
  else echo "ok   the desktop window runs on Xvfb"; fi
else
  echo "xvfb-run not installed: the desktop check did not run" >&2
  [ $fail -eq 0 ] && exit 77
fi
exit $fail
