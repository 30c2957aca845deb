#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Writes the seed corpus of fuzz_can_codec (test/fuzz/corpus/can_codec/) in its input
format: 4 layout bytes (flags: bit0 CAN FD, bit1 29-bit IDs, bit2 max_count 0xFFFF;
channel_count - 1; first_channel; base_id >> 3), then records `kind step ...`:
kind 0 encoded part (part, seq, 32 x u16 LE counts), 1 raw frame (u32 can_id, len, data),
2 error frame (u16 classes, 8 data bytes), 3 expiry; kind bit7 makes the time step
100 periods instead of 20 us."""
import os
import random
import struct

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "can_codec")
rng = random.Random(1)


def layout(fd=False, extended=False, count=14, first=18, base=0x180):
    return bytes([int(fd) | int(extended) << 1, count - 1, first, base >> 3])


def part(k, seq, step=10):
    counts = struct.pack("<32H", *[rng.randrange(1024, 3073) for _ in range(32)])
    return bytes([0, step, k, seq & 0xFF]) + counts


def samples(parts, seqs, drop=()):
    return b"".join(part(k, s) for s in seqs for k in range(parts) if (s, k) not in drop)


def error(classes, data1=0):
    return bytes([2, 1]) + struct.pack("<H", classes) + bytes([0, data1, 0, 0, 0, 0, 0, 0])


def raw(can_id, data, fd=False):
    return bytes([1 | (4 if fd else 0), 3]) + struct.pack("<I", can_id) + bytes([len(data)]) + bytes(data)


seeds = {
    "classic_clean": layout() + samples(5, range(60)),
    "classic_faults": layout() + samples(5, range(40), drop={(3, 1), (7, 4), (8, 0)}) + part(2, 5) + samples(5, [50, 49, 51])
    + raw(0x200, [1, 2, 3]) + raw(0x180, [0] * 6) + error(0x04, 0x01) + error(0x40) + bytes([3, 200]) + error(0x100)
    + samples(5, range(60, 70)),
    "fd_clean": layout(fd=True) + samples(1, range(280)),
    "fd_faults": layout(fd=True) + samples(1, [0, 1, 1, 3, 2, 4]) + raw(0x180, [0] * 29, fd=True) + raw(0x180, [0] * 7)
    + bytes([0x80, 100]) + part(0, 44) + error(0x40) + samples(1, range(45, 60)),
    "extended_32": layout(extended=True, count=32, first=0, base=0x7F8) + samples(11, range(20), drop={(4, 10)}),
}
os.makedirs(here, exist_ok=True)
for name, data in seeds.items():
    with open(os.path.join(here, name), "wb") as f:
        f.write(data)
