#!/bin/sh
# Runs a SocketCAN test binary inside a Debian kernel under qemu (STACK.md, SocketCAN):
# this machine's kernel has no AF_CAN, so a guest with can, can-raw, can-dev and vcan
# mounts the host's root read-only over 9p, creates vcan0/vcan1 and runs the binary
# chrooted there. The guest's exit status comes back on the console.
#
#   qemu_can_test.sh TEST_BINARY [gtest args...]
# Exit: the binary's status; 77 = SKIPPED (the reason is printed), never a pass.
set -u
BIN="$1"; shift
SKIP=77
skip() { echo "SKIPPED: $*"; exit $SKIP; }

QEMU=$(command -v qemu-system-x86_64) || skip "qemu-system-x86_64 not installed (./exotune setup installs qemu-system-x86)"
CACHE=""
for c in "${EXOTUNE_QEMU_CACHE:-}" /var/cache/exotune/qemu-can "${EXOTUNE_SOURCE_DIR:-/nonexistent}/build/qemu-can"; do
  if [ -n "$c" ] && [ -f "$c/ready" ]; then CACHE="$c"; break; fi
done
[ -n "$CACHE" ] || skip "no guest kernel cached (./exotune setup runs .ci/setup-extra, which fetches linux-image and busybox-static with apt-get download)"
[ -x "$BIN" ] || { echo "FAILED: test binary $BIN missing"; exit 1; }

WORK=$(mktemp -d) || exit 1
trap 'rm -rf "$WORK"' EXIT
mkdir -p "$WORK/root/bin" "$WORK/root/mod" "$WORK/root/host" "$WORK/root/proc" \
  "$WORK/root/sys" "$WORK/root/dev"
cp "$CACHE/busybox" "$WORK/root/bin/busybox"
cp "$CACHE"/mod/*.ko "$WORK/root/mod/"
ARGS=""
for a in "$@"; do ARGS="$ARGS '$a'"; done
cat > "$WORK/root/init" <<INIT
#!/bin/busybox sh
/bin/busybox mount -t proc proc /proc
/bin/busybox mount -t sysfs sys /sys
/bin/busybox mount -t devtmpfs dev /dev
echo "exotune-guest: booted"
for m in \$(/bin/busybox cat /mod/order); do
  /bin/busybox insmod /mod/\$m.ko || echo "exotune-guest: insmod \$m failed"
done
/bin/busybox mount -t 9p -o trans=virtio,version=9p2000.L,ro host0 /host || echo "exotune-guest: 9p mount failed"
/bin/busybox mount -t proc proc /host/proc 2>/dev/null
/bin/busybox mount -t sysfs sys /host/sys 2>/dev/null
/bin/busybox mount -t devtmpfs dev /host/dev 2>/dev/null
# Pseudo-terminals (the hardware-mode test's IMUs): devpts beside devtmpfs's /dev/ptmx.
/bin/busybox mkdir -p /host/dev/pts
/bin/busybox mount -t devpts -o ptmxmode=0666 devpts /host/dev/pts 2>/dev/null
# Scratch space on /run, not /tmp: a tmpfs over /tmp would hide a build tree that
# lives there (a CI clone under /tmp, say).
/bin/busybox mount -t tmpfs run /host/run 2>/dev/null
for i in vcan0 vcan1; do
  /bin/busybox chroot /host /usr/sbin/ip link add dev \$i type vcan && /bin/busybox chroot /host /usr/sbin/ip link set \$i up
done
/bin/busybox chroot /host /bin/sh -c "cd /run && TMPDIR=/run '$BIN' $ARGS"
echo "exotune-guest: rc=\$?"
/bin/busybox poweroff -f
INIT
chmod +x "$WORK/root/init"
cp "$CACHE/mod/order" "$WORK/root/mod/order"
(cd "$WORK/root" && find . | "$CACHE/busybox" cpio -o -H newc > "$WORK/initrd.cpio" 2>/dev/null) ||
  skip "could not build the initramfs"

timeout "${EXOTUNE_QEMU_TIMEOUT:-150}" "$QEMU" -m 512 -smp "${EXOTUNE_QEMU_SMP:-1}" -nographic -no-reboot -nic none \
  -kernel "$CACHE/vmlinuz" -initrd "$WORK/initrd.cpio" \
  -append "console=ttyS0 panic=-1 quiet loglevel=3" \
  -virtfs local,path=/,mount_tag=host0,security_model=none,readonly=on,multidevs=remap \
  > "$WORK/console.log" 2> "$WORK/qemu.err"
QRC=$?
tr -d '\r' < "$WORK/console.log"
if ! grep -q "exotune-guest: booted" "$WORK/console.log"; then
  cat "$WORK/qemu.err"
  skip "qemu could not boot the guest (qemu status $QRC)"
fi
RC=$(tr -d '\r' < "$WORK/console.log" | sed -n 's/^exotune-guest: rc=\([0-9]*\)$/\1/p' | tail -1)
if [ -z "$RC" ]; then
  echo "FAILED: the guest booted but the test did not finish (qemu status $QRC)"
  exit 1
fi
exit "$RC"
