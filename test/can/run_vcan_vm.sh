#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs a statically linked test program against a real kernel's CAN stack: boots Debian's
# stock kernel (linux-image-amd64) under QEMU with an initramfs of busybox, the CAN modules
# and the test; /init creates vcan0 (classic MTU), vcan1 (CAN FD MTU) and vcan2 (down), runs
# the test and powers off (vcan's own default MTU is CAN FD's). Passes on the test's "vcan-test: PASS" line on the serial console.
# Exit 77 (ctest SKIP) only when QEMU or the kernel image is missing.
# Facts behind the choices: /work/shared/reference/vcan-vm.md (TCG unless KVM is real,
# vmlinux through PVH boots faster than the bzImage, vcan needs can-dev).
#   run_vcan_vm.sh TEST_BINARY WORK_DIR
set -euo pipefail

test_binary=$1
work=$2
skip() { echo "vcan-vm: SKIP: $*"; exit 77; }
fail() { echo "vcan-vm: FAIL: $*"; exit 1; }

qemu=$(command -v qemu-system-x86_64) || skip "qemu-system-x86_64 not found (Debian package qemu-system-x86)"
kernel=
for k in $(ls -1 /boot/vmlinuz-* 2>/dev/null | sort -V -r); do
  # The newest kernel with the vcan module (a kernel flavour may lack it).
  if [[ -r $k ]] && compgen -G "/lib/modules/${k#/boot/vmlinuz-}/kernel/drivers/net/can/vcan.ko*" >/dev/null; then
    kernel=$k
    break
  fi
done
[[ -n $kernel ]] || skip "no readable /boot/vmlinuz-* with the vcan module (Debian package linux-image-amd64)"
version=${kernel#/boot/vmlinuz-}
modules=/lib/modules/$version/kernel

busybox=$(command -v busybox) || fail "busybox not found (Debian package busybox-static)"
if ldd "$busybox" >/dev/null 2>&1; then fail "$busybox is dynamically linked (install busybox-static)"; fi
command -v cpio >/dev/null || fail "cpio not found (Debian package cpio)"
[[ -x $test_binary ]] || fail "test program $test_binary not built"

rm -rf "$work/root"
mkdir -p "$work/root/bin" "$work/root/dev" "$work/root/proc" "$work/root/sys" "$work/root/modules"
cp "$busybox" "$work/root/bin/busybox"
for applet in sh mount insmod ip poweroff; do ln -s busybox "$work/root/bin/$applet"; done
cp "$test_binary" "$work/root/bin/vcan_test"

# Load order matters: can-raw needs can, vcan needs can-dev.
for m in net/can/can net/can/can-raw drivers/net/can/dev/can-dev drivers/net/can/vcan; do
  out="$work/root/modules/$(basename "$m").ko"
  if [[ -f $modules/$m.ko ]]; then cp "$modules/$m.ko" "$out"
  elif [[ -f $modules/$m.ko.xz ]]; then xz -dc "$modules/$m.ko.xz" >"$out"
  elif [[ -f $modules/$m.ko.zst ]]; then zstd -qdc "$modules/$m.ko.zst" >"$out"
  else fail "module $m not found under $modules"; fi
done

cat >"$work/root/init" <<'EOF'
#!/bin/sh
mount -t devtmpfs devtmpfs /dev
exec 0</dev/console 1>/dev/console 2>&1
mount -t proc proc /proc
mount -t sysfs sysfs /sys
echo
read up idle </proc/uptime; echo "vcan-vm: guest up $up s at /init"
for m in can can-raw can-dev vcan; do insmod /modules/$m.ko || echo "vcan-vm: insmod $m failed"; done
ip link set up dev lo
ip link add dev vcan0 type vcan && ip link set dev vcan0 mtu 16 && ip link set up dev vcan0
ip link add dev vcan1 type vcan && ip link set dev vcan1 mtu 72 && ip link set up dev vcan1
ip link add dev vcan2 type vcan
/bin/vcan_test
status=$?
read up idle </proc/uptime; echo "vcan-vm: test exit status $status, guest up $up s"
poweroff -f
EOF
chmod +x "$work/root/init"
(cd "$work/root" && find . | cpio -o -H newc --quiet | gzip -1) >"$work/initramfs.gz"

# The uncompressed kernel (the xz stream inside the bzImage) boots through PVH, faster
# than the bzImage under TCG; fall back to the bzImage if it cannot be extracted.
boot=$kernel
vmlinux="$work/vmlinux-$version"
if [[ ! -s $vmlinux ]]; then
  python3 - "$kernel" "$vmlinux" <<'EOF' || rm -f "$vmlinux"
import lzma, sys
data = open(sys.argv[1], "rb").read()
start = data.find(b"\xfd7zXZ\x00")
if start < 0:
    sys.exit(1)
elf = lzma.LZMADecompressor().decompress(data[start:])
if elf[:4] != b"\x7fELF":
    sys.exit(1)
open(sys.argv[2], "wb").write(elf)
EOF
fi
[[ -s $vmlinux ]] && boot=$vmlinux

accel=tcg
if [[ -r /dev/kvm && -w /dev/kvm ]] && grep -qwE 'vmx|svm' /proc/cpuinfo; then accel=kvm; fi

start=$(date +%s.%N)
status=0
timeout 120 "$qemu" -accel "$accel" -m 256 -smp 1 -nographic -no-reboot -nic none \
  -kernel "$boot" -initrd "$work/initramfs.gz" -append 'console=ttyS0 quiet panic=-1' \
  </dev/null >"$work/console.raw" 2>&1 || status=$?
end=$(date +%s.%N)
tr -d '\r' <"$work/console.raw" >"$work/console.log"

grep -E '^(vcan-test|vcan-vm):' "$work/console.log" || true
echo "vcan-vm: kernel $version ($(basename "$boot")), accel $accel, boot + test $(python3 -c "print(f'{$end - $start:.1f}')") s"
if (( status == 124 )); then fail "QEMU timed out (console: $work/console.log)"; fi
if grep -qx 'vcan-test: PASS' "$work/console.log"; then exit 0; fi
tail -n 30 "$work/console.log"
fail "no PASS marker (console: $work/console.log)"
