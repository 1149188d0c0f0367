#!/bin/sh
# The daemon in hardware mode, end to end (issue 4): `exotune-controller --can vcan0
# --imu-left/-right/-torso /dev/pts/N` against `exotune-controller sim-rig`, the simulated
# exoskeleton on the real kernel's vcan0 and three real pseudo-terminals. Runs inside the
# qemu guest (qemu_can_test.sh; this machine's kernel has no CAN):
#
#   qemu_can_test.sh hardware_mode_test.sh BIN_DIR SOURCE_DIR
#
# Cases, each a fresh rig and daemon (every check reads what went over the wire: the rig's
# candump of the frames the daemon sent, decoded with `exotune-controller can-decode`):
#   assist      walks at LoA 0.5 for 8 s: both motors enter motor mode, get MIT commands
#               with torque, and leave motor mode at the end with the last torque 0; the
#               IMUs got the start-up commands and streamed; no fault.
#   imu_lost    the left IMU's tty hangs up at 8 s: fault 6 latched; from detection the
#               torque only falls, and it is 0 on every frame from 0.3 s after (the 0.2 s
#               ramp); the daemon exits 0.
#   reply_loss  the left motor stops answering at 8 s: fault 41, the same ramp, the
#               motors leave motor mode.
#   can_down    vcan0 goes down for 1 s: fault 8, the same ramp on every frame once it is
#               up again, no crash, the daemon exits 0.
set -u
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
BIN="$1"
SRC="$2"
CTL="$BIN/exotune-controller"
W="${TMPDIR:-/tmp}/hw"
# 100 Hz, not 250: two processes in an emulated guest on a shared host (the law and
# the transports are the same at any rate; the 250 Hz timing is the bench's).
RATE=100
FAILS=0
fail() { echo "FAIL [$CASE]: $*"; FAILS=$((FAILS + 1)); }
ok() { echo "ok   [$CASE]: $*"; }
mkdir -p "$W"

cat > "$W/walk.scenario" <<SC
seed 3
stand 2
walk natural 60
SC
cat > "$W/imu_lost.scenario" <<SC
seed 3
stand 2
walk natural 60
at 8 imu_lost left
SC
cat > "$W/reply_loss.scenario" <<SC
seed 3
stand 2
walk natural 60
at 8 can_reply_loss left
SC

# The emulated guest runs 10-50 times slower than the hardware and shares the host's
# cores, so its loop stalls for tens of ms now and then: the supervision windows are
# widened (overrun 500 ms, motor replies 200 ms, IMU samples 200 ms) so that the faults
# this test injects are the ones that latch. Timing is the bench's to measure.
python3 - "$SRC/assets/profiles/default.json" "$W/params.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["params"]["safety.stale_timeout"] = 0.2
json.dump(p, open(sys.argv[2], "w"), indent=2)
PY

# run_case NAME SCENARIO DAEMON_SECONDS [ACTION]: rig + daemon; ACTION runs 8 s after the daemon starts.
run_case() {
  CASE="$1"
  rm -rf "$W/$CASE"
  mkdir -p "$W/$CASE"
  D="$W/$CASE"
  "$CTL" sim-rig --can vcan0 --rate $RATE --imu-dir "$D/imu" --scenario "$2" --normative "$SRC/assets/normative" \
    --candump "$D/rig.candump" --summary-json "$D/rig.json" > "$D/rig.out" 2> "$D/rig.err" &
  RIG=$!
  i=0
  while ! grep -q '^READY' "$D/rig.out" 2>/dev/null; do
    i=$((i + 1))
    [ $i -gt 100 ] && { fail "the rig did not get ready"; cat "$D/rig.err"; kill $RIG; return; }
    sleep 0.1
  done
  "$CTL" --can vcan0 --imu-left "$D/imu/left" --imu-right "$D/imu/right" \
    --imu-torso "$D/imu/torso" --rate $RATE --start --loa 0.5 --duration "$3" --overrun-fault-ms 500 \
    --reply-timeout-ms 200 --params "$W/params.json" \
    --stats-json "$D/stats.json" > "$D/daemon.out" 2> "$D/daemon.err" &
  DAEMON=$!
  if [ -n "${4:-}" ]; then
    # After some seconds of assistance (the emulated start-up itself takes seconds; the
    # check finds when the wire went quiet).
    sleep 8
    sh -c "$4"
  fi
  wait $DAEMON
  DRC=$?
  kill -TERM $RIG
  wait $RIG
  echo "--- $CASE: daemon exit $DRC"
  tail -3 "$D/daemon.err"
  "$CTL" can-decode --as command --json < "$D/rig.candump" > "$D/commands.jsonl" 2>/dev/null
  # Frames from the motors are replies, not commands: can-decode rejects them; keep
  # only the motors' commands (IDs 1, 2).
  python3 - "$D" "$CASE" "$DRC" $RATE <<'PY' || { FAILS=$((FAILS + 1)); cat "$D/stats.json" "$D/rig.json"; tail -n 5 "$D/daemon.err" "$D/rig.err"; }
import json, sys
d, case, drc, rate = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
stats = json.load(open(d + "/stats.json"))
rig = json.load(open(d + "/rig.json"))
times = [float(l.split(")")[0][1:]) for l in open(d + "/rig.candump")]
decoded = [json.loads(l) for l in open(d + "/commands.jsonl")]
assert len(times) == len(decoded), (len(times), len(decoded))
# The daemon's commands to motors 1 and 2 (the replies share the log, under ID 0).
cmds = [(t, o) for t, o in zip(times, decoded)
        if o.get("kind") == "mit_command" and o.get("can_id") in (1, 2)]
bad = []
# A zero torque command decodes to the 12-bit code's nearest value, within one quantum
# of the profile's torque range (36 N·m / 4095 for the AK80-9).
ZERO = 0.01
def check(cond, what):
    print(("ok   " if cond else "FAIL ") + "[%s]: %s" % (case, what))
    if not cond: bad.append(what)
check(drc == 0, "the daemon exits 0 (got %d)" % drc)
check(stats["ticks"] > 0.8 * rate * stats["duration_s"], "ticks %d in %.1f s" % (stats["ticks"], stats["duration_s"]))
for m in (0, 1):
    mo = rig["motors"][m]
    check(mo["enter"] >= 1, "motor %d entered motor mode (%d)" % (m + 1, mo["enter"]))
    check(mo["commands"] > 2 * rate, "motor %d got %d MIT commands" % (m + 1, mo["commands"]))
    check(mo["exit"] >= 1, "motor %d left motor mode (%d)" % (m + 1, mo["exit"]))
    check(abs(mo["last_torque_Nm"]) <= ZERO, "motor %d's last torque is 0 (%g)" % (m + 1, mo["last_torque_Nm"]))
for i, imu in enumerate(rig["imus"]):
    check(imu["bytes_from_host"] > 0, "IMU %s got the start-up commands (%d bytes)" % (imu["name"], imu["bytes_from_host"]))
    check(imu["bytes_to_host"] > 10000, "IMU %s streamed %d bytes" % (imu["name"], imu["bytes_to_host"]))
# When the fault began: 8 s of the rig's clock (the scenario's, from the daemon's first
# CAN frame), or for can_down the last frame before the wire went quiet for more than
# 0.1 s (after 3 s).
tf = 8.0 if case != "assist" else times[-1]
if case == "can_down":
    gaps = [a for a, b in zip(times, times[1:]) if a > 3.0 and b - a > 0.1]
    check(bool(gaps), "a silent stretch on the wire while vcan0 was down")
    tf = gaps[0] if gaps else 8.0
before = [abs(o["torque_Nm"]) for t, o in cmds if t < tf]
check(max(before or [0]) > 1.0, "assisting before %.2f s: peak %.2f N·m" % (tf, max(before or [0])))
def after_fault(fault, tf, detect_s):
    check(stats["fault"] == fault or fault in stats["recent_faults"],
          "fault %d latched (fault %d, recent %s)" % (fault, stats["fault"], stats["recent_faults"]))
    # Zero within detection + the 0.2 s ramp + 0.1 s.
    end = tf + detect_s + 0.3
    late = [(t, o["torque_Nm"]) for t, o in cmds if t > end and abs(o["torque_Nm"]) > ZERO]
    check(not late, "torque 0 on every frame from %.2f s (%d not: %s)" % (end, len(late), late[:3]))
    if case != "reply_loss":  # (there the motors leave motor mode at the ramp's end)
        n = sum(1 for t, o in cmds if t > end)
        check(n > 0, "%d zero-torque frames from %.2f s: the motors are told, not left" % (n, end))
    # Once detected, the torque only falls: each motor's |torque| never rises by more
    # than a quantum.
    for m in (1, 2):
        ramp = [abs(o["torque_Nm"]) for t, o in cmds if o["can_id"] == m and tf + detect_s <= t <= end]
        rises = [b - a for a, b in zip(ramp, ramp[1:]) if b - a > ZERO]
        # (can_down: nothing reaches the wire until it is up again; then only zeros.)
        check((bool(ramp) or case == "can_down") and not rises, "motor %d: the torque only falls after the fault (%d frames, rises %s)" % (m, len(ramp), rises[:3]))
if case == "assist":
    check(stats["fault"] == 0 and not stats["recent_faults"], "no fault (%d %s)" % (stats["fault"], stats["recent_faults"]))
    # Over a real tty nothing is corrupted, reordered or lost.
    for i, imu in enumerate(stats["imus"]):
        check(imu["rejected"] == 0 and imu["out_of_order"] == 0 and imu["mismatched"] == 0,
              "IMU %d: nothing rejected or discarded (%s)" % (i, imu))
        check(imu["samples"] > 0.8 * rate * (stats["duration_s"] - 1), "IMU %d: %d samples" % (i, imu["samples"]))
    check(stats["motors_exited"], "the motors left motor mode")
elif case == "imu_lost":
    after_fault(6, tf, 0.05)
    check(rig["imus"][0]["hung_up"], "the rig hung the left tty up")
elif case == "reply_loss":
    after_fault(41, tf, 0.3)
elif case == "can_down":
    after_fault(8, tf, 0.05)
sys.exit(1 if bad else 0)
PY
}

run_case assist "$W/walk.scenario" 8
run_case imu_lost "$W/imu_lost.scenario" 10
run_case reply_loss "$W/reply_loss.scenario" 10
run_case can_down "$W/walk.scenario" 11 "ip link set vcan0 down; sleep 1; ip link set vcan0 up"
echo "hardware_mode_test: $FAILS failure(s)"
[ "$FAILS" -eq 0 ]
