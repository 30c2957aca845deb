# SPDX-License-Identifier: BSD-3-Clause
# Shared by the VM test runners of test/can (sourced): Debian's stock kernel under QEMU with an
# initramfs of busybox and kernel modules. Facts behind the choices:
# /work/shared/reference/vcan-vm.md (TCG unless KVM is real, vmlinux through PVH boots faster
# than the bzImage, vcan needs can-dev). The caller defines skip() and fail().

# Sets kernel, version, modules: the newest kernel with the vcan module.
vm_find_kernel() {
  kernel=
  for k in $(ls -1 /boot/vmlinuz-* 2>/dev/null | sort -V -r); do
    if [[ -r $k ]] && compgen -G "/lib/modules/${k#/boot/vmlinuz-}/kernel/drivers/net/can/vcan.ko*" >/dev/null; then
      kernel=$k
      break
    fi
  done
  [[ -n $kernel ]] || skip "no readable /boot/vmlinuz-* with the vcan module (Debian package linux-image-amd64)"
  version=${kernel#/boot/vmlinuz-}
  modules=/lib/modules/$version/kernel
}

# vm_make_root ROOT APPLET...: busybox and its applets under ROOT/bin.
vm_make_root() {
  local root=$1
  shift
  busybox=$(command -v busybox) || fail "busybox not found (Debian package busybox-static)"
  if ldd "$busybox" >/dev/null 2>&1; then fail "$busybox is dynamically linked (install busybox-static)"; fi
  command -v cpio >/dev/null || fail "cpio not found (Debian package cpio)"
  rm -rf "$root"
  mkdir -p "$root/bin" "$root/dev" "$root/proc" "$root/sys" "$root/modules"
  cp "$busybox" "$root/bin/busybox"
  for applet in "$@"; do ln -s busybox "$root/bin/$applet"; done
}

# vm_copy_modules ROOT MODULE...: MODULE paths under kernel/ without .ko, in load order.
vm_copy_modules() {
  local root=$1 m out
  shift
  for m in "$@"; do
    out="$root/modules/$(basename "$m").ko"
    if [[ -f $modules/$m.ko ]]; then cp "$modules/$m.ko" "$out"
    elif [[ -f $modules/$m.ko.xz ]]; then xz -dc "$modules/$m.ko.xz" >"$out"
    elif [[ -f $modules/$m.ko.zst ]]; then zstd -qdc "$modules/$m.ko.zst" >"$out"
    else fail "module $m not found under $modules"; fi
  done
}

# vm_boot WORK MEMORY_MB TIMEOUT_S [QEMU_ARG...]: packs WORK/root, boots it and writes
# WORK/console.log; sets status (QEMU's exit status, 124 on timeout), boot (the image
# booted), accel and elapsed (s).
vm_boot() {
  local work=$1 memory=$2 limit=$3
  shift 3
  (cd "$work/root" && find . | cpio -o -H newc --quiet | gzip -1) >"$work/initramfs.gz"
  # The uncompressed kernel (the xz stream inside the bzImage) boots through PVH, faster
  # than the bzImage under TCG; fall back to the bzImage if it cannot be extracted.
  boot=$kernel
  local vmlinux="$work/vmlinux-$version"
  if [[ ! -s $vmlinux ]]; then
    python3 - "$kernel" "$vmlinux" <<'PY' || rm -f "$vmlinux"
import lzma, sys
data = open(sys.argv[1], "rb").read()
start = data.find(b"\xfd7zXZ\x00")
if start < 0:
    sys.exit(1)
elf = lzma.LZMADecompressor().decompress(data[start:])
if elf[:4] != b"\x7fELF":
    sys.exit(1)
open(sys.argv[2], "wb").write(elf)
PY
  fi
  [[ -s $vmlinux ]] && boot=$vmlinux
  accel=tcg
  if [[ -r /dev/kvm && -w /dev/kvm ]] && grep -qwE 'vmx|svm' /proc/cpuinfo; then accel=kvm; fi
  local start end
  start=$(date +%s.%N)
  status=0
  timeout "$limit" "$qemu" -accel "$accel" -m "$memory" -smp 1 -nographic -no-reboot -nic none \
    -kernel "$boot" -initrd "$work/initramfs.gz" -append 'console=ttyS0 quiet panic=-1' "$@" \
    </dev/null >"$work/console.raw" 2>&1 || status=$?
  end=$(date +%s.%N)
  tr -d '\r' <"$work/console.raw" >"$work/console.log"
  elapsed=$(python3 -c "print(f'{$end - $start:.1f}')")
}
