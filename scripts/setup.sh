#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Set up a Debian 12 machine for parakin: installs the Debian packages that are missing
# (apt-get, as root or through sudo), makes the Python virtual environment `.venv` for the
# packages Debian lacks (scripts/python-requirements.txt: Python packaging and test-only
# packages), then configures with the `default` CMake preset (Release, Ninja, build/),
# which finds .venv. Building is left to the caller: scripts/demo.sh builds what the
# demo runs, scripts/test.sh everything.
#   scripts/setup.sh            # packages + configure
#   PARAKIN_PRESET=debug scripts/setup.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

preset=${PARAKIN_PRESET:-default}
packages=(
  cmake ninja-build g++ python3 python3-matplotlib python3-venv
  python3-dev python3-numpy python3-pytest pybind11-dev   # the Python package (python/, test/python)
  libeigen3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  libceres-dev
  gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib libnewlib-arm-none-eabi
  qemu-system-arm                                         # firmware on an emulated Cortex-M4F (test/firmware)
  qemu-system-x86 linux-image-amd64 busybox-static cpio   # socketcan test in a VM (test/can)
  can-utils                                               # cansend in the canopen VM test (test/can)
  clang libclang-rt-14-dev                                # libFuzzer (test/fuzz)
  cyclonedds-dev cyclonedds-tools                         # hcd's ROS 2 topics over DDS (apps/hcd/ros2)
  doxygen                                                 # the API reference (target docs, ctest api_reference)
  chromium                                                # renders the calibration report (test/cli/test_report_render.py)
)

missing=()
for p in "${packages[@]}"; do
  if [[ "$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null)" != installed ]]; then
    missing+=("$p")
  fi
done

if (( ${#missing[@]} )); then
  echo "setup: installing ${missing[*]}"
  if (( EUID == 0 )); then
    sudo=()
  elif command -v sudo >/dev/null 2>&1; then
    sudo=(sudo)
  else
    echo "setup: missing packages (${missing[*]}) and not root, no sudo" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update
  "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
else
  echo "setup: all Debian packages present"
fi

# Packages from PyPI (see the requirements file for why each): a failure leaves .venv
# incomplete and the tests that need it skip, saying so.
# Debian's interpreter, the one the python3-* packages above belong to (another python3
# earlier on PATH, pyenv's say, has none of them): for .venv, the module and the tests.
python=/usr/bin/python3
if [[ ! -x .venv/bin/python ]] || ! .venv/bin/python -c 'import numpy' 2>/dev/null; then
  rm -rf .venv
  "$python" -m venv --system-site-packages .venv
fi
if ! .venv/bin/python -m pip install --quiet --disable-pip-version-check -r scripts/python-requirements.txt; then
  echo "setup: pip could not install scripts/python-requirements.txt into .venv; the tests that need it will skip" >&2
fi

cmake --preset "$preset" -DPython_EXECUTABLE="$python" -DPython3_EXECUTABLE="$python"
