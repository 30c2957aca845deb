#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Compile time and peak memory of parakin's headers and test translation units, each
# compiled right after `#include <Eigen/Dense>`. Times are CPU seconds (user + system) of the
# compiler, and the ratio to Eigen/Dense measured side by side: both depend far less on other
# load than wall time does; the peak RSS does not depend on it.
#   scripts/measure_build.sh                  # probes and every test TU (build/compile_commands.json)
#   scripts/measure_build.sh probes [REGEX]   # the header probes (whose name matches REGEX)
#   scripts/measure_build.sh tests [REGEX]    # the test TUs (whose source path matches REGEX)
# Output: one line per TU: name, CPU seconds, peak RSS (MB), the CPU seconds of Eigen/Dense
# compiled just before it, and the ratio of the two.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

what=${1:-all}
filter=${2:-.}
build=${PARAKIN_BUILD_DIR:-build}
cxx=${CXX:-g++}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# measure NAME COMMAND...: prints "cpu_seconds rss_kb" of one compile (its output discarded).
measure() {
  local name=$1
  shift
  if ! /usr/bin/time -f '%U %S %M' -o "$work/time" "$@" >"$work/log" 2>&1; then
    echo "measure_build: $name does not compile:" >&2
    head -20 "$work/log" >&2
    exit 1
  fi
  awk '{ print $1 + $2, $3 }' "$work/time"
}

cat >"$work/eigen.cpp" <<'EOF'
#include <Eigen/Dense>
EOF
eigen=("$cxx" -std=c++17 -O2 -isystem /usr/include/eigen3 -c "$work/eigen.cpp" -o "$work/eigen.o")

# row NAME COMMAND...: Eigen/Dense, then NAME.
row() {
  local name=$1
  shift
  local e t
  e=$(measure "Eigen/Dense" "${eigen[@]}")
  t=$(measure "$name" "$@")
  awk -v n="$name" -v e="$e" -v t="$t" 'BEGIN {
    split(e, a, " "); split(t, b, " ");
    printf "%-28s %7.1f s %6.0f MB   Eigen/Dense %5.1f s   x%.1f\n", n, b[1], b[2] / 1024, a[1], b[1] / a[1] }'
}

printf '%-28s %9s %9s   %s\n' "TU" "CPU time" "peak RSS" "side by side"
echo "$(nproc)-core $(. /etc/os-release && echo "$PRETTY_NAME"), $("$cxx" --version | head -1), $(date -u +%F)"

if [[ $what == all || $what == probes ]]; then
  probe() {  # probe NAME CODE: a TU of the given code against include/
    [[ $1 =~ $filter ]] || return 0
    printf '%s\n' "$2" >"$work/$1.cpp"
    row "$1" "$cxx" -std=c++17 -O2 -Iinclude -isystem /usr/include/eigen3 -c "$work/$1.cpp" -o "$work/$1.o"
  }
  probe eigen_dense '#include <Eigen/Dense>'
  probe umbrella '#include "parakin/parakin.hpp"'
  probe survey.hpp '#include "parakin/screw/survey.hpp"'
  probe cases.hpp '#include "parakin/screw/cases.hpp"'
  probe fdp_user '#include "parakin/kinematics/fdp.hpp"
#include "parakin/model/builtin.hpp"
double first_x(const parakin::Joints<double>& q) {
  static const parakin::Model<double> model = parakin::example_model();
  static const parakin::Data<double> data(model);
  parakin::FdpResult<double> result;
  parakin::fdp(model, data, q, parakin::all_sensed(), result);
  return result.solutions.empty() ? 0.0 : result.solutions[0].pose.p.x();
}'
fi

if [[ $what == all || $what == tests ]]; then
  if [[ ! -f $build/compile_commands.json ]]; then
    echo "measure_build: $build/compile_commands.json missing (configure with cmake --preset default)" >&2
    exit 1
  fi
  # Each test TU with its own command line, the object written to the scratch folder.
  python3 - "$build/compile_commands.json" "$filter" "$work" >"$work/tests" <<'EOF'
import json, re, shlex, sys
commands, pattern, work = sys.argv[1], re.compile(sys.argv[2]), sys.argv[3]
for e in json.load(open(commands)):
    f = e["file"]
    if "/test/" not in f or "/self_contained/" in f or not pattern.search(f):
        continue
    args = shlex.split(e["command"])
    if args[0].endswith("ccache"):
        args = args[1:]
    args[args.index("-o") + 1] = work + "/test.o"
    name = f.split("/test/", 1)[1]
    print(name, e["directory"], shlex.join(args), sep="\t")
EOF
  while IFS=$'\t' read -r name dir command; do
    eval "args=($command)"
    (cd "$dir" && row "$name" "${args[@]}")
  done <"$work/tests"
fi
