#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs the CANopen tests (canopen_vm_test.py: hcd against simulated CiA 401 nodes of the
# Python `canopen` package, and the native layout against can-utils' cansend) in a QEMU VM
# whose guest mounts the host's root read-only over 9p and chroots into it, so it runs the
# host's hcd, Python and can-utils on a real kernel's vcan. Passes on the harness's
# "canopen-test: PASS" line on the serial console. Exit 77 (ctest SKIP) when QEMU, the kernel
# image, the .venv Python with `canopen` (scripts/setup.sh) or can-utils is missing.
# The VM's parts: vm_lib.sh; the 9p mode: /work/shared/reference/vcan-vm.md.
#   run_canopen_vm.sh HCD_BINARY VENV_PYTHON WORK_DIR [TEST_NAME...]
set -euo pipefail

hcd=$(realpath "$1")
python=$2
work=$3
shift 3
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
skip() { echo "canopen-vm: SKIP: $*"; exit 77; }
fail() { echo "canopen-vm: FAIL: $*"; exit 1; }

qemu=$(command -v qemu-system-x86_64) || skip "qemu-system-x86_64 not found (Debian package qemu-system-x86)"
[[ -x $python ]] || skip "no $python (scripts/setup.sh makes the virtual environment)"
"$python" -c "import canopen" 2>/dev/null || skip "the Python package canopen is not in $python (scripts/setup.sh)"
command -v cansend >/dev/null || skip "cansend not found (Debian package can-utils)"
source "$here/vm_lib.sh"
vm_find_kernel
[[ -x $hcd ]] || fail "hcd $hcd not built"
mkdir -p "$work"
vm_make_root "$work/root" sh mount insmod ip poweroff chroot
mkdir -p "$work/root/host"
vm_copy_modules "$work/root" net/can/can net/can/can-raw net/can/can-bcm drivers/net/can/dev/can-dev \
  drivers/net/can/vcan drivers/virtio/virtio_ring drivers/virtio/virtio drivers/virtio/virtio_pci_legacy_dev \
  drivers/virtio/virtio_pci_modern_dev drivers/virtio/virtio_pci net/9p/9pnet net/9p/9pnet_virtio fs/netfs/netfs \
  fs/fscache/fscache fs/9p/9p

cat >"$work/root/init" <<EOF
#!/bin/sh
mount -t devtmpfs devtmpfs /dev
exec 0</dev/console 1>/dev/console 2>&1
mount -t proc proc /proc
mount -t sysfs sysfs /sys
echo
read up idle </proc/uptime; echo "canopen-vm: guest up \$up s at /init"
for m in can can-raw can-bcm can-dev vcan virtio_ring virtio virtio_pci_legacy_dev virtio_pci_modern_dev virtio_pci \\
         9pnet 9pnet_virtio netfs fscache 9p; do
  insmod /modules/\$m.ko || echo "canopen-vm: insmod \$m failed"
done
ip link set up dev lo
ip link add dev vcan0 type vcan && ip link set dev vcan0 mtu 16 && ip link set up dev vcan0
mount -t 9p -o trans=virtio,version=9p2000.L,ro hostroot /host || echo "canopen-vm: 9p mount failed"
mount -t proc proc /host/proc
mount -t sysfs sysfs /host/sys
mount -t devtmpfs devtmpfs /host/dev
mount -t tmpfs tmpfs /host/tmp
chroot /host /usr/bin/env HOME=/tmp PYTHONDONTWRITEBYTECODE=1 "$python" "$here/canopen_vm_test.py" \\
  --hcd "$hcd" --eds "$here/cia401_module.eds" --interface vcan0 $*
status=\$?
read up idle </proc/uptime; echo "canopen-vm: test exit status \$status, guest up \$up s"
poweroff -f
EOF
chmod +x "$work/root/init"
vm_boot "$work" 768 840 -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap

grep -E '^(canopen-test|canopen-vm):' "$work/console.log" || true
echo "canopen-vm: kernel $version ($(basename "$boot")), accel $accel, boot + test $elapsed s"
if (( status == 124 )); then fail "QEMU timed out (console: $work/console.log)"; fi
if grep -qx 'canopen-test: PASS' "$work/console.log"; then exit 0; fi
tail -n 40 "$work/console.log"
fail "no PASS marker (console: $work/console.log)"
