#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The Python module's cost over the C++ library, in one run: one fdp call (3-2-1, the
thesis's test vector) from Python against the same call in C++, and fdp_batch over N
samples against the C++ loop over the same samples (bench_python_fdp), CPU time, the two in turn. Seeded samples: random
poses within +-0.3 rad and +-0.5 in of the test pose, joints from the inverse displacement.

usage: bench_python.py BUILD_DIR [--samples N] [--repeats R]
  (PYTHONPATH is set from BUILD_DIR/python; BUILD_DIR/test/bench/bench_python_fdp must be built)
Targets: at most 2 us of overhead per call, at least 0.8x the C++ loop's throughput.
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import timeit


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("build_dir")
    ap.add_argument("--samples", type=int, default=100000)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(a.build_dir, "python"))
    import numpy as np

    import parakin

    cpp = os.path.join(a.build_dir, "test", "bench", "bench_python_fdp")
    if not os.access(cpp, os.X_OK):
        sys.exit(f"bench_python: {cpp} is not built (cmake --build {a.build_dir} --target bench_python_fdp)")
    model = parakin.Model.builtin("example")
    pattern = "111/110/001"
    test_q = np.array([[1.473550925, -2.203317106, 1.813900369], [1.365411446, -2.159415481, 1.601548489],
                       [1.512361271, -2.431260684, 1.638358332]])
    centre = parakin.pose((-0.3, 0.1, 0.2), (0.5, -0.1, 0.3))
    rng = np.random.default_rng(1)
    q = np.empty((a.samples, 3, 3))
    q[0] = test_q
    n = 1
    while n < a.samples:
        T = parakin.pose(parakin.rpy(centre) + rng.uniform(-0.3, 0.3, 3), centre[:3, 3] + rng.uniform(-0.5, 0.5, 3))
        sols = parakin.ik(model, T)
        if all(len(s) for s in sols):
            q[n] = [s[0] for s in sols]
            n += 1
    calls = 20000
    best = {"single_ns": 1e18, "loop_ns": 1e18}
    single = batch = 1e9
    with tempfile.NamedTemporaryFile(suffix=".f64") as f:
        f.write(np.ascontiguousarray(q).tobytes())
        f.flush()
        for _ in range(a.repeats):  # C++ and Python in turn, so that both see the same load
            c = json.loads(subprocess.run([cpp, f.name, pattern, "1"], check=True, capture_output=True,
                                          text=True).stdout)
            best = {k: min(best[k], c[k]) for k in best}
            single = min(single, timeit.timeit(lambda: parakin.fdp(model, test_q, pattern), number=calls,
                                               timer=time.process_time) / calls)
            t0 = time.process_time()
            b = parakin.fdp_batch(model, q, pattern)
            batch = min(batch, (time.process_time() - t0) / a.samples)
    c.update(best)
    assert len(b.poses) == c["modes"], (len(b.poses), c["modes"])
    load = os.getloadavg()[0]
    print(f"# {platform.node()}: {os.cpu_count()} CPUs, load {load:.1f}, {time.strftime('%Y-%m-%d')}, "
          f"{a.samples} samples (3-2-1), CPU time, best of {a.repeats}")
    print("| measure | C++ | Python | |")
    print("|---|---|---|---|")
    print(f"| one fdp call | {c['single_ns'] / 1e3:.2f} us | {single * 1e6:.2f} us | "
          f"overhead {single * 1e6 - c['single_ns'] / 1e3:.2f} us (target <= 2) |")
    print(f"| fdp over {a.samples} samples | {c['loop_ns'] / 1e3:.2f} us/sample | {batch * 1e6:.2f} us/sample | "
          f"throughput {c['loop_ns'] / 1e9 / batch:.2f}x C++ (target >= 0.8) |")


if __name__ == "__main__":
    main()
