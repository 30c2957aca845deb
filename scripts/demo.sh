#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The main job: set up, build only what the demo runs (hcd; hcview is Python), then run the
# hand-controller daemon `hcd` on the simulated RSI device (1 kHz, a smooth random trajectory,
# 0.7-count noise) streaming poses over UDP to 127.0.0.1:45454, with `hcview` attached showing
# the live pose, buttons, status and loss/jitter figures. Both stop after DEMO_SECONDS (default
# 10); the grip switch is held from 2 s to 6 s and the trigger pressed at 7 s.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bash scripts/setup.sh
cmake --build --preset "${PARAKIN_PRESET:-default}" --target hcd

seconds=${DEMO_SECONDS:-10}
hcd=build/apps/hcd/hcd
if [[ ! -x "$hcd" ]]; then
  echo "demo: hcd was not built (apps/hcd)" >&2
  exit 1
fi

echo "\$ $hcd --backend sim --duration $seconds --sim-button 4:2:4 --sim-button 0:7:1 &"
"$hcd" --backend sim --duration "$seconds" --sim-button 4:2:4 --sim-button 0:7:1 &
daemon=$!
trap 'kill "$daemon" 2>/dev/null || true' EXIT
echo "\$ apps/hcview/hcview --duration $seconds"
status=0
apps/hcview/hcview --listen 127.0.0.1:45454 --duration "$seconds" || status=$?
wait "$daemon" || status=$?
trap - EXIT
exit "$status"
