#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs a statically linked test program against a real kernel's CAN stack: boots Debian's
# stock kernel (linux-image-amd64) under QEMU with an initramfs of busybox, the CAN modules
# and the test; /init creates vcan0 (classic MTU), vcan1 (CAN FD MTU) and vcan2 (down), runs
# the test and powers off (vcan's own default MTU is CAN FD's). Passes on the test's "vcan-test: PASS" line on the serial console.
# Exit 77 (ctest SKIP) only when QEMU or the kernel image is missing.
# The VM's parts: vm_lib.sh.
#   run_vcan_vm.sh TEST_BINARY WORK_DIR
set -euo pipefail

test_binary=$1
work=$2
skip() { echo "vcan-vm: SKIP: $*"; exit 77; }
fail() { echo "vcan-vm: FAIL: $*"; exit 1; }

qemu=$(command -v qemu-system-x86_64) || skip "qemu-system-x86_64 not found (Debian package qemu-system-x86)"
source "$(dirname "${BASH_SOURCE[0]}")/vm_lib.sh"
vm_find_kernel
[[ -x $test_binary ]] || fail "test program $test_binary not built"
vm_make_root "$work/root" sh mount insmod ip poweroff
cp "$test_binary" "$work/root/bin/vcan_test"
# Load order matters: can-raw needs can, vcan needs can-dev.
vm_copy_modules "$work/root" net/can/can net/can/can-raw drivers/net/can/dev/can-dev drivers/net/can/vcan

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
vm_boot "$work" 256 120

grep -E '^(vcan-test|vcan-vm):' "$work/console.log" || true
echo "vcan-vm: kernel $version ($(basename "$boot")), accel $accel, boot + test $elapsed s"
if (( status == 124 )); then fail "QEMU timed out (console: $work/console.log)"; fi
if grep -qx 'vcan-test: PASS' "$work/console.log"; then exit 0; fi
tail -n 30 "$work/console.log"
fail "no PASS marker (console: $work/console.log)"
