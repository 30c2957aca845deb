#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""A stand-in for hcd, for tests and demos: sends pose packets on a smooth made-up
trajectory around the RSI rest pose, and a stats packet every second, at a given rate, with
scripted loss, reordering, duplicates and malformed datagrams. Python standard library only.

usage: fake_hcd.py --dest HOST:PORT [--dest ...] [--rate HZ] (--duration S | --count N)
                   [--drop SEQ,..] [--drop-every N] [--swap SEQ,..] [--duplicate SEQ,..]
                   [--garbage SEQ,..] [--invalid FROM:TO] [--bus-off FROM:TO]
                   [--start-seq N] [--device-id N] [--stream-version N] [--no-stats]
--swap S sends S+1 before S; --garbage S sends a truncated packet in S's slot after it;
--invalid sends seq FROM..TO-1 as lost poses (valid bit clear, stale input,
position and velocity zero, identity orientation); --bus-off makes the sender a CAN
backend whose bus is off for seq FROM..TO-1 (those poses with the bus-fault and stale-input
flags, the stats packets with the bus's state and counters; version 3) and restarted after.
--stream-version sends an older protocol version (1 or 2).
"""

import argparse
import math
import os
import socket
import sys
import time

# The package parakin, for its stream encoder: beside this file where cmake --install puts
# both (PREFIX/share/parakin/python), python/parakin in the source tree.
_HERE = os.path.dirname(os.path.realpath(__file__))
for _folder in (_HERE, os.path.join(_HERE, "..", "..", "python")):
    if os.path.isfile(os.path.join(_folder, "parakin", "stream.py")):
        sys.path.insert(0, _folder)
        break
from parakin import stream as ps  # noqa: E402

REST_Z_M = -2.666 * 0.0254  # rsi_rest_pose(): z = -2.666 in


def _waves(t, amplitudes, freqs):
    values = tuple(a * math.sin(2 * math.pi * f * t) for a, f in zip(amplitudes, freqs))
    rates = tuple(a * 2 * math.pi * f * math.cos(2 * math.pi * f * t)
                  for a, f in zip(amplitudes, freqs))
    return values, rates


def pose_at(seq, rate_hz, t0_mono_ns, t0_unix_ns, device_id=1, first_seq=0, valid=True,
            bus_off=False, version=ps.VERSION):
    """The pose packet of `seq`: sample time t = (seq - first_seq) / rate after t0, smooth
    and deterministic; not valid: stale input, position and velocity zero, identity
    orientation (hcd sends a unit quaternion in every pose packet); bus_off: with the
    stale-input and (version 3) bus-fault flags."""
    t = (seq - first_seq) / rate_hz
    dt_ns = round(t * 1e9)
    if not valid:
        return ps.PosePacket(flags=int(ps.PoseFlags.STALE_INPUT), seq=seq,
                             t_mono_ns=t0_mono_ns + dt_ns, t_unix_ns=t0_unix_ns + dt_ns,
                             device_id=device_id, compute_ns=900, version=version)
    (x, y, z), v = _waves(t, (0.010, 0.008, 0.004), (0.5, 0.3, 0.7))
    (phi, theta, psi), (dphi, dtheta, dpsi) = _waves(t, (0.30, 0.20, 0.10), (0.2, 0.25, 0.4))
    # world angular velocity of R = Rz(phi) Ry(theta) Rx(psi)
    omega = tuple(dphi * ez + dtheta * ey + dpsi * ex for ez, ey, ex in zip(
        (0.0, 0.0, 1.0), (-math.sin(phi), math.cos(phi), 0.0),
        (math.cos(phi) * math.cos(theta), math.sin(phi) * math.cos(theta), -math.sin(theta))))
    ambiguous = 2.0 <= t % 5.0 < 2.5
    flags = ps.PoseFlags.POSE_VALID | (ps.PoseFlags.AMBIGUOUS_MODE if ambiguous else 0)
    if bus_off:
        flags |= ps.PoseFlags.STALE_INPUT | (ps.PoseFlags.BUS_FAULT if version >= 3 else 0)
    buttons = ((1 << ps.Button.TRIGGER_IN) * (0.5 <= t % 2.0 < 1.0)
               | (1 << ps.Button.GRIP) * (t % 4.0 < 3.0))
    return ps.PosePacket(
        flags=int(flags), seq=seq, t_mono_ns=t0_mono_ns + dt_ns, t_unix_ns=t0_unix_ns + dt_ns,
        position=(x, y, REST_Z_M + z), quaternion=ps.quaternion_from_rpy((phi, theta, psi)),
        buttons=buttons, modes_found=2 if ambiguous else 1, isolated_channel=ps.NO_CHANNEL,
        device_id=device_id, compute_ns=3000 + seq % 500, linear_velocity=v,
        angular_velocity=omega, version=version)


def send_order(seqs, drop=(), swap=(), duplicate=(), garbage=()):
    """The send schedule: a list of (seq, what) with what "pose" or "garbage"."""
    drop, swap, duplicate, garbage = set(drop), set(swap), set(duplicate), set(garbage)
    seqs = [s for s in seqs if s not in drop]
    order, i = [], 0
    while i < len(seqs):
        s = seqs[i]
        if s in swap and i + 1 < len(seqs):
            group = [seqs[i + 1], s]
            i += 2
        else:
            group = [s]
            i += 1
        for g in group:
            order.append((g, "pose"))
            if g in duplicate:
                order.append((g, "pose"))
            if g in garbage:
                order.append((g, "garbage"))
    return order


class Sender:
    """Paces the schedule to absolute deadlines (time.monotonic) and sends to every dest."""

    def __init__(self, dests, rate_hz, device_id=1, stats=True, invalid=range(0),
                 bus_off=None, version=ps.VERSION):
        self.dests = dests
        self.rate_hz = rate_hz
        self.device_id = device_id
        self.stats = stats
        self.invalid = invalid
        self.bus_off = bus_off      # None: no bus (a sim backend); else the seq range it is off
        self.version = version
        self.bus_fault_cycles = 0
        family = socket.AF_INET6 if any(":" in h for h, _ in dests) else socket.AF_INET
        self.sock = socket.socket(family, socket.SOCK_DGRAM)
        if family == socket.AF_INET:
            self.sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
            self.sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        self.sent = self.sent_stats = 0
        self._late_ns = []

    def _send(self, data):
        for dest in self.dests:
            try:
                self.sock.sendto(data, dest)
            except OSError:  # nobody listening (ICMP), as hcd: keep going
                pass

    def _stats_packet(self, pose, cycles):
        late = sorted(self._late_ns) or [0]
        hist = [0] * ps.HISTOGRAM_BUCKETS
        for ns in late:
            us = ns / 1000
            hist[0 if us < 1 else min(15, int(math.log2(us)) + 1)] += 1
        self._late_ns = []
        bus = {}
        if self.bus_off is not None and self.version >= 3:
            off, after = pose.seq in self.bus_off, pose.seq >= self.bus_off.stop
            bus = dict(bus_state=ps.BusState.BUS_OFF if off else ps.BusState.ERROR_ACTIVE,
                       bus_error_frames=int(off or after) + int(after),
                       bus_offs=int(off or after), bus_restarts=int(after),
                       bus_fault_cycles=self.bus_fault_cycles)
        return ps.StatsPacket(
            flags=pose.flags, seq=pose.seq, t_mono_ns=time.monotonic_ns(),
            t_unix_ns=time.time_ns(), rate_hz=int(self.rate_hz), interval_ms=1000,
            cycles=cycles, jitter_p99_ns=min(late[int(0.99 * (len(late) - 1))], 2**32 - 1),
            jitter_max_ns=min(late[-1], 2**32 - 1), compute_p50_ns=3250, compute_p99_ns=3495,
            compute_max_ns=3499, device_id=self.device_id,
            backend=ps.Backend.SIM if self.bus_off is None else ps.Backend.SOCKETCAN,
            model_hash=0x5EED_0000_0000_0001, model_name="fake-rsi-nominal",
            jitter_histogram=tuple(hist), version=self.version, **bus)

    def run(self, order, first_seq=0):
        """Send the schedule; a seq goes out at its sample time (first_seq at once, one period
        per seq after), or at once if that has passed (a swapped or duplicated one)."""
        t0_mono, t0_unix = time.monotonic_ns(), time.time_ns()
        period_ns = 1e9 / self.rate_hz
        cycles = 0
        next_stats_ns = t0_mono + 1_000_000_000
        for seq, what in order:
            due_ns = t0_mono + round((seq - first_seq) * period_ns)
            now_ns = time.monotonic_ns()
            if due_ns > now_ns:
                time.sleep((due_ns - now_ns) / 1e9)
            if what == "pose" and seq - first_seq >= cycles:  # in order: its period's lateness
                self._late_ns.append(max(0, time.monotonic_ns() - due_ns))
            bus_off = self.bus_off is not None and seq in self.bus_off
            pose = pose_at(seq, self.rate_hz, t0_mono, t0_unix, self.device_id, first_seq,
                           valid=seq not in self.invalid, bus_off=bus_off, version=self.version)
            if what == "garbage":
                self._send(pose.encode()[:100])
                continue
            self._send(pose.encode())
            self.sent += 1
            self.bus_fault_cycles += bool(pose.flags & ps.PoseFlags.BUS_FAULT)
            cycles = max(cycles, seq - first_seq + 1)
            if self.stats and due_ns >= next_stats_ns:
                next_stats_ns += 1_000_000_000
                self._send(self._stats_packet(pose, cycles).encode())
                self.sent_stats += 1
        return self.sent


def _seq_list(text):
    try:
        return [int(x) for x in text.split(",") if x]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of seq") from None


def _seq_range(text):
    try:
        start, stop = (int(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not FROM:TO") from None
    return range(start, stop)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dest", action="append", required=True, help="HOST:PORT (repeatable)")
    ap.add_argument("--rate", type=float, default=1000.0, help="packets per second")
    ap.add_argument("--duration", type=float, default=None, help="seconds to send")
    ap.add_argument("--count", type=int, default=None, help="pose slots to send")
    ap.add_argument("--start-seq", type=int, default=0)
    ap.add_argument("--device-id", type=int, default=1)
    ap.add_argument("--drop", type=_seq_list, default=[])
    ap.add_argument("--drop-every", type=int, default=0, help="drop every Nth seq")
    ap.add_argument("--swap", type=_seq_list, default=[])
    ap.add_argument("--duplicate", type=_seq_list, default=[])
    ap.add_argument("--garbage", type=_seq_list, default=[])
    ap.add_argument("--invalid", type=_seq_range, default=range(0), metavar="FROM:TO")
    ap.add_argument("--bus-off", type=_seq_range, default=None, metavar="FROM:TO",
                    help="a CAN backend whose bus is off for these seq")
    ap.add_argument("--stream-version", type=int, default=ps.VERSION,
                    choices=range(ps.OLDEST_VERSION, ps.VERSION + 1))
    ap.add_argument("--no-stats", action="store_true")
    args = ap.parse_args(argv)
    try:
        dests = [ps.parse_host_port(d) for d in args.dest]
    except ValueError as e:
        ap.error(f"--dest: {e}")
    if not args.rate > 0 or not math.isfinite(args.rate):
        ap.error(f"--rate {args.rate} is not a positive rate")
    count = args.count if args.count is not None else round((args.duration or 2.0) * args.rate)
    seqs = range(args.start_seq, args.start_seq + count)
    drop = set(args.drop) | ({s for s in seqs if (s + 1) % args.drop_every == 0}
                             if args.drop_every > 0 else set())
    sender = Sender(dests, args.rate, args.device_id, stats=not args.no_stats,
                    invalid=args.invalid, bus_off=args.bus_off, version=args.stream_version)
    sender.run(send_order(seqs, drop, args.swap, args.duplicate, args.garbage), seqs.start)
    print(f"fake_hcd: sent {sender.sent} pose packets (seq {seqs.start}..{seqs.stop - 1}, "
          f"{len(drop)} dropped), {sender.sent_stats} stats packets", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
