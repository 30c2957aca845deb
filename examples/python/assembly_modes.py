#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Every assembly mode of the thesis's test vector (Tables 2.6/2.7) with 3-2-1 sensing, drawn
side by side to a PNG (parakin.plot; docs/python.md).

usage: assembly_modes.py [OUT.png]   (default assembly_modes.png)
"""

import sys

import matplotlib

matplotlib.use("Agg")

import parakin  # noqa: E402
import parakin.plot  # noqa: E402

model = parakin.Model.builtin("example")  # the thesis's example manipulator (inches)
q = [[1.473550925, -2.203317106, 1.813900369],
     [1.365411446, -2.159415481, 1.601548489],
     [1.512361271, -2.431260684, 1.638358332]]
sensed = "111/110/001"  # 3-2-1
result = parakin.fdp(model, q, sensed)
print(f"{result.sensing_case}: {result.status}, {len(result)} modes")
for pose in result.poses:
    print("rpy %7.3f %7.3f %7.3f  p %7.3f %7.3f %7.3f in" % (*parakin.rpy(pose), *pose[:3, 3]))
out = sys.argv[1] if len(sys.argv) > 1 else "assembly_modes.png"
parakin.plot.draw_modes(model, result, sensed=sensed).savefig(out, dpi=110)
print(f"wrote {out}")
