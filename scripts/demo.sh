#!/usr/bin/env bash
# Set up and build, then solve the forward displacement of the example manipulator
# (thesis 2.4) at the test vector of Tables 2.6/2.7 with 3-2-1 sensing (joint 3 of
# branch 2 and joints 1, 2 of branch 3 unsensed): `parakin fdp` reads one JSON line per
# sample on stdin and prints the assembly modes.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bash scripts/setup.sh

bin=build/apps/parakin
if [[ ! -x "$bin" ]]; then
  bin=$(find build -type f -name parakin -perm -u+x -print -quit 2>/dev/null || true)
fi
if [[ -z "$bin" || ! -x "$bin" ]]; then
  echo "demo: the parakin tool was not built (apps/)" >&2
  exit 1
fi

sample='{"joints": [[1.473550925,-2.203317106,1.813900369],[1.365411446,-2.159415481,1.601548489],[1.512361271,-2.431260684,1.638358332]], "sensed": [[1,1,1],[1,1,0],[0,0,1]]}'
echo "\$ $bin fdp --model example <<< '$sample'"
status=0
answer=$("$bin" fdp --model example <<<"$sample") || status=$?
echo "$answer"

# The same answer as a table: one row per assembly mode (compare thesis Table 2.7).
python3 - "$answer" <<'PY' || true
import json, sys
a = json.loads(sys.argv[1])
if "error" in a:
    sys.exit(0)
print(f"\ncase {a['case']}, status {a['status']}: {len(a['solutions'])} assembly mode(s)")
print(f"{'phi_z':>8} {'theta_y':>8} {'psi_x':>8} {'x':>8} {'y':>8} {'z':>8}")
for s in a["solutions"]:
    print(" ".join(f"{v:8.3f}" for v in s["rpy"] + s["position"]))
PY
exit "$status"
