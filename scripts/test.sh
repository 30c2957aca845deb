#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Set up, build and run every test (ctest, `default` preset unless PARAKIN_PRESET is set).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bash scripts/setup.sh
cmake --build --preset "${PARAKIN_PRESET:-default}"
ctest --preset "${PARAKIN_PRESET:-default}"
