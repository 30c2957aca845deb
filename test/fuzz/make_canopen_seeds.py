#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Writes the seed corpus of fuzz_canopen (test/fuzz/corpus/canopen): candump -l lines
(byte 0 even) and CANopen frame streams (byte 0 odd; bit 1: SYNC mode) in the record format
fuzz_canopen.cpp reads: choice byte (bits 0-4 the COB-ID's index in its table, bit 5: take
a sample after the frame), length byte, data, time step byte."""
import os
import struct

IDS = [0x000, 0x080, 0x081, 0x082, 0x181, 0x182, 0x281, 0x282, 0x381, 0x382, 0x481, 0x581, 0x582, 0x701, 0x702,
       0x703, 0x7FF]
out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "canopen")
os.makedirs(out, exist_ok=True)


def record(cob, data, step=10, sample=False):
    choice = IDS.index(cob) | (0x20 if sample else 0)
    return bytes([choice, len(data)]) + bytes(data) + bytes([step])


def stream(sync):
    b = bytes([1 | (2 if sync else 0)])
    b += record(0x701, [0x05]) + record(0x702, [0x05])
    for s in range(6):
        b += record(0x080, [], sample=True)
        b += record(0x281, struct.pack("<4h", 100 * s, -100, 32767, -32768))
        b += record(0x381, struct.pack("<4h", 1, 2, 3, 4))
        b += record(0x182, [s & 0x1F])
        b += record(0x282, struct.pack("<h", -s))
    b += record(0x081, [0x10, 0x32, 0x05, 1, 2, 3, 4, 5])
    b += record(0x701, [0x04]) + record(0x582, [0x80, 0x17, 0x10, 0, 2, 0, 1, 6])
    return b


seeds = {
    "stream_sync": stream(True),
    "stream_event": stream(False),
    "line_classic": b"\x00(1436509052.249713) vcan0 180#2A00080004FF0F",
    "line_extended": b"\x00(0000000001.000000) can0 1ABCDEF0#0102",
    "line_fd": b"\x00(1.500000) can1 180##1" + b"AB" * 32,
    "line_error": b"\x00(1.5) can0 20000040#0000000000000000",
    "line_remote": b"\x00(1.5) can0 123#R4 T",
    "line_late": b"\x00(14365049052.249713) vcan0 180#2A",
}
for name, data in seeds.items():
    with open(os.path.join(out, name), "wb") as f:
        f.write(data)
