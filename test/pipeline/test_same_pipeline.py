#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""One estimation pipeline: `parakin monitor` over a counts log and hcd replaying the same log
find the same poses, flags and isolated channels, cycle by cycle.

The log is recorded by hcd on its simulated device (with a sensor fault, so that the fault
monitor detects, isolates and latches a reading) and exported to CSV. `parakin monitor`
gives the handle pose in F0 in the model's unit (inch); hcd streams it in metres in the
world frame, which with no mounting transform is F0 (docs/cli.md, docs/protocol.md).

usage: test_same_pipeline.py PARAKIN HCD PYTHON_DIR [--list | NAME]
       (PYTHON_DIR: the folder of the package parakin, python/ in the source tree)
"""
import json
import os
import socket
import subprocess
import sys
import tempfile

PARAKIN, HCD, PYTHON_DIR = sys.argv[1:4] if len(sys.argv) >= 4 else (None, None, None)
if PYTHON_DIR:
    sys.path.insert(0, PYTHON_DIR)

INCH = 0.0254
# The flags the estimator owns (the loop adds overrun and model_reloaded).
STATE_FLAGS = 0x1 | 0x2 | 0x4 | 0x8 | 0x10 | 0x40 | 0x100


def check(cond, what):
    if not cond:
        raise AssertionError(what)


def free_udp_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def hcd(*args, timeout=120):
    common = ["--realtime", "false", "--control-socket", "none", "--warm-up", "false"]
    return subprocess.run([HCD, *common, *args], capture_output=True, text=True, timeout=timeout)


def recorded_log(tmp, seconds, faults):
    """A counts log of hcd's simulated device, `faults` as --sim-fault specs."""
    rec, csv = os.path.join(tmp, "run.rec"), os.path.join(tmp, "run.csv")
    args = ["--backend", "sim", "--duration", str(seconds), "--record", rec, "--dest", "127.0.0.1:%d" % free_udp_port()]
    for f in faults:
        args += ["--sim-fault", f]
    r = hcd(*args)
    check(r.returncode == 0, "hcd sim run failed: %s" % r.stderr)
    r = hcd("--export-csv", rec, csv)
    check(r.returncode == 0, "hcd --export-csv failed: %s" % r.stderr)
    return csv


def monitor_lines(csv):
    with open(csv) as f:
        r = subprocess.run([PARAKIN, "monitor", "--model", "rsi-nominal"], stdin=f, capture_output=True, text=True,
                           timeout=120)
    check(r.returncode == 0, "parakin monitor failed: %s" % r.stderr)
    return [json.loads(l) for l in r.stdout.splitlines()]


def replayed_packets(csv, rows):
    """hcd --backend replay of `csv`: its pose packets by seq (one cycle per row)."""
    from parakin import stream
    port = free_udp_port()
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    rx.bind(("127.0.0.1", port))
    rx.settimeout(0.5)
    proc = subprocess.Popen([HCD, "--realtime", "false", "--control-socket", "none", "--warm-up", "false",
                             "--backend", "replay", "--replay", csv, "--dest", "127.0.0.1:%d" % port],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    packets = {}
    try:
        while True:
            try:
                data = rx.recv(65536)
            except socket.timeout:
                if proc.poll() is not None:
                    break
                continue
            p = stream.decode(data)
            if isinstance(p, stream.PosePacket):
                packets[p.seq] = p
    finally:
        out, err = proc.communicate(timeout=60)
        rx.close()
    check(proc.returncode == 0, "hcd replay failed: %s" % err)
    check(len(packets) == rows, "%d of %d pose packets received" % (len(packets), rows))
    return packets


def relative(a, b):
    scale = max(1.0, max(abs(x) for x in b))
    return max(abs(x - y) for x, y in zip(a, b)) / scale


def compare(lines, packets):
    """The number of cycles with a pose; raises on the first disagreement."""
    posed = 0
    for s in lines:
        p = packets[s["row"]]
        where = "row %d: monitor %s, hcd flags %#x" % (s["row"], s, p.flags)
        check(s["flags"] & STATE_FLAGS == p.flags & STATE_FLAGS, "flags differ: " + where)
        isolated = None if p.isolated_channel == 255 else "ch%d" % p.isolated_channel
        check(s["isolated"] == isolated, "isolated channel differs: " + where)
        if s["position"] is None:
            continue
        posed += 1
        check(relative([INCH * x for x in s["position"]], p.position) < 1e-12, "position differs: " + where)
        check(relative(s["quaternion"], p.quaternion) < 1e-12, "orientation differs: " + where)
    return posed


def test_nominal_motion_and_a_stuck_pot():
    with tempfile.TemporaryDirectory() as tmp:
        csv = recorded_log(tmp, 2.0, ["21:stuck:0:0.8"])
        lines = monitor_lines(csv)
        packets = replayed_packets(csv, len(lines))
        posed = compare(lines, packets)
        check(posed > 0.9 * len(lines), "a pose in %d of %d cycles" % (posed, len(lines)))
        check(any(s["isolated"] == "ch21" for s in lines), "the stuck pot is never isolated")
        check(any(s["mode"] == "nominal" for s in lines[:500]), "never nominal before the fault")
        print("%d cycles, %d with a pose: the same in parakin monitor and hcd replay" % (len(lines), posed))


def test_a_pot_open_for_a_while_and_back():
    with tempfile.TemporaryDirectory() as tmp:
        csv = recorded_log(tmp, 1.5, ["22:open:1:0.3:0.3"])
        lines = monitor_lines(csv)
        compare(lines, replayed_packets(csv, len(lines)))
        modes = [s["mode"] for s in lines]
        check("degraded" in modes[300:600], "never degraded while the pot is open")
        check(modes[-1] == "nominal", "not nominal once the pot is back: %s" % modes[-1])


TESTS = {name[5:]: fn for name, fn in sorted(globals().items()) if name.startswith("test_")}

if __name__ == "__main__":
    if sys.argv[1:] == ["--list"]:
        print("\n".join(TESTS))
        sys.exit(0)
    names = [sys.argv[4]] if len(sys.argv) > 4 else list(TESTS)
    for n in names:
        TESTS[n]()
        print("ok  ", n)
