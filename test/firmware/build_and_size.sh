#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# firmware_arm_size: cross-compile fdp_float.cpp for a Cortex-M4F (single-precision FPU),
# link a bare-metal image with newlib-nano and print arm-none-eabi-size. Two images: as
# is, and with -DPARAKIN_NO_ASSERT (no precondition checks, so no fprintf).
# usage: build_and_size.sh <source.cpp> <parakin include dir> <eigen include dir> <out dir> [max text bytes]
# Exit 77 (ctest: skipped) when the toolchain is not installed; 1 when the first image's
# .text is above the budget.
set -euo pipefail

src=$1 inc=$2 eigen=$3 out=$4 max_text=${5:-0}
cxx=${ARM_NONE_EABI_GXX:-arm-none-eabi-g++}
size=${ARM_NONE_EABI_SIZE:-arm-none-eabi-size}

if ! command -v "$cxx" >/dev/null 2>&1 || ! command -v "$size" >/dev/null 2>&1; then
  echo "firmware_arm_size: skipped: $cxx / $size not found" \
       "(Debian: apt-get install gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib)"
  exit 77
fi
cpu=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
if [[ "$("$cxx" "${cpu[@]}" -print-file-name=libstdc++_nano.a)" != /* &&
      "$("$cxx" "${cpu[@]}" -print-file-name=libstdc++.a)" != /* ]]; then
  echo "firmware_arm_size: skipped: no libstdc++ for $cxx" \
       "(Debian: apt-get install libstdc++-arm-none-eabi-newlib)"
  exit 77
fi
if [[ ! -f "$eigen/Eigen/Core" ]]; then
  echo "firmware_arm_size: Eigen not found in $eigen" >&2
  exit 1
fi
mkdir -p "$out"

cxxflags=(-std=c++17 -Os -fno-exceptions -fno-rtti -ffunction-sections -fdata-sections
          -DEIGEN_NO_DEBUG -DNDEBUG -Wall -Wextra -Wdouble-promotion -I"$inc" -isystem "$eigen")
ldflags=(--specs=nano.specs --specs=nosys.specs -Wl,--gc-sections)

# build <name> [extra compile flags...]; sets text, data, bss.
build() {
  local name=$1
  shift
  local obj="$out/$name.o" elf="$out/$name.elf"
  echo "+ $cxx ${cpu[*]} ${cxxflags[*]} $* -c $src -o $obj"
  "$cxx" "${cpu[@]}" "${cxxflags[@]}" "$@" -c "$src" -o "$obj" 2> >(tee "$out/$name.log" >&2)
  echo "+ $cxx ${cpu[*]} ${ldflags[*]} $obj -o $elf"
  # newlib's nosys stubs warn that _close, _write etc. always fail: expected here.
  "$cxx" "${cpu[@]}" "${ldflags[@]}" -Wl,-Map="$out/$name.map" "$obj" -o "$elf" 2>"$out/$name.link.log" ||
    { cat "$out/$name.link.log" >&2; return 1; }
  "$size" "$elf"
  read -r text data bss _ < <("$size" "$elf" | tail -n 1)
  # The M4F's FPU is single precision: double arithmetic is emulated in software.
  local promotions soft_double
  promotions=$(grep -c 'Wdouble-promotion' "$out/$name.log" || true)
  soft_double=$(grep -cE '^ +0x[0-9a-f]+ +__aeabi_d(add|sub|mul|div|cmp[a-z]*|2f|2iz|2uiz)$' \
                "$out/$name.map" || true)
  echo "firmware_arm_size: $name: .text=$text .data=$data .bss=$bss bytes;" \
       "$promotions float->double promotion warning(s), $soft_double soft-float double routine(s) linked"
}

build fdp_float
main_text=$text
build fdp_float_no_assert -DPARAKIN_NO_ASSERT

if (( max_text > 0 && main_text > max_text )); then
  echo "firmware_arm_size: .text $main_text exceeds the budget of $max_text bytes" >&2
  exit 1
fi
if (( max_text > 0 )); then
  echo "firmware_arm_size: ok (budget $max_text bytes of .text)"
else
  echo "firmware_arm_size: ok (no budget)"
fi
