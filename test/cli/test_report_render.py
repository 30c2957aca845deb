#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Renders a calibration report in headless Chromium to a screenshot kept as a test
artefact (python3 standard library only). Exit 77 (skipped) without chromium.

usage: test_report_render.py PARAKIN MODELS_DIR ARTEFACT_DIR
"""

import os
import shutil
import struct
import subprocess
import sys
import tempfile

# Flags known to work in a container without a display or a sandbox.
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def fail(msg):
    print(f"FAIL report_render: {msg}")
    return 1


def main(argv):
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    parakin, models, artefacts = argv[1], argv[2], os.path.abspath(argv[3])
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if not browser:
        print("skip report_render: chromium not installed (scripts/setup.sh installs it)")
        return 77
    os.makedirs(artefacts, exist_ok=True)
    report = os.path.join(artefacts, "calibration-report.html")
    shot = os.path.join(artefacts, "calibration-report.png")
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "d.csv")
        steps = [["simulate", "--model-file", os.path.join(models, "rsi-thesis-improved.yaml"), "--poses", "60",
                  "--seed", "6", "--out", log],
                 ["calibrate", "--model", "rsi-nominal", "--level", "improved", "--log", log, "--folds", "3",
                  "--out", os.path.join(tmp, "cal.yaml"), "--summary", os.path.join(tmp, "s.json"), "--report", report]]
        for step in steps:
            p = subprocess.run([parakin] + step, capture_output=True, text=True, timeout=300)
            if p.returncode != 0:
                return fail(f"parakin {step[0]}: exit {p.returncode}: {p.stderr}")
        if os.path.exists(shot):
            os.remove(shot)
        profile = os.path.join(tmp, "profile")
        os.mkdir(profile)
        p = subprocess.run([browser] + CHROMIUM_FLAGS + [f"--user-data-dir={profile}", f"--screenshot={shot}",
                                                         "--window-size=1100,2600", "file://" + report],
                           capture_output=True, text=True, timeout=120)
    if p.returncode != 0 or not os.path.exists(shot):
        return fail(f"chromium exit {p.returncode}, no screenshot: {p.stderr[-500:]}")
    with open(shot, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n":
        return fail(f"{shot} is not a PNG")
    width, height = struct.unpack(">II", head[16:24])
    if (width, height) != (1100, 2600) or os.path.getsize(shot) < 20000:
        return fail(f"{shot}: {width} x {height}, {os.path.getsize(shot)} bytes: an empty page?")
    print(f"ok   report_render: {shot}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
