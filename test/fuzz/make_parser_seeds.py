#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Writes the seed corpora of the parser fuzz targets (test/fuzz/corpus/<name>/, a few files
each): json_lines (request streams), model_file (shipped models and small variants),
counts_log (CSV logs), recording (a repair byte, then a recording: fuzz_recording.cpp),
control_request (request lines), hcd_config (hcd's configuration files) and packet (a mode byte, then a datagram or fields:
fuzz_packet.cpp). Stream packets are encoded by the Python stream module.

usage: make_parser_seeds.py   (rewrites every corpus directory it makes)"""
import os
import random
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
rng = random.Random(1)


def stream_module():
    """The package parakin's stream module (standard library only)."""
    sys.path.insert(0, os.path.join(ROOT, "python"))
    from parakin import stream
    return stream


def write(corpus, seeds):
    out = os.path.join(HERE, "corpus", corpus)
    os.makedirs(out, exist_ok=True)
    for name in os.listdir(out):
        os.remove(os.path.join(out, name))
    for name, data in seeds.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data if isinstance(data, bytes) else data.encode())


def json_lines():
    return {
        "requests": '{"id": 1, "p": [0, 1.5, -2e-3]}\n{"id": "two", "q": [1, 2]}\n\n  \t\n[1, {"a": null}]\n',
        "crlf_and_errors": '{"p": [1, 2, 3]}\r\n{"p": [1, 2]}\r\n{"p": [1, 2, "x"], "id": [7]}\r\n{"p": [1e400, 0, 0]}\n',
        "not_json": '{"id": 3,\n{]\n"unterminated\ntrue false\n{"a": 1} trailing\n',
        "nesting": "[" * 64 + "]" * 64 + "\n" + "[" * 65 + "]" * 65 + "\n" + '{"a":' * 70 + "1" + "}" * 70 + "\n",
        "strings": b'{"s": "\\u00e9\\ud83d\\ude00\\"[{", "t": "\\\\"}\n"\xff"\n{"k": 1, "k": 2}\n',
        "numbers": "18446744073709551615\n-9223372036854775808\n-0.0\n1e-400\n0.1\n12345678901234567890123\n",
        "nul": '{"id": 1}\n{"id": 2}\x00{"id": 3}\n{"id": 4}\n',
        "unknown_key": '{"id": null, "p": [0, 0, 0], "extra": 1}\n{"p": {"x": 1}}\n',
    }


def model_files():
    def shipped(name):
        with open(os.path.join(ROOT, "models", name + ".yaml")) as f:
            return f.read()
    example = shipped("example")
    body = example[:example.index("T_PE:")]
    return {
        "example": example,
        "rsi_nominal": shipped("rsi-nominal"),
        "rsi_four_branch": shipped("rsi-four-branch"),
        "rotation": body + "T_PE:\n  position: [0, 0, 1]\n  rotation:\n    - [0, -1, 0]\n    - [1, 0, 0]\n"
                              "    - [0, 0, 1]\n",
        "rpy_limits": body.replace("lower: -.inf, upper: .inf}", "lower: -1.5, upper: 2}", 2).replace(
            'name: "example"', 'name: "ex\\u00e9\\t\\"q\\""') + "T_PE: {position: [0.5, 0, 0], rpy: [0.1, -0.2, 3]}\n",
        "flow": '{version: 1, name: x, unit: metre, angle_unit: radian, branches: [a, b, c]}\n',
        "errors": "version: 1\nname: 42\nunit: furlong\nangle_unit: degree\nbranches: []\nextra: [[[{}]]]\n",
        "two_documents": "version: 1\n---\nversion: 1\n",
        "stray_comma": "[a],\n",
        "anchors": "version: 1\nname: &n \"a\"\nunit: *n\nangle_unit: !!str radian\nbranches: !tag {}\n",
    }


def counts_logs():
    header = "time_s,ch18,ch19,ch20,ch21,ch22,ch23,ch24,ch25,ch26"
    rows = "\n".join(",".join([f"{k * 1e-3:.3f}"] + [str(rng.randrange(1024, 3073)) for _ in range(9)])
                     for k in range(4))
    fixture = ("ch18,ch19,ch20,ch21,ch22,ch23,ch24,ch25,ch26,ch27,x,y,z,thx,thy,thz,note\n"
               "2048.5,2000,1999.25,3000,1024,3072,2048,2048,2048,4095,0.1,-0.2,3,0,1e-3,-3.14,ok\n"
               "0,4095,1,2,3,4,5,6,7,0,0,0,0,0,0,0,\n")
    return {
        "timed": header + "\n" + rows + "\n",
        "fixture": fixture,
        "crlf_blank": (header + "\r\n" + rows.replace("\n", "\r\n\r\n") + "\r\n").replace(",", " , ", 3),
        "errors": header + "\n0,1,2,3,4,5,6,7,8,99999\n",
        "missing": "time_s,ch18,ch19\n0,1,2\n",
        "duplicate": header + ",ch18\n",
        "bad_cells": header + "\n0,,2,3,4,5,6,7,8,9\n1,nan,2,3,4,5,6,7,8,9\n2,-1,2,3,4,5,6,7,8,9\n3,1e5x,2,3,4,5,6,7,8,9\n",
        "huge_time": header + "\n-4,1,2,3,4,5,6,7,8,9\n1e10,1,2,3,4,5,6,7,8,9\n",
    }


def fnv1a64(data):
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def record(seq, t_ns, counts, status):
    body = struct.pack("<Qq32d32B", seq, t_ns, *counts, *status)
    return body + struct.pack("<Q", fnv1a64(body))


def recordings():
    header = b"PKRC" + struct.pack("<III", 1, 1000, 312)
    frames = [record(k, 1_000_000 * k, [rng.uniform(1024, 3072) if 18 <= c <= 31 else 0.0 for c in range(32)],
                     [1 if 18 <= c <= 31 else 0 for c in range(32)]) for k in range(3)]
    good = header + b"".join(frames)
    corrupt = bytearray(good)
    corrupt[16 + 312 + 20] ^= 0x40
    bad_status = header + record(9, 9, [0.0] * 32, [4] + [0] * 31)
    odd = header + record(2**64 - 1, -1, [float("nan"), float("-inf"), -0.0, 5e-324] + [0.0] * 28, [3] * 32)
    return {
        "good": b"\x00" + good,
        "torn_tail": b"\x00" + good[:-100],
        "corrupt": b"\x00" + bytes(corrupt),
        "repaired": b"\x02" + bytes(corrupt),
        "bad_status": b"\x00" + bad_status,
        "odd_values": b"\x00" + odd,
        "header_only": b"\x00" + header,
        "wrong_version": b"\x00" + b"PKRC" + struct.pack("<III", 2, 1000, 312) + frames[0],
        "repair_header": b"\x03" + b"\x00" * 16 + frames[1],
    }


def control_requests():
    seeds = {line: line for line in ["status", "reload", "clear-fault", "tare", "record-stop", "record-start"]}
    seeds.update(record_file="record-start /tmp/hcd.rec", record_no_file="record-start ", status_extra="status extra",
                 upper_case="STATUS", record_tab="record-start /tmp/a\tb", record_nul="record-start /tmp/a\0b",
                 long="x" * 100)
    return seeds


def hcd_configs():
    return {
        "sim": "backend: sim\nrate: 1000\nmodel: rsi-nominal\nfilter_window: 5\ndest: [127.0.0.1:45454]\n"
               "mount: [0, 0, 0.1, 0, 0, 0]\nsim_fault: [\"20:bias:40:1.5\"]\nsim_button: [\"0:1:0.5\"]\n",
        "ros2": "ros2:\n  enable: false\n  domain_id: 7\n  namespace: hc\n  tf: true\nnoise_counts: 0.7\n",
        "canopen": "backend: canopen\ncan_if: can0\nrate: 1000\ncanopen:\n  nmt: start          # start: hcd sends NMT start; wait: another master starts the nodes\n  sync: true          # hcd sends SYNC at the start of each cycle; false: event-driven TPDOs\n  configure: true     # at start, write by SDO: heartbeat time, transmission types, preset mappings\n  heartbeat_ms: 100   # the nodes' heartbeat producer time (0: read each node's 0x1017)\n  event_timer_ms: 0   # event mode with configure: the TPDOs' event timer\n  sdo_timeout_ms: 500\n  start_timeout_ms: 5000\n  nodes:\n    - id: 1\n      preset: cia401                       # analog input k on analog[k-1], digital input k on switches[k-1]\n      analog: [18, 19, 20, 21, 22, 23, 24, 25]\n      scale: 0.0625                        # counts = scale * value + offset\n      offset: 2048\n    - id: 2\n      preset: cia401\n      analog: [26]\n      switches: [27, 28, 29, 30, 31]\n    - id: 3                                # a module without the preset: channels one by one\n      channels:\n        - {channel: 18, object: 0x6401, sub: 1, scale: 0.0625, offset: 2048}\n        - {channel: 19, pdo: 2, byte: 2, type: i16}          # TPDO2 of node 3, bytes 2-3\n        - {channel: 27, cob_id: 0x183, byte: 0, bit: 0, scale: 4095}\n",
        "replay": "backend: replay\nreplay: run.pkrc\nreplay_rate: 500\nrecord: \"\"\nbutton_channels: [27, 28, 29, 30, 31]\n",
        "two_documents": "rate: 1000\n---\nrate: 2000\n",
        "stray_comma": "rate: 1000\n,\n",
        "line_break_in_yaml_message": b"rate: 1000\n---\nrate: 20\x1a\x00\n",  # yaml-cpp quotes the '\n'
        "map_as_key": "canopen:\n  nodes:\n    - id: 3\n      channels:\n        - {channel: 19, type16 }:  i\n",
    }


def packets():
    ps = stream_module()
    pose2 = ps.PosePacket(flags=0x1F, seq=12345, t_mono_ns=10**9, t_unix_ns=1_700_000_000 * 10**9,
                          position=(0.1, -0.2, 0.3), quaternion=(0.5, 0.5, 0.5, 0.5), buttons=0x11, modes_found=2,
                          isolated_channel=21, device_id=1, compute_ns=42_000, linear_velocity=(1.0, 0, 0),
                          angular_velocity=(0, 0, -1.0),
                          covariance=tuple(1e-6 * (r == c) + 1e-8 * (r + c) for r in range(6) for c in range(6)))
    pose1 = ps.PosePacket(seq=7, t_mono_ns=5, version=1)
    stats = ps.StatsPacket(seq=99, rate_hz=1000, interval_ms=1000, cycles=10**6, overruns=3, device_id=2, backend=1,
                           model_hash=0x0123456789ABCDEF, model_name="rsi-nominal",
                           jitter_histogram=tuple(range(16)))

    def client_run(poses):
        return b"\x03" + b"".join(struct.pack("<QQBB", seq, t, flags, buttons) for seq, t, flags, buttons in poses)
    return {
        "pose_v2": b"\x00" + pose2.encode(),
        "pose_v1": b"\x00" + pose1.encode(),
        "stats": b"\x00" + stats.encode(),
        "junk": b"\x00" + bytes(rng.getrandbits(8) for _ in range(40)),
        "pose_fields": b"\x01" + bytes(rng.getrandbits(8) for _ in range(400)),
        "stats_fields": b"\x02" + bytes(rng.getrandbits(8) for _ in range(240)),
        "client_run": client_run([(10, 10_000, 1, 0), (11, 11_000, 1, 1), (15, 15_000, 1, 0), (13, 13_000, 1, 0),
                                  (0, 20_000, 0, 16), (1, 21_000, 1, 16), (100_000, 100_021_000, 1, 0),
                                  (2**64 - 1, 0, 1, 0)]),
    }


if __name__ == "__main__":
    write("json_lines", json_lines())
    write("model_file", model_files())
    write("counts_log", counts_logs())
    write("recording", recordings())
    write("control_request", control_requests())
    write("hcd_config", hcd_configs())
    write("packet", packets())
