#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# firmware_qemu: build the bare-metal image (emulated_run.cpp, the estimation cycle in float)
# for QEMU's mps2-an386 Cortex-M4F, run it headless on the host's counts sequence with
# -icount shift=0, and let firmware_host compare every cycle with the double reference.
# Also compiles the example MCU main. Prints .text/.data/.bss.
# usage: run_on_qemu.sh <firmware_host> <parakin include dir> <eigen include dir> <examples/firmware dir>
#                       <out dir> <max text bytes>
# Exit 77 (ctest: skipped) when the toolchain or qemu-system-arm is missing.
set -euo pipefail

host=$1 inc=$2 eigen=$3 example=$4 out=$5 max_text=$6
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
cxx=${ARM_NONE_EABI_GXX:-arm-none-eabi-g++}
size=${ARM_NONE_EABI_SIZE:-arm-none-eabi-size}
addr2line=${ARM_NONE_EABI_ADDR2LINE:-arm-none-eabi-addr2line}
qemu=${QEMU_SYSTEM_ARM:-qemu-system-arm}

for tool in "$cxx" "$size" "$qemu"; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "firmware_qemu: skipped: $tool not found" \
         "(Debian: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm)"
    exit 77
  fi
done
cpu=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
if [[ "$("$cxx" "${cpu[@]}" -print-file-name=librdimon.a)" != /* ]]; then
  echo "firmware_qemu: skipped: no librdimon.a for $cxx (Debian: apt-get install libnewlib-arm-none-eabi)"
  exit 77
fi
mkdir -p "$out"

# -flto: link-time inlining across the monitor's layers (fewer instructions per cycle, a
# smaller .text and stack than without). -Os with a little inlining of Eigen's small
# expression functions: half the instructions of plain -Os within the .text budget (README.md).
opt=(-Os --param=max-inline-insns-size=20 --param=early-inlining-insns=6 -flto)
cxxflags=("${opt[@]}" -g -std=c++17 -fno-exceptions -fno-rtti -fno-threadsafe-statics -ffunction-sections -fdata-sections
          -DEIGEN_NO_DEBUG -DNDEBUG -Wall -Wextra -Wdouble-promotion -Wno-psabi
          -I"$inc" -I"$example" -I"$here" -isystem "$eigen")
wraps=()
while read -r name; do wraps+=("-Wl,--wrap=$name"); done < <(sed -n 's/^ *counted \([a-z_0-9]*\),.*/\1/p' "$here/soft_double.S")
ldflags=("${opt[@]}" -g -flto-partition=none -T "$here/mps2_an386.ld" --specs=nano.specs --specs=rdimon.specs -nostartfiles -Wl,--gc-sections
         "${wraps[@]}" -Wl,--start-group -lc -lrdimon -lm -Wl,--end-group)

objs=()
for src in startup.cpp emulated_run.cpp known_loop.S soft_double.S; do
  obj="$out/${src%.*}.o"
  "$cxx" "${cpu[@]}" "${cxxflags[@]}" -c "$here/$src" -o "$obj"
  objs+=("$obj")
done
"$cxx" "${cpu[@]}" "${objs[@]}" "${ldflags[@]}" -Wl,-Map="$out/emulated_run.map" -o "$out/emulated_run.elf"
# The example MCU main compiles (not run: its ADC is a board's).
"$cxx" "${cpu[@]}" "${cxxflags[@]}" -c "$example/main.cpp" -o "$out/example_main.o"

"$size" "$out/emulated_run.elf"
read -r text data bss _ < <("$size" "$out/emulated_run.elf" | tail -n 1)
echo "firmware_qemu: image .text=$text .data=$data .bss=$bss bytes (budget $max_text bytes of .text)"

"$host" sequence "$out/counts.bin"
( cd "$out" && timeout 600 "$qemu" -M mps2-an386 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel emulated_run.elf ) >"$out/target.log"
status=0
"$host" compare "$out/counts.bin" "$out/target.log" || status=$?

# Where the software double routines were called from (return addresses the image counted).
if grep -q '^S ' "$out/target.log" && command -v "$addr2line" >/dev/null 2>&1; then
  echo "firmware_qemu: software double routines called from (calls over the run, function, source line):"
  sort -k3,3nr <(grep '^S ' "$out/target.log") | head -n 40 | while read -r _ addr calls; do
    at=$(printf '%x' $(( 0x$addr - 5 )))  # the call before the (Thumb) return address
    where=$("$addr2line" -f -C -i -e "$out/emulated_run.elf" "$at" | paste -sd' ' | cut -c1-240)
    echo "  $calls  $where"
  done
fi
(( status == 0 )) || exit "$status"

if (( text > max_text )); then
  echo "firmware_qemu: .text $text exceeds the budget of $max_text bytes" >&2
  exit 1
fi
