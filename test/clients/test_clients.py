#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Tests of the Python stream client (parakin.stream, python/parakin/stream.py), the fake sender,
hcview and a short run of the decoders' random harness (fuzz_stream.py); python3 standard
library (the plot tests need matplotlib for hcview's interpreter).

usage: test_clients.py [Class.test ...]   (none: all; --list: the names, one a line)
"""

import math
import os
import pty
import random
import re
import select
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "python"))
sys.path.insert(0, os.path.join(ROOT, "apps", "python"))
import fake_hcd  # noqa: E402
from parakin import stream as ps  # noqa: E402
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fuzz_stream  # noqa: E402
from fuzz_stream import random_pose, random_stats  # noqa: E402

FAKE = os.path.join(ROOT, "apps", "python", "fake_hcd.py")
HCVIEW = os.path.join(ROOT, "apps", "hcview", "hcview")

# docs/protocol-python.md: the shared pose test vector (the C++ side tests the same bytes),
# written out by hand from the layout (offsets in the comments).
POSE_VECTOR_HEX = (
    "504b4843" "01" "01" "0900"                      # 0 magic, version 1, kind 1, flags 0x0009
    "2a00000000000000"                               # 8 seq 42
    "cb04fb711f010000"                               # 16 t_mono_ns 1234567890123
    "00001d254b9d8018"                               # 24 t_unix_ns 1765584000000000000
    "a60a462575028a3f" "1fa2d11dc4ce64bf" "772167abdc55b1bf"  # 32 position
    "468d32cf6b90ed3f" "0000000000000000" "0000000000000000" "63a9aea6e27dd83f"  # 56 quat
    "11" "02" "ff" "01" "c4090000"                   # 88 buttons, modes, isolated, device, ns
    "9a9999999999b93f" "9a9999999999c9bf" "333333333333d33f"  # 96 linear velocity
    "0000000000000000" "0000000000000000" "000000000000f83f")  # 120 angular velocity
POSE_VECTOR = dict(flags=0x0009, seq=42, t_mono_ns=1234567890123,
                   t_unix_ns=1765584000000000000, position=(0.0127, -0.00254, -0.0677164),
                   quaternion=(0.9238795325112867, 0.0, 0.0, 0.3826834323650898),
                   buttons=0b10001, modes_found=2, isolated_channel=255, device_id=1,
                   compute_ns=2500, linear_velocity=(0.1, -0.2, 0.3),
                   angular_velocity=(0.0, 0.0, 1.5), version=1)
# Version 2: the same fields and a covariance (docs/protocol.md): diagonal 1e-6 4e-6 9e-6
# 1e-4 4e-4 9e-4, C01 = 5e-7, C25 = -2e-5; the 21 upper-triangle f64 from offset 144.
_COVARIANCE = [0.0] * 36
for _k, _d in enumerate((1e-6, 4e-6, 9e-6, 1e-4, 4e-4, 9e-4)):
    _COVARIANCE[7 * _k] = _d
_COVARIANCE[1] = _COVARIANCE[6] = 5e-7
_COVARIANCE[17] = _COVARIANCE[32] = -2e-5
POSE_VECTOR_V2 = dict(POSE_VECTOR, version=2, covariance=tuple(_COVARIANCE))
POSE_VECTOR_V2_HEX = ("504b4843" "02" + POSE_VECTOR_HEX[10:] +
                      "".join(struct.pack("<d", _COVARIANCE[6 * r + c]).hex()
                              for r in range(6) for c in range(r, 6)))
# The same bytes as the C++ test and docs/protocol.md give.
POSE_VECTOR_V2_DOC_HEX = "504b4843020109002a00000000000000cb04fb711f01000000001d254b9d8018a60a462575028a3f1fa2d11dc4ce64bf772167abdc55b1bf468d32cf6b90ed3f0000000000000000000000000000000063a9aea6e27dd83f1102ff01c40900009a9999999999b93f9a9999999999c9bf333333333333d33f00000000000000000000000000000000000000000000f83f8dedb5a0f7c6b03e8dedb5a0f7c6a03e00000000000000000000000000000000000000000000000000000000000000008dedb5a0f7c6d03e00000000000000000000000000000000000000000000000000000000000000003fabcc94d6dfe23e00000000000000000000000000000000f168e388b5f8f4be2d431cebe2361a3f000000000000000000000000000000002d431cebe2363a3f000000000000000092cb7f48bf7d4d3f"

# Stats vector of the Python side, version 1 (its values differ from docs/protocol.md's).
STATS_VECTOR_HEX = (
    "504b4843" "01" "02" "0100" "e703000000000000"   # 0 header, flags 0x0001, seq 999
    "00b421501f010000" "0065ea424b9d8018"             # 16 t_mono_ns, t_unix_ns
    "e8030000" "e8030000"                             # 32 rate_hz 1000, interval_ms 1000
    "e803000000000000" "0200000000000000" "0300000000000000" "0400000000000000"  # 40 counts
    "34080000" "38180000" "983a0000" "c8af0000" "c0d40100"  # 72 compute p50/p99/max, jitter
    "01" "00" "0000" "efcdab8967452301"               # 92 device 1, sim, reserved, hash
    + "7273692d6e6f6d696e616c".ljust(128, "0")         # 104 model name "rsi-nominal"
    + "".join(struct.pack("<I", n).hex()               # 168 histogram
              for n in (0, 0, 0, 0, 0, 3, 120, 700, 150, 20, 5, 2, 0, 0, 0, 0)))
STATS_VECTOR = dict(version=1, flags=1, seq=999, t_mono_ns=1234000000000, t_unix_ns=1765584000500000000,
                    rate_hz=1000, interval_ms=1000, cycles=1000, overruns=2,
                    lost_input_frames=3, invalid_cycles=4, compute_p50_ns=2100,
                    compute_p99_ns=6200, compute_max_ns=15000, jitter_p99_ns=45000,
                    jitter_max_ns=120000, device_id=1, backend=0,
                    model_hash=0x0123456789ABCDEF, model_name="rsi-nominal",
                    jitter_histogram=(0, 0, 0, 0, 0, 3, 120, 700, 150, 20, 5, 2, 0, 0, 0, 0))

# docs/protocol.md's version 3 stats vector, the bytes the C++ test checks: the version 1
# vector's fields from a socketcan hcd, flags valid + bus fault, and the bus.
STATS_VECTOR_V3 = dict(version=3, flags=0x0201, seq=999, t_mono_ns=2000000000,
                       t_unix_ns=1765584001000000000, rate_hz=1000, interval_ms=1000, cycles=1000,
                       overruns=3, lost_input_frames=2, invalid_cycles=1, compute_p50_ns=4100,
                       compute_p99_ns=7900, compute_max_ns=15000, jitter_p99_ns=21000,
                       jitter_max_ns=48000, device_id=1, backend=ps.Backend.SOCKETCAN,
                       model_hash=0x0123456789ABCDEF, model_name="rsi-nominal",
                       jitter_histogram=tuple(range(100, 116)),
                       bus_state=ps.BusState.ERROR_PASSIVE, bus_error_frames=120, bus_warnings=2,
                       bus_passives=1, bus_offs=1, bus_restarts=1, rx_queue_dropped=37,
                       controller_overflows=4, bus_fault_cycles=250)
STATS_VECTOR_V3_DOC_HEX = (
    "504b484303020102e703000000000000009435770000000000cab7604b9d8018e8030000e8030000e803000000000000"
    "03000000000000000200000000000000010000000000000004100000dc1e0000983a00000852000080bb000001010000"
    "efcdab89674523017273692d6e6f6d696e616c0000000000000000000000000000000000000000000000000000000000"
    "000000000000000000000000000000000000000000000000640000006500000066000000670000006800000069000000"
    "6a0000006b0000006c0000006d0000006e0000006f000000700000007100000072000000730000000300000000000000"
    "780000000000000002000000000000000100000000000000010000000000000001000000000000002500000000000000"
    "0400000000000000fa00000000000000")

SUMMARY = re.compile(r"^hcview: summary: (\d+) packets \((\d+) pose, (\d+) stats\), lost (\d+) "
                     r"\(([\d.]+)%\), reordered (\d+), duplicates (\d+), malformed (\d+), "
                     r"jitter p99 (n/a|[\d.]+ us) over [\d.]+ s on 127\.0\.0\.1:(\d+)$")


def run_fake(port, *args):
    return subprocess.run([sys.executable, FAKE, "--dest", f"127.0.0.1:{port}", *args],
                          capture_output=True, text=True, timeout=60)


def start_hcview(*args, **kw):
    return subprocess.Popen([HCVIEW, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **kw)


def waiting_port(proc):
    """The port hcview bound, from its first line ("waiting for hcd on 127.0.0.1:PORT")."""
    ready, _, _ = select.select([proc.stdout], [], [], 20)
    line = proc.stdout.readline() if ready else ""
    m = re.fullmatch(r"hcview: waiting for hcd on 127\.0\.0\.1:(\d+)\n", line)
    if not m:
        proc.kill()
        raise AssertionError(f"first line of hcview in 20 s: {line!r}")
    return int(m.group(1))


def hcview_has_matplotlib():
    with open(HCVIEW) as f:
        interpreter = f.readline()[2:].split()
    return subprocess.run(interpreter + ["-c", "import matplotlib"],
                          capture_output=True).returncode == 0


def with_doubles(data, offset, values):
    """A datagram with the f64s at offset replaced (header and the rest kept)."""
    end = offset + 8 * len(values)
    return data[:offset] + struct.pack(f"<{len(values)}d", *values) + data[end:]


NAN, INF = math.nan, math.inf
# (offset, f64s, the decoder's message): a pose no estimator can have produced
IMPOSSIBLE_POSES = [
    (32, (NAN, 0.0, 0.0), "position at offset 32: nan is not finite"),
    (40, (INF,), "position at offset 32: inf is not finite"),
    (96, (0.0, -INF, 0.0), "linear_velocity at offset 96: -inf is not finite"),
    (136, (NAN,), "angular_velocity at offset 120: nan is not finite"),
    (56, (0.0, 0.0, 0.0, 0.0), "quaternion at offset 56: norm 0 is not 1"),
    (56, (NAN, 0.0, 0.0, 0.0), "quaternion at offset 56: nan is not finite"),
    (56, (1.0 + 2e-6, 0.0, 0.0, 0.0), "quaternion at offset 56: norm 1.000002 is not 1"),
    (56, (0.5, 0.5, 0.5, 0.5 - 3e-6), "quaternion at offset 56: norm 0.9999985 is not 1"),
]


class Codec(unittest.TestCase):
    def test_pose_vector_encodes_to_the_hex(self):
        self.assertEqual(ps.PosePacket(**POSE_VECTOR).encode().hex(), POSE_VECTOR_HEX)

    def test_version_2_pose_vector_both_ways(self):
        self.assertEqual(POSE_VECTOR_V2_HEX, POSE_VECTOR_V2_DOC_HEX)
        self.assertEqual(ps.PosePacket(**POSE_VECTOR_V2).encode().hex(), POSE_VECTOR_V2_HEX)
        p = ps.decode(bytes.fromhex(POSE_VECTOR_V2_HEX))
        self.assertEqual(p, ps.PosePacket(**POSE_VECTOR_V2))
        self.assertEqual(len(bytes.fromhex(POSE_VECTOR_V2_HEX)), ps.POSE_SIZE)
        self.assertAlmostEqual(p.position_sigma, math.sqrt(14e-6), places=15)
        v1 = ps.decode(bytes.fromhex(POSE_VECTOR_HEX))
        self.assertEqual((v1.version, v1.covariance, v1.position_sigma), (1, (0.0,) * 36, 0.0))

    def test_version_3_pose_is_version_2_with_the_bus_fault_flag(self):
        fields = dict(POSE_VECTOR_V2, version=3, flags=0x0209)
        data = ps.PosePacket(**fields).encode()
        # docs/protocol.md: version 2's bytes with bytes 4 (version) and 6..7 (flags) changed
        self.assertEqual(data.hex(), POSE_VECTOR_V2_DOC_HEX[:8] + "03" + POSE_VECTOR_V2_DOC_HEX[10:12]
                         + "0902" + POSE_VECTOR_V2_DOC_HEX[16:])
        p = ps.decode(data)
        self.assertEqual(p, ps.PosePacket(**fields))
        self.assertEqual(p.flag_names, ("pose_valid", "ambiguous_mode", "bus_fault"))
        self.assertTrue(p.flags & ps.PoseFlags.BUS_FAULT)

    def test_pose_vector_decodes_from_the_hex(self):
        p = ps.decode(bytes.fromhex(POSE_VECTOR_HEX))
        self.assertIsInstance(p, ps.PosePacket)
        for name, value in POSE_VECTOR.items():
            self.assertEqual(getattr(p, name), value, name)
        self.assertEqual(p.flag_names, ("pose_valid", "ambiguous_mode"))
        self.assertTrue(p.button(ps.Button.TRIGGER_IN) and p.button(ps.Button.GRIP))
        self.assertFalse(p.button(ps.Button.TRIGGER_OUT))

    def test_pose_vector_fields_at_their_offsets(self):
        """The hex read with plain struct calls at the documented offsets (not the codec)."""
        b = bytes.fromhex(POSE_VECTOR_HEX)
        self.assertEqual(len(b), 144)
        self.assertEqual(struct.unpack_from("<4sBBHQQQ", b, 0),
                         (b"PKHC", 1, 1, 9, 42, 1234567890123, 1765584000000000000))
        self.assertEqual(struct.unpack_from("<3d", b, 32), POSE_VECTOR["position"])
        self.assertEqual(struct.unpack_from("<4d", b, 56), POSE_VECTOR["quaternion"])
        self.assertEqual(struct.unpack_from("<BBBBI", b, 88), (0b10001, 2, 255, 1, 2500))
        self.assertEqual(struct.unpack_from("<3d", b, 96), (0.1, -0.2, 0.3))
        self.assertEqual(struct.unpack_from("<3d", b, 120), (0.0, 0.0, 1.5))

    def test_stats_vector_both_ways(self):
        b = bytes.fromhex(STATS_VECTOR_HEX)
        self.assertEqual(len(b), 232)
        self.assertEqual(ps.StatsPacket(**STATS_VECTOR).encode(), b)
        s = ps.decode(b)
        self.assertIsInstance(s, ps.StatsPacket)
        for name, value in STATS_VECTOR.items():
            self.assertEqual(getattr(s, name), value, name)
        self.assertEqual(struct.unpack_from("<IIQQQQ", b, 32), (1000, 1000, 1000, 2, 3, 4))
        self.assertEqual(struct.unpack_from("<BBHQ", b, 92), (1, 0, 0, 0x0123456789ABCDEF))
        self.assertEqual(b[104:115], b"rsi-nominal")
        self.assertEqual(struct.unpack_from("<16I", b, 168), STATS_VECTOR["jitter_histogram"])
        self.assertEqual((s.bus_state, s.bus_state_label, s.bus_offs), (ps.BusState.NONE, "none", 0))

    def test_version_3_stats_vector_both_ways(self):
        b = bytes.fromhex(STATS_VECTOR_V3_DOC_HEX)
        self.assertEqual(len(b), ps.STATS_SIZE)
        self.assertEqual(ps.STATS_SIZE, 304)
        self.assertEqual(ps.StatsPacket(**STATS_VECTOR_V3).encode(), b)
        s = ps.decode(b)
        self.assertEqual(s, ps.StatsPacket(**STATS_VECTOR_V3))
        self.assertEqual(s.bus_state_label, "error-passive")
        self.assertEqual(ps.flag_names(s.flags), ("pose_valid", "bus_fault"))
        # the bus at its documented offsets, with plain struct calls
        self.assertEqual(struct.unpack_from("<B7s8Q", b, 232),
                         (3, bytes(7), 120, 2, 1, 1, 1, 37, 4, 250))
        # the rest is version 1's layout
        self.assertEqual(struct.unpack_from("<IIQQQQ", b, 32), (1000, 1000, 1000, 3, 2, 1))
        self.assertEqual(struct.unpack_from("<BBHQ", b, 92), (1, 1, 0, 0x0123456789ABCDEF))

    def test_older_stats_versions_decode_without_the_bus(self):
        for version in (1, 2):
            fields = {k: v for k, v in STATS_VECTOR_V3.items()
                      if not k.startswith("bus_") and k not in ("rx_queue_dropped",
                                                               "controller_overflows")}
            data = ps.StatsPacket(**dict(fields, version=version)).encode()
            self.assertEqual(len(data), ps.STATS_SIZE_V1)
            self.assertEqual(data, bytes.fromhex(STATS_VECTOR_V3_DOC_HEX)[:4] + bytes((version,))
                             + bytes.fromhex(STATS_VECTOR_V3_DOC_HEX)[5:232])
            s = ps.decode(data)
            self.assertEqual((s.version, s.bus_state, s.bus_offs, s.rx_queue_dropped),
                             (version, ps.BusState.NONE, 0, 0))

    def test_random_packets_round_trip(self):
        rnd = random.Random(20261213)
        for _ in range(300):
            for packet in (random_pose(rnd), random_stats(rnd)):
                data = packet.encode()
                self.assertEqual(len(data), (ps.POSE_SIZE if packet.version >= 2 else ps.POSE_SIZE_V1)
                                 if isinstance(packet, ps.PosePacket) else
                                 ps.STATS_SIZE if packet.version >= 3 else ps.STATS_SIZE_V1)
                self.assertEqual(ps.decode(data), packet)

    def test_strict_decoding_names_the_field(self):
        pose = bytes.fromhex(POSE_VECTOR_HEX)
        stats = bytes.fromhex(STATS_VECTOR_HEX)
        stats3 = bytes.fromhex(STATS_VECTOR_V3_DOC_HEX)

        def at(data, offset, value):
            return data[:offset] + value + data[offset + len(value):]

        cases = [
            (b"", "length 0"),
            (pose[:5], "length 5"),
            (at(pose, 0, b"PKHX"), "magic b'PKHX' at offset 0"),
            (at(pose, 4, b"\x04"), "version 4 at offset 4, expected 1..3"),
            (at(pose, 4, b"\x00"), "version 0 at offset 4"),
            (at(pose, 4, b"\x02"), "length 144 bytes for a pose packet (kind 1, version 2), expected 312"),
            (at(pose, 5, b"\x03"), "kind 3 at offset 5"),
            (at(pose, 5, b"\x00"), "kind 0 at offset 5"),
            (pose[:143], "length 143 bytes for a pose packet"),
            (pose + b"\0", "length 145 bytes for a pose packet"),
            (at(pose, 5, b"\x02"), "length 144 bytes for a stats packet"),
            (stats[:231], "length 231 bytes for a stats packet"),
            (at(stats, 5, b"\x01"), "length 232 bytes for a pose packet"),
            (at(stats, 104, b"\xff\xfe"), "model_name at offset 104: not UTF-8"),
            (at(stats, 120, b"x"), "model_name at offset 104: bytes after the first NUL"),
            (at(stats, 4, b"\x03"), "length 232 bytes for a stats packet (kind 2, version 3), "
                                     "expected 304"),
            (at(stats3, 4, b"\x02"), "length 304 bytes for a stats packet (kind 2, version 2), "
                                      "expected 232"),
            (at(stats3, 232, b"\x05"), "bus_state at offset 232: 5 is not 0..4"),
        ]
        for data, message in cases:
            with self.assertRaises(ps.PacketError, msg=message) as cm:
                ps.decode(data)
            self.assertIn(message, str(cm.exception))
        with self.assertRaisesRegex(ps.PacketError, "kind 2 .* expected 1"):
            ps.decode_pose(stats)

    def test_impossible_pose_numbers_are_malformed(self):
        pose = bytes.fromhex(POSE_VECTOR_HEX)
        for offset, values, message in IMPOSSIBLE_POSES:
            data = with_doubles(pose, offset, values)
            with self.assertRaises(ps.PacketError, msg=message) as cm:
                ps.decode(data)
            self.assertIn(message, str(cm.exception))
        # within the tolerance: a unit quaternion, as rounded by the sender
        ok = ps.decode(with_doubles(pose, 56, (0.5, 0.5, 0.5, 0.5 + 1e-7)))
        self.assertEqual(ok.quaternion[3], 0.5 + 1e-7)
        with self.assertRaisesRegex(ValueError, "pose packet: quaternion at offset 56: norm 0"):
            ps.PosePacket(quaternion=(0.0,) * 4).encode()
        with self.assertRaisesRegex(ValueError, "pose packet: position at offset 32: nan"):
            ps.PosePacket(position=(NAN, 0.0, 0.0)).encode()

    def test_encoding_rejects_values_that_do_not_fit(self):
        cases = [(dict(seq=-1), "seq -1 is not a u64"), (dict(buttons=256), "buttons 256"),
                 (dict(flags=1 << 16), "flags 65536 is not a u16"),
                 (dict(compute_ns=2.5), "compute_ns 2.5"),
                 (dict(position=(0.0, 1.0)), "position needs 3 values, got 2"),
                 (dict(linear_velocity=(0.0, "1", 0.0)), "linear_velocity '1' is not a number")]
        for change, message in cases:
            with self.assertRaises(ValueError, msg=message) as cm:
                ps.PosePacket(**{**POSE_VECTOR, **change}).encode()
            self.assertIn(message, str(cm.exception))
        with self.assertRaisesRegex(ValueError, "model_name"):
            ps.StatsPacket(model_name="é" * 33).encode()
        with self.assertRaisesRegex(ValueError, "model_name"):
            ps.StatsPacket(model_name="a\0b").encode()
        with self.assertRaisesRegex(ValueError, "stats packet: bus_offs 1 needs version 3"):
            ps.StatsPacket(version=2, bus_offs=1).encode()
        with self.assertRaisesRegex(ValueError, "stats packet: bus_state 7 is not 0..4"):
            ps.StatsPacket(bus_state=7).encode()

    def test_flag_names(self):
        self.assertEqual(ps.flag_names(0), ())
        self.assertEqual(ps.flag_names(0x03FF), tuple(f.name.lower() for f in ps.PoseFlags))
        self.assertEqual(ps.flag_names(0x8204), ("fault_detected", "bus_fault", "bit15"))
        self.assertEqual(ps.flag_names(0x0404), ("fault_detected", "bit10"))

    def test_orientation_of_the_vector_is_45_degrees_about_z(self):
        R = ps.rotation_from_quaternion(POSE_VECTOR["quaternion"])
        c = math.sqrt(0.5)
        for row, expected in zip(R, ((c, -c, 0), (c, c, 0), (0, 0, 1))):
            for a, b in zip(row, expected):
                self.assertAlmostEqual(a, b, places=15)
        for a, b in zip(ps.rpy_from_rotation(R), (math.pi / 4, 0, 0)):
            self.assertAlmostEqual(a, b, places=15)

    def test_rpy_quaternion_rotation_round_trip(self):
        rnd = random.Random(7)
        for _ in range(500):
            rpy = (rnd.uniform(-math.pi, math.pi), rnd.uniform(-1.5, 1.5),
                   rnd.uniform(-math.pi, math.pi))
            q = ps.quaternion_from_rpy(rpy)
            self.assertAlmostEqual(sum(c * c for c in q), 1.0, places=14)
            self.assertGreaterEqual(q[0], 0.0)
            R = ps.rotation_from_quaternion(q)
            for i in range(3):  # orthonormal, right-handed
                for j in range(3):
                    self.assertAlmostEqual(sum(R[i][k] * R[j][k] for k in range(3)),
                                           float(i == j), places=13)
            for a, b in zip(ps.rpy_from_rotation(R), rpy):
                self.assertAlmostEqual(a, b, places=9)


class Fuzz(unittest.TestCase):
    """The short form of fuzz_stream.py (its default run is the evaluation)."""

    def test_decoders_take_mutated_packets_and_junk(self):
        table = fuzz_stream.run(20000, seed=20261222)
        failures = [f"{name}: {f}" for name, row in table.items() for f in row[2][:3]]
        self.assertEqual(failures, [])
        self.assertEqual(sum(row[0] for row in table.values()), 20000)
        for name, (cases, accepted, _) in table.items():  # every class runs, some reach deep
            self.assertEqual(cases, 2000, name)
        self.assertGreater(sum(row[1] for row in table.values()), 2000)


def feed_schedule(schedule, rate_hz=1000.0):
    """A Receiver's accounting of a send schedule, without sockets (arrival = send order)."""
    stats = ps.LinkStats()
    tracker = ps.SequenceTracker(stats)
    for seq, _ in schedule:
        tracker.add(seq, round(seq * 1e9 / rate_hz))
    return stats


class Sequence(unittest.TestCase):
    def test_random_scripts_count_loss_reorder_duplicates(self):
        rnd = random.Random(11)
        for _ in range(200):
            n = rnd.randrange(50, 3000)
            # events at least 3 apart, none in the first or last 2: each one counts once
            slots = rnd.sample(range(2, n - 3, 3), k=min(30, (n - 5) // 3))
            drop, swap, dup = set(), set(), set()
            for s in slots:
                rnd.choice((drop, swap, dup)).add(s)
            stats = feed_schedule(fake_hcd.send_order(range(n), drop, swap, dup))
            self.assertEqual((stats.lost, stats.reordered, stats.duplicates, stats.expected),
                             (len(drop), len(swap), len(dup), n))

    def test_a_restarted_daemon_is_a_new_run(self):
        stats = ps.LinkStats()
        tracker = ps.SequenceTracker(stats)
        for seq in range(100):
            tracker.add(seq, 1000 + seq)
        for seq in range(50):  # seq from 0 again, later sample times
            self.assertEqual(tracker.add(seq, 5000 + seq), "restart" if seq == 0 else "new")
        self.assertEqual((stats.restarts, stats.lost, stats.duplicates, stats.expected),
                         (1, 0, 0, 150))

    def test_late_packets_before_the_first_and_big_gaps(self):
        stats = ps.LinkStats()
        tracker = ps.SequenceTracker(stats, window=64)
        tracker.add(10, 10)
        self.assertEqual(tracker.add(7, 7), "reordered")   # older than the first one seen
        self.assertEqual((stats.lost, stats.expected), (2, 4))
        self.assertEqual(tracker.add(8, 8), "reordered")
        self.assertEqual(tracker.add(8, 8), "duplicate")
        tracker.add(1000, 1000)                             # a gap wider than the window
        self.assertEqual((stats.lost, stats.expected), (1 + 989, 994))
        self.assertEqual(tracker.add(999, 999), "reordered")
        self.assertEqual(stats.lost, 989)
        self.assertEqual(tracker.add(10, 10), "restart")    # far behind: a restart
        self.assertEqual(stats.restarts, 1)


    def test_a_forged_seq_far_ahead_costs_no_loss(self):
        for forged in (2**64 - 1, 1000 + 4096, 1000 + 10**6):
            stats = ps.LinkStats()
            tracker = ps.SequenceTracker(stats)
            for seq in range(1000):
                tracker.add(seq, 10**9 + seq * 10**6)
            self.assertEqual(tracker.add(forged, 10**9 + 1000 * 10**6), "restart")
            for seq in range(1000, 3000):  # the stream goes on where it was
                tracker.add(seq, 10**9 + seq * 10**6)
            self.assertEqual((stats.lost, stats.restarts, stats.expected), (0, 2, 3001), forged)

    def test_a_gap_wider_than_the_window_whose_sample_time_fits_is_loss(self):
        rnd = random.Random(5)
        for _ in range(50):
            gap = rnd.randrange(4096, 10**6)
            spacing = rnd.choice((250_000, 1_000_000, 20_000_000))
            stats = ps.LinkStats()
            tracker = ps.SequenceTracker(stats)
            seqs = list(range(100)) + list(range(100 + gap, 200 + gap))
            for seq in seqs:
                tracker.add(seq, seq * spacing + rnd.randrange(-spacing // 10, spacing // 10))
            self.assertEqual((stats.lost, stats.restarts), (gap, 0))


class Receiver(unittest.TestCase):
    def test_jitter_is_arrival_spacing_minus_sample_spacing(self):
        rnd = random.Random(3)
        delays = [rnd.randrange(0, 200_000) for _ in range(2000)]  # ns after the sample
        with ps.Receiver("127.0.0.1", 0) as rx:
            for seq, d in enumerate(delays):
                if seq in (500, 501):  # lost: the spacing spans the gap
                    continue
                rx.feed(fake_hcd.pose_at(seq, 1000.0, 10**12, 5 * 10**12).encode(),
                        5 * 10**12 + seq * 1_000_000 + d)
            kept = [s for s in range(2000) if s not in (500, 501)]
            expected = [abs(delays[b] - delays[a]) for a, b in zip(kept, kept[1:])]
            self.assertEqual(rx.jitter(50), ps.percentile(expected, 50))
            self.assertEqual(rx.jitter(99), ps.percentile(expected, 99))
            self.assertEqual(rx.jitter_ns.max, max(expected))
            self.assertEqual(rx.latency_ns.p(100), max(delays))
            self.assertEqual(rx.link.lost, 2)

    def test_corrupt_bodies_behind_valid_headers_leave_loss_and_jitter_alone(self):
        rnd = random.Random(17)
        delays = [rnd.randrange(0, 200_000) for _ in range(2000)]
        corrupt_after = set(rnd.sample(range(2000), 40))
        figures = []
        for corrupt in (False, True):
            with ps.Receiver("127.0.0.1", 0) as rx:
                for seq, d in enumerate(delays):
                    arrival = 5 * 10**12 + seq * 1_000_000 + d
                    rx.feed(fake_hcd.pose_at(seq, 1000.0, 10**12, 5 * 10**12).encode(), arrival)
                    if corrupt and seq in corrupt_after:
                        # magic, version and kind right, the other 138 bytes random
                        rx.feed(b"PKHC\x01\x01" + rnd.randbytes(138), arrival + 1000)
                figures.append((rx.jitter(50), rx.jitter(99), rx.jitter_ns.max, rx.link.lost,
                                rx.link.restarts, rx.pose.seq))
                malformed = rx.link.malformed
        self.assertEqual(figures[1], figures[0])
        self.assertEqual(figures[0][3:], (0, 0, 1999))
        self.assertEqual(malformed, 40)

    def receive_while(self, rx, proc, settle=0.3):
        while proc.poll() is None:
            rx.poll(0.05)
        end = time.monotonic() + settle
        while time.monotonic() < end:
            rx.poll(0.05)

    def test_loss_reorder_duplicates_over_loopback(self):
        with ps.Receiver("127.0.0.1", 0) as rx:
            seen = []
            rx.on_pose = seen.append
            proc = subprocess.Popen(
                [sys.executable, FAKE, "--dest", f"127.0.0.1:{rx.address[1]}", "--count",
                 "1500", "--rate", "1000", "--drop", "10,11,500", "--swap", "20,700",
                 "--duplicate", "30,900", "--garbage", "40"], stderr=subprocess.PIPE)
            self.receive_while(rx, proc)
            self.assertEqual(proc.returncode, 0)
            k = rx.link
            self.assertEqual((k.lost, k.reordered, k.duplicates, k.malformed, k.restarts),
                             (3, 2, 2, 1, 0), k)
            self.assertEqual((k.poses, k.expected), (1500 - 3 + 2, 1500))
            self.assertGreaterEqual(k.stats, 1)
            self.assertIn("length 100 bytes for a pose packet", k.last_error)
            self.assertEqual([p.seq for p in seen],
                             sorted(set(range(1500)) - {10, 11, 500, 20, 700}))
            expected = fake_hcd.pose_at(1499, 1000.0, 0, 0)
            self.assertEqual(rx.position(), expected.position)
            self.assertEqual(rx.orientation(), expected.quaternion)
            self.assertEqual(rx.velocity(), (expected.linear_velocity,
                                             expected.angular_velocity))
            self.assertEqual(rx.button(ps.Button.GRIP), expected.button(ps.Button.GRIP))
            st = rx.status()
            self.assertTrue(st.valid and st.pose_valid)
            self.assertEqual((st.seq, st.isolated_channel, st.device_id), (1499, None, 1))
            self.assertEqual(rx.stats().model_name, "fake-rsi-nominal")
            self.assertEqual(rx.stats().rate_hz, 1000)
            self.assertIsNotNone(rx.jitter(99))
            self.assertGreaterEqual(rx.jitter_ns.max, rx.jitter(99))

    def test_device_filter(self):
        with ps.Receiver("127.0.0.1", 0, device_id=2) as rx:
            proc = subprocess.Popen([sys.executable, FAKE, "--dest", f"127.0.0.1:{rx.address[1]}",
                                     "--count", "100", "--rate", "1000", "--device-id", "1"],
                                    stderr=subprocess.PIPE)
            self.receive_while(rx, proc)
            self.assertIsNone(rx.pose)
            self.assertEqual(rx.link.other_device, 100)
            with self.assertRaisesRegex(LookupError, "no pose packet"):
                rx.position()

    def test_multicast_join(self):
        group = "239.255.72.67"
        try:
            rx = ps.Receiver(group, 0, interface="127.0.0.1")
        except OSError as e:
            self.skipTest(f"no multicast here: {e}")
        with rx, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1"))
            tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
            try:
                for seq in range(5):
                    tx.sendto(fake_hcd.pose_at(seq, 1000.0, 0, 0).encode(), (group, rx.address[1]))
            except OSError as e:
                self.skipTest(f"cannot send to {group} here: {e}")
            end = time.monotonic() + 2
            while rx.link.poses < 5 and time.monotonic() < end:
                rx.poll(0.1)
            self.assertEqual((rx.link.poses, rx.link.lost), (5, 0))

    def test_malformed_datagrams_are_counted_not_raised(self):
        with ps.Receiver("127.0.0.1", 0) as rx, \
                socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            for data in (b"hello", b"PKHC\x02\x01" + bytes(138),
                         bytes.fromhex(POSE_VECTOR_HEX)):
                tx.sendto(data, rx.address)
            end = time.monotonic() + 2
            while rx.link.packets + rx.link.malformed < 3 and time.monotonic() < end:
                rx.poll(0.1)
            self.assertEqual((rx.link.malformed, rx.link.poses), (2, 1))
            self.assertIn("version 2", rx.link.last_error)  # a version 2 header, version 1's size
            self.assertEqual(rx.status().names, ("pose_valid", "ambiguous_mode"))
            self.assertEqual(rx.status().modes_found, 2)


class Hcview(unittest.TestCase):
    def run_with_sender(self, hcview_args, fake_args):
        proc = start_hcview("--listen", "127.0.0.1:0", "--plain", *hcview_args)
        try:
            port = waiting_port(proc)
            fake = run_fake(port, *fake_args)
            self.assertEqual(fake.returncode, 0, fake.stderr)
            out, err = proc.communicate(timeout=60)
        finally:
            proc.kill()
        self.assertEqual(proc.returncode, 0, err)
        lines = out.splitlines()
        m = SUMMARY.match(lines[-1])
        self.assertTrue(m, f"summary line: {lines[-1]!r}")
        self.assertEqual(int(m.group(10)), port)
        return lines, m

    def check_summary(self, m, poses, lost, reordered, duplicates):
        packets, got_poses, stats = int(m.group(1)), int(m.group(2)), int(m.group(3))
        self.assertEqual((got_poses, int(m.group(4)), int(m.group(6)), int(m.group(7))),
                         (poses, lost, reordered, duplicates))
        self.assertEqual(packets, got_poses + stats)
        self.assertRegex(m.group(9), r"^[\d.]+ us$")

    def plot_run(self, suffix):
        if not hcview_has_matplotlib():
            self.skipTest("matplotlib is not installed for hcview's interpreter")
        with tempfile.TemporaryDirectory() as tmp:
            plot = os.path.join(tmp, "pose" + suffix)
            lines, m = self.run_with_sender(
                ["--duration", "4", "--plot", plot, "--window", "5", "--interval", "0.25"],
                ["--rate", "500", "--duration", "1.5", "--drop", "100,200", "--swap", "300",
                 "--duplicate", "400", "--invalid", "350:550"])
            self.check_summary(m, 750 - 2 + 1, 2, 1, 1)
            self.assertTrue(any(l.startswith("seq ") and " m rpy(z,y,x) " in l for l in lines),
                            lines)
            # the fake sender's poses carry no covariance: no position sigma to show
            self.assertTrue(any(" deg sigma - buttons " in l for l in lines), lines)
            # an invalid pose (zero position, identity orientation) is shown with its flags
            self.assertTrue(any(re.search(r"pos \+0\.00000 \+0\.00000 \+0\.00000 m rpy\(z,y,x\) "
                                          r"[-+]0\.00 [-+]0\.00 [-+]0\.00 deg sigma - buttons 00000 "
                                          r"flags stale_input ", l) for l in lines), lines)
            self.assertEqual([f for f in os.listdir(tmp)], ["pose" + suffix])  # no temp left
            with open(plot, "rb") as f:
                return f.read()

    def test_plain_run_and_png_plot(self):
        data = self.plot_run(".png")
        self.assertEqual(data[:8], b"\x89PNG\r\n\x1a\n")
        self.assertEqual(data[12:16], b"IHDR")
        width, height = struct.unpack(">II", data[16:24])
        self.assertEqual((width, height), (1000, 1000))
        self.assertGreater(len(data), 20000)

    def test_svg_plot_is_xml_with_the_four_panels(self):
        data = self.plot_run(".svg")
        root = ET.fromstring(data)
        self.assertEqual(root.tag, "{http://www.w3.org/2000/svg}svg")
        axes = [g for g in root.iter("{http://www.w3.org/2000/svg}g")
                if g.get("id", "").startswith("axes_")]
        self.assertEqual(len(axes), 4)

    def test_plain_lines_show_the_bus_off_and_its_restart(self):
        lines, m = self.run_with_sender(["--duration", "4", "--interval", "0.2"],
                                        ["--rate", "500", "--duration", "2.5", "--bus-off",
                                         "300:700"])
        self.check_summary(m, 1250, 0, 0, 0)
        poses = [l for l in lines if l.startswith("seq ")]
        # the stats packet at 1 s (seq 500) says bus-off, the one at 2 s error-active again
        off = [l for l in poses if " | bus bus-off dropped 0" in l]
        self.assertTrue(off, poses)
        self.assertTrue(any("flags pose_valid,stale_input,bus_fault " in l for l in off), off)
        self.assertTrue(any(" | bus error-active dropped 0" in l for l in poses), poses)
        self.assertLess(poses.index(off[0]),
                        max(i for i, l in enumerate(poses) if " | bus error-active" in l))

    def test_an_older_stream_version_shows_no_bus(self):
        lines, m = self.run_with_sender(["--duration", "3", "--interval", "0.2"],
                                        ["--rate", "500", "--duration", "1.5", "--bus-off",
                                         "300:600", "--stream-version", "2"])
        self.check_summary(m, 750, 0, 0, 0)
        poses = [l for l in lines if l.startswith("seq ")]
        self.assertTrue(poses)
        self.assertFalse(any(" | bus " in l or "bus_fault" in l for l in poses), poses)
        self.assertTrue(any("flags pose_valid,stale_input " in l for l in poses), poses)

    def test_no_packets_says_waiting_and_exits_0(self):
        proc = start_hcview("--listen", "127.0.0.1:0", "--plain", "--duration", "2.2")
        port = waiting_port(proc)
        out, err = proc.communicate(timeout=30)
        self.assertEqual(proc.returncode, 0, err)
        lines = out.splitlines()
        self.assertRegex(lines[1], rf"^hcview: waiting for hcd on 127\.0\.0\.1:{port} \(\d s\)$")
        m = SUMMARY.match(lines[-1])
        self.assertTrue(m, lines[-1])
        self.assertEqual((m.group(1), m.group(4), m.group(9)), ("0", "0", "n/a"))

    def test_once_prints_one_pose_line(self):
        proc = start_hcview("--listen", "127.0.0.1:0", "--once", "--duration", "10")
        port = waiting_port(proc)
        run_fake(port, "--count", "50", "--rate", "500")
        out, err = proc.communicate(timeout=30)
        self.assertEqual(proc.returncode, 0, err)
        self.assertRegex(out, r"^seq \d+ pos [-+]\d\.\d{5} [-+]\d\.\d{5} -0\.\d{5} m .* flags "
                              r"pose_valid \| .*\n$")
        proc = start_hcview("--listen", "127.0.0.1:0", "--once", "--duration", "0.5")
        out, err = proc.communicate(timeout=30)
        self.assertEqual(proc.returncode, 1)
        self.assertRegex(err, r"^hcview: no pose packet on 127\.0\.0\.1:\d+ in 0\.5 s\n$")

    def test_sigterm_stops_with_the_summary(self):
        proc = start_hcview("--listen", "127.0.0.1:0", "--plain")
        port = waiting_port(proc)
        run_fake(port, "--count", "300", "--rate", "1000")
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
        self.assertEqual(proc.returncode, 0, err)
        m = SUMMARY.match(out.splitlines()[-1])
        self.assertTrue(m, out)
        self.check_summary(m, 300, 0, 0, 0)

    def test_curses_screen_on_a_terminal(self):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        master, slave = pty.openpty()
        env = dict(os.environ, TERM="xterm", COLUMNS="120", LINES="40")
        proc = subprocess.Popen([HCVIEW, "--listen", f"127.0.0.1:{port}", "--duration", "5"],
                                stdin=slave, stdout=slave, stderr=subprocess.PIPE, env=env)
        os.close(slave)
        screen = b""

        def read_until(text):
            nonlocal screen
            while text not in screen:
                ready, _, _ = select.select([master], [], [], 20)
                try:
                    chunk = os.read(master, 65536) if ready else b""
                except OSError:  # the terminal closed: hcview ended
                    chunk = b""
                if not chunk:
                    return False
                screen += chunk
            return True

        try:
            self.assertTrue(read_until(b"waiting for hcd"), screen)
            fake = run_fake(port, "--count", "1500", "--rate", "1000", "--drop", "100")
            self.assertEqual(fake.returncode, 0)
            read_until(b"no such text: read until hcview closes the terminal")
            proc.wait(timeout=30)
        finally:
            proc.kill()
            os.close(master)
        text = screen.decode("utf-8", "replace")
        self.assertEqual(proc.returncode, 0, proc.stderr.read())
        for word in ("position", "buttons", "[X] grip", "fake-rsi-nominal",
                     f"protocol version {ps.VERSION}"):
            self.assertIn(word, text)
        self.assertNotIn("bus-off", text)  # the fake's sim backend has no bus
        self.assertIn("hcview: summary: 1500 packets (1499 pose, 1 stats), lost 1 (0.067%)", text)

    def test_impossible_poses_are_counted_malformed_not_shown(self):
        proc = start_hcview("--listen", "127.0.0.1:0", "--plain", "--duration", "2",
                            "--interval", "0.2")
        port = waiting_port(proc)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            for seq in range(100):
                tx.sendto(fake_hcd.pose_at(seq, 1000.0, 0, 0).encode(), ("127.0.0.1", port))
            for i, (offset, values, _) in enumerate(IMPOSSIBLE_POSES):  # newer than the good ones
                good = fake_hcd.pose_at(100 + i, 1000.0, 0, 0).encode()
                tx.sendto(with_doubles(good, offset, values), ("127.0.0.1", port))
        out, err = proc.communicate(timeout=30)
        self.assertEqual(proc.returncode, 0, err)
        lines = out.splitlines()
        self.assertNotIn("nan", out)
        self.assertNotIn("inf", out)
        self.assertTrue(lines[-2].startswith("seq 99 "), lines[-2])
        self.assertIn(f"bad {len(IMPOSSIBLE_POSES)} ", lines[-2])
        m = SUMMARY.match(lines[-1])
        self.assertTrue(m, lines[-1])
        self.assertEqual((m.group(2), m.group(4), m.group(8)), ("100", "0",
                                                                str(len(IMPOSSIBLE_POSES))))

    def test_bad_flags_exit_2_with_one_line(self):
        cases = [(["--listen", "nohost"], "--listen"),
                 (["--listen", "127.0.0.1:70000"], "port '70000'"),
                 (["--listen", "256.1.1.1:5"], "--listen 256.1.1.1:5"),
                 (["--duration", "-1"], "--duration"), (["--duration", "abc"], "--duration"),
                 (["--duration", "nan"], "--duration"), (["--window", "0"], "--window"),
                 (["--plot", "x.jpg"], "--plot"), (["--plot", "/nonexistent/x.png"], "--plot"),
                 (["--device", "300"], "--device"), (["--plain", "--once"], "--once"),
                 (["--frobnicate"], "--frobnicate"), (["stray"], "stray")]
        for args, word in cases:
            p = subprocess.run([HCVIEW, *args], capture_output=True, text=True, timeout=30)
            self.assertEqual(p.returncode, 2, (args, p.stderr))
            self.assertEqual(p.stdout, "", args)
            self.assertEqual(len(p.stderr.splitlines()), 1, (args, p.stderr))
            self.assertTrue(p.stderr.startswith("hcview: "), (args, p.stderr))
            self.assertIn(word, p.stderr, args)


def all_names():
    loader = unittest.TestLoader()
    return [f"{cls.__name__}.{name}" for cls in (Codec, Fuzz, Sequence, Receiver, Hcview)
            for name in loader.getTestCaseNames(cls)]


if __name__ == "__main__":
    if sys.argv[1:] == ["--list"]:
        print("\n".join(all_names()))
        sys.exit(0)
    names = sys.argv[1:] or all_names()
    suite = unittest.TestLoader().loadTestsFromNames(names, sys.modules[__name__])
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    sys.exit(0 if result.wasSuccessful() else 1)
