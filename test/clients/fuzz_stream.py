#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Seeded random harness for the Python stream decoders (parakin.stream, python/parakin/stream.py).

Datagrams: valid pose and stats packets, mutated (bit flips, bytes and fields overwritten
with edge values, truncated, extended, kinds swapped) and random junk. For each one:
decode() raises nothing but PacketError, an accepted packet re-encodes to the same bytes
(a pose one with finite numbers and a unit quaternion), and Receiver.feed() takes it
without raising, its loss figure staying within 0..expected.

usage: fuzz_stream.py [--cases N] [--seed S]   (default 1000000 cases, seed 1; prints the
table of mutation classes and outcomes, exit 1 on any failure)
test_clients.py runs a short form in ctest (Fuzz.test_decoders_*).
"""

import argparse
import math
import os
import random
import struct
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
from parakin import stream as ps  # noqa: E402


def random_covariance(rnd):
    """A symmetric 6x6 (row-major): what the wire's upper triangle carries."""
    c = [[0.0] * 6 for _ in range(6)]
    for r in range(6):
        for k in range(r, 6):
            c[r][k] = c[k][r] = rnd.gauss(0, 1e-6)
    return tuple(x for row in c for x in row)


def random_pose(rnd):
    q = [rnd.uniform(-1, 1) for _ in range(4)]
    n = math.sqrt(sum(c * c for c in q))
    version = rnd.choice([1, 2, 3])
    return ps.PosePacket(
        version=version, covariance=random_covariance(rnd) if version >= 2 else (0.0,) * 36,
        flags=rnd.getrandbits(16), seq=rnd.getrandbits(64), t_mono_ns=rnd.getrandbits(64),
        t_unix_ns=rnd.getrandbits(64), position=tuple(rnd.uniform(-1, 1) for _ in range(3)),
        quaternion=tuple(c / n for c in q), buttons=rnd.getrandbits(5),
        modes_found=rnd.randrange(17), isolated_channel=rnd.choice([255, 18, 26]),
        device_id=rnd.getrandbits(8), compute_ns=rnd.getrandbits(32),
        linear_velocity=tuple(rnd.gauss(0, 1) for _ in range(3)),
        angular_velocity=tuple(rnd.gauss(0, 1) for _ in range(3)))


def random_bus(rnd):
    """Version 3's bus fields: a state and counters."""
    return dict(bus_state=rnd.choice(list(ps.BusState)),
                **{name: rnd.choice((0, 1, rnd.getrandbits(20), rnd.getrandbits(64)))
                   for name in ("bus_error_frames", "bus_warnings", "bus_passives", "bus_offs",
                                "bus_restarts", "rx_queue_dropped", "controller_overflows",
                                "bus_fault_cycles")})


def random_stats(rnd):
    version = rnd.choice([1, 2, 3])
    return ps.StatsPacket(
        version=version, **(random_bus(rnd) if version >= 3 else {}),
        flags=rnd.getrandbits(16), seq=rnd.getrandbits(64), t_mono_ns=rnd.getrandbits(64),
        t_unix_ns=rnd.getrandbits(64), rate_hz=rnd.choice([1000, 4000]), interval_ms=1000,
        cycles=rnd.getrandbits(64), overruns=rnd.getrandbits(20), lost_input_frames=7,
        invalid_cycles=rnd.getrandbits(64), compute_p50_ns=rnd.getrandbits(32),
        compute_p99_ns=rnd.getrandbits(32), compute_max_ns=rnd.getrandbits(32),
        jitter_p99_ns=rnd.getrandbits(32), jitter_max_ns=rnd.getrandbits(32),
        device_id=rnd.getrandbits(8), backend=rnd.randrange(4 if version >= 3 else 3),
        model_hash=rnd.getrandbits(64),
        model_name=rnd.choice(["", "rsi-nominal", "étalonné-2026", "x" * 64, "ü" * 32]),
        jitter_histogram=tuple(rnd.getrandbits(32) for _ in range(16)))


EDGE_DOUBLES = (math.nan, -math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324,
                1.0, 1.0 + 1e-7, 1.0 + 1e-5, 0.5, math.sqrt(0.5))
EDGE_INTS = (0, 1, 0x7F, 0x80, 0xFF, 0xFFFF, 2**31, 2**32 - 1, 2**63, 2**64 - 1)


def _valid(rnd):
    return bytearray((random_pose(rnd) if rnd.random() < 0.6 else random_stats(rnd)).encode())


def _bit_flips(rnd):
    d = _valid(rnd)
    for _ in range(rnd.randint(1, 8)):
        d[rnd.randrange(len(d))] ^= 1 << rnd.randrange(8)
    return d


def _bytes_set(rnd):
    d = _valid(rnd)
    for _ in range(rnd.randint(1, 4)):
        d[rnd.randrange(len(d))] = rnd.choice((0, 0xFF, 0x7F, 0x80, rnd.getrandbits(8)))
    return d


def _doubles(rnd):
    """An f64 of the pose body (offsets 32..143 in steps of 8) set to an edge value."""
    d = bytearray(random_pose(rnd).encode())
    for _ in range(rnd.randint(1, 3)):
        offset = rnd.choice([32 + 8 * k for k in range(7)] + [96 + 8 * k for k in range(6)])
        d[offset:offset + 8] = struct.pack("<d", rnd.choice(EDGE_DOUBLES))
    return d


def _integers(rnd):
    """A header or stats integer field set to an edge value of its width."""
    d = _valid(rnd)
    offset, width = rnd.choice([(6, 2), (8, 8), (16, 8), (24, 8)] + (
        [(32, 4), (40, 8), (72, 4), (92, 1), (93, 1), (94, 2), (96, 8)]
        + ([(232, 1), (233, 1), (240, 8), (264, 8), (296, 8)] if len(d) == ps.STATS_SIZE else [])
        if d[5] == 2 else
        [(88, 1), (89, 1), (90, 1), (91, 1), (92, 4)]))
    value = rnd.choice(EDGE_INTS) & ((1 << 8 * width) - 1)
    d[offset:offset + width] = value.to_bytes(width, "little")
    return d


def _model_name(rnd):
    """Stats model-name bytes: UTF-8 fragments, stray NULs, bytes after the padding."""
    d = bytearray(random_stats(rnd).encode())
    name = rnd.choice((b"\xc3", b"\xff", b"a\0b", "é".encode() * 32, b"\0" * 63 + b"x",
                       bytes(rnd.getrandbits(8) for _ in range(rnd.randrange(65)))))
    d[104:168] = name[:64].ljust(64, b"\0")
    return d


def _truncated(rnd):
    d = _valid(rnd)
    return d[:rnd.randrange(len(d))]


def _extended(rnd):
    return _valid(rnd) + rnd.randbytes(rnd.randint(1, 64))


def _kind_swapped(rnd):
    """A valid body under the other kind's header byte, or a header with a stray version."""
    d = _valid(rnd)
    if rnd.random() < 0.5:
        d[5] = 3 - d[5] if rnd.random() < 0.8 else rnd.getrandbits(8)
    else:
        d[4] = rnd.getrandbits(8)
    return d


def _junk_with_header(rnd):
    kind = rnd.choice((1, 2))
    size = ps.POSE_SIZE if kind == 1 else ps.STATS_SIZE
    return bytearray(ps.MAGIC + bytes((ps.VERSION, kind))) + rnd.randbytes(size - 6)


def _junk(rnd):
    return bytearray(rnd.randbytes(rnd.choice((0, 1, 5, 6, rnd.randrange(300)))))


MUTATIONS = (("bit flips", _bit_flips), ("bytes set", _bytes_set), ("pose f64 edge values",
             _doubles), ("integer edge values", _integers), ("model name bytes", _model_name),
             ("truncated", _truncated), ("extended", _extended), ("kind / version swapped",
             _kind_swapped), ("junk behind a valid header", _junk_with_header), ("random junk",
             _junk))


def check(data, rx):
    """None if the decoders hold their contract on one datagram, else what went wrong."""
    data = bytes(data)
    try:
        packet = ps.decode(data)
    except ps.PacketError:
        packet = None
    except Exception as e:  # noqa: BLE001 - anything else is the finding
        return f"decode raised {type(e).__name__}: {e}"
    if packet is not None:
        try:
            again = packet.encode()
        except Exception as e:  # noqa: BLE001
            return f"accepted, but encode raised {type(e).__name__}: {e}"
        if again != data:
            return "accepted, but re-encodes to other bytes"
        if isinstance(packet, ps.PosePacket):
            numbers = (*packet.position, *packet.quaternion, *packet.linear_velocity,
                       *packet.angular_velocity)
            norm = math.sqrt(sum(c * c for c in packet.quaternion))
            if not all(math.isfinite(c) for c in numbers) or not abs(norm - 1) <= 1e-6:
                return "accepted a pose that is not finite or not of unit quaternion"
    try:
        rx.feed(data, time.time_ns())
    except Exception as e:  # noqa: BLE001
        return f"Receiver.feed raised {type(e).__name__}: {e}"
    if not 0 <= rx.link.lost <= rx.link.expected:
        return f"Receiver: lost {rx.link.lost} outside 0..expected {rx.link.expected}"
    return None


def run(cases, seed):
    """{class name: [cases, accepted, failures (list of (case, message, hex))]}."""
    rnd = random.Random(seed)
    table = {name: [0, 0, []] for name, _ in MUTATIONS}
    with ps.Receiver("127.0.0.1", 0) as rx:
        for case in range(cases):
            name, mutate = MUTATIONS[case % len(MUTATIONS)]
            data = mutate(rnd)
            accepted_before = rx.link.packets
            problem = check(data, rx)
            row = table[name]
            row[0] += 1
            row[1] += rx.link.packets - accepted_before
            if problem:
                row[2].append((case, problem, bytes(data).hex()))
    return table


def print_table(table, seed, seconds):
    print(f"seed {seed}, {sum(r[0] for r in table.values())} cases in {seconds:.1f} s")
    print(f"| {'mutation class':28} | {'cases':>8} | {'accepted':>8} | failures |")
    print(f"| {'-' * 28} | {'-' * 7}: | {'-' * 7}: | -------: |")
    for name, (cases, accepted, failures) in table.items():
        print(f"| {name:28} | {cases:8} | {accepted:8} | {len(failures):8} |")
    for name, (_, _, failures) in table.items():
        for case, problem, data in failures[:5]:
            print(f"{name}: case {case}: {problem}: {data}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=1_000_000)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    if args.cases < 1:
        ap.error(f"--cases {args.cases} is not positive")
    start = time.monotonic()
    table = run(args.cases, args.seed)
    print_table(table, args.seed, time.monotonic() - start)
    return 1 if any(r[2] for r in table.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
