#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Receives hcd's pose stream for DURATION seconds on PORT with the Python client
(parakin.stream, docs/protocol-python.md) and prints the newest pose ten times a second
(with its position sigma, sqrt of the covariance's trace: 0 when the stream carries none).

usage: stream_receiver.py [PORT [DURATION]]   (PYTHONPATH: the folder of the package parakin,
       python/ in the source tree or PREFIX/share/parakin/python when installed; none
       after pip install)
"""
import sys
import time

from parakin import stream

port = int(sys.argv[1]) if len(sys.argv) > 1 else stream.DEFAULT_PORT
duration = float(sys.argv[2]) if len(sys.argv) > 2 else 5.0
with stream.Receiver("127.0.0.1", port) as rx:
    end = time.monotonic() + duration
    while time.monotonic() < end:
        rx.poll(0.1)
        p = rx.pose
        if p is not None:
            print("seq %d %s p %.4f %.4f %.4f m sigma %.3f mm" % (
                p.seq, "valid" if p.valid else "invalid", *p.position, 1000 * p.position_sigma))
    print("received %d lost %d" % (rx.link.poses, rx.link.lost))
    sys.exit(0 if rx.link.poses > 0 else 1)
