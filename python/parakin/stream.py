# SPDX-License-Identifier: BSD-3-Clause
"""Client side of the hcd pose stream (docs/protocol-python.md), Python standard library only.

Packets: decode() / PosePacket.encode() / StatsPacket.encode(), strict (a wrong magic,
version, kind, length or padding, a position or velocity that is not finite, or a quaternion
that is not a unit one raises PacketError naming the field). Receiving: Receiver,
shaped like a haptic device API (position(), orientation(), button(i), status(), velocity())
plus the link figures a teleoperation client needs (loss, reordering, duplicates, jitter).

Units and frames are those of the wire: metres, radians, seconds as nanosecond integers,
right-handed world frame (ROS REP 103). Orientation is the unit quaternion (w, x, y, z) of
the platform frame in the world frame; rpy is (phi_z, theta_y, psi_x) with
R = Rz(phi_z) Ry(theta_y) Rx(psi_x), the convention of the parakin library and tool.
"""

import enum
import errno
import ipaddress
import math
import select
import socket
import struct
import sys
import time
from dataclasses import dataclass, field, fields

MAGIC = b"PKHC"
VERSION = 3          # the newest protocol version: the CAN bus in the stats packet, the bus-fault flag
OLDEST_VERSION = 1   # decode() reads every version from this one
KIND_POSE = 1
KIND_STATS = 2
DEFAULT_PORT = 45454
NO_CHANNEL = 255  # isolated channel: none
HISTOGRAM_BUCKETS = 16
QUATERNION_NORM_TOLERANCE = 1e-6  # a pose's | |q| - 1 | above this is malformed


class PoseFlags(enum.IntFlag):
    """Bits of the u16 flags field; bits 10..15 are reserved (kept, named "bitN"), bit 9 is
    defined from version 3."""

    POSE_VALID = 1 << 0
    DEGRADED = 1 << 1
    FAULT_DETECTED = 1 << 2
    AMBIGUOUS_MODE = 1 << 3
    NEAR_UNCERTAINTY = 1 << 4
    OVERRUN = 1 << 5
    STALE_INPUT = 1 << 6
    MODEL_RELOADED = 1 << 7
    POSE_FROZEN = 1 << 8        # deadman (grip) released: the pose is held
    BUS_FAULT = 1 << 9          # version 3: the CAN bus is error-passive or bus-off, or it went
    #                             bus-off or dropped frames since the previous cycle


class Button(enum.IntEnum):
    """Bit numbers of the buttons byte (thesis Table D.1 switches)."""

    TRIGGER_IN = 0
    TRIGGER_OUT = 1
    THUMB_RIGHT = 2
    THUMB_LEFT = 3
    GRIP = 4


class Backend(enum.IntEnum):
    SIM = 0
    SOCKETCAN = 1
    REPLAY = 2
    CANOPEN = 3      # version 3 (a canopen hcd reports SOCKETCAN in versions 1 and 2)


class BusState(enum.IntEnum):
    """The stats packet's bus state (version 3): the CAN controller's error state."""

    NONE = 0           # no bus (sim, replay), or a version 1 or 2 packet
    ERROR_ACTIVE = 1
    ERROR_WARNING = 2
    ERROR_PASSIVE = 3
    BUS_OFF = 4

    @property
    def label(self):
        """"none", "error-active", "error-warning", "error-passive", "bus-off"."""
        return self.name.lower().replace("_", "-")


_FLAG_NAMES = {f.value.bit_length() - 1: f.name.lower() for f in PoseFlags}


def flag_names(flags):
    """Names of the set bits of a flags value, lowest bit first ("pose_valid", ..., "bit9")."""
    return tuple(_FLAG_NAMES.get(bit, f"bit{bit}") for bit in range(16) if flags >> bit & 1)


class PacketError(ValueError):
    """A datagram that is not a valid packet; the message names the offending field."""


# --- layout ---------------------------------------------------------------------------------
# One table per packet part: (field name, struct code). Integers are range-checked on encode;
# a count > 1 is a tuple field.

_HEADER = (("magic", "4s"), ("version", "B"), ("kind", "B"), ("flags", "H"), ("seq", "Q"),
           ("t_mono_ns", "Q"), ("t_unix_ns", "Q"))
_POSE = (("position", "3d"), ("quaternion", "4d"), ("buttons", "B"), ("modes_found", "B"),
         ("isolated_channel", "B"), ("device_id", "B"), ("compute_ns", "I"),
         ("linear_velocity", "3d"), ("angular_velocity", "3d"))
_STATS = (("rate_hz", "I"), ("interval_ms", "I"), ("cycles", "Q"), ("overruns", "Q"),
          ("lost_input_frames", "Q"), ("invalid_cycles", "Q"), ("compute_p50_ns", "I"),
          ("compute_p99_ns", "I"), ("compute_max_ns", "I"), ("jitter_p99_ns", "I"),
          ("jitter_max_ns", "I"), ("device_id", "B"), ("backend", "B"), ("reserved", "H"),
          ("model_hash", "Q"), ("model_name", "64s"), ("jitter_histogram", "16I"))
_STATS_BUS = (("bus_state", "B"), ("bus_reserved", "7s"), ("bus_error_frames", "Q"),  # version 3
              ("bus_warnings", "Q"), ("bus_passives", "Q"), ("bus_offs", "Q"), ("bus_restarts", "Q"),
              ("rx_queue_dropped", "Q"), ("controller_overflows", "Q"), ("bus_fault_cycles", "Q"))
_BUS_FIELDS = tuple(name for name, _ in _STATS_BUS if name != "bus_reserved")
_INT_BITS = {"B": 8, "H": 16, "I": 32, "Q": 64}


class _Layout:
    def __init__(self, table):
        self.table = [(name, int(code[:-1] or 1), code[-1]) for name, code in table]
        self.struct = struct.Struct("<" + "".join(code for _, code in table))
        self.size = self.struct.size

    def pack(self, kind, values):
        flat = []
        for name, count, code in self.table:
            value = values[name]
            items = [value] if count == 1 or code == "s" else list(value)
            if code != "s" and len(items) != count:
                raise ValueError(f"{kind} packet: {name} needs {count} values, got {len(items)}")
            for item in items:
                if code in _INT_BITS:
                    if not isinstance(item, int) or not 0 <= item < 1 << _INT_BITS[code]:
                        raise ValueError(f"{kind} packet: {name} {item!r} is not a "
                                         f"u{_INT_BITS[code]}")
                elif code == "d" and not isinstance(item, (int, float)):
                    raise ValueError(f"{kind} packet: {name} {item!r} is not a number")
            flat.extend(items)
        return self.struct.pack(*flat)

    def unpack(self, data, offset):
        flat = self.struct.unpack_from(data, offset)
        out, i = {}, 0
        for name, count, code in self.table:
            if count == 1 or code == "s":
                out[name] = flat[i]
                i += 1
            else:
                out[name] = tuple(flat[i:i + count])
                i += count
        return out


_COVARIANCE = (("covariance_upper", "21d"),)  # version 2: the upper triangle, row by row
_HEADER_LAYOUT = _Layout(_HEADER)
_POSE_LAYOUT = _Layout(_POSE)
_POSE_LAYOUT_V2 = _Layout(_POSE + _COVARIANCE)
_STATS_LAYOUT = _Layout(_STATS)
_STATS_LAYOUT_V3 = _Layout(_STATS + _STATS_BUS)
POSE_SIZE_V1 = _HEADER_LAYOUT.size + _POSE_LAYOUT.size     # 144
POSE_SIZE = _HEADER_LAYOUT.size + _POSE_LAYOUT_V2.size     # 312, versions 2 and 3
STATS_SIZE_V1 = _HEADER_LAYOUT.size + _STATS_LAYOUT.size   # 232, versions 1 and 2
STATS_SIZE = _HEADER_LAYOUT.size + _STATS_LAYOUT_V3.size   # 304, version 3
_UPPER = tuple((r, c) for r in range(6) for c in range(r, 6))  # the wire's covariance entries
_POSE_OFFSETS = {"position": 32, "quaternion": 56, "linear_velocity": 96,
                 "angular_velocity": 120, "covariance": 144}


def pose_problem(values):
    """Why a pose's numbers cannot be a pose (a non-finite position or velocity, a quaternion
    not of unit norm), naming the field and its offset; None when they can."""
    for name in ("position", "linear_velocity", "angular_velocity", "quaternion", "covariance"):
        bad = [c for c in values.get(name, ()) if not math.isfinite(c)]
        if bad:
            return f"{name} at offset {_POSE_OFFSETS[name]}: {bad[0]!r} is not finite"
    norm = math.sqrt(sum(c * c for c in values["quaternion"]))
    if not abs(norm - 1.0) <= QUATERNION_NORM_TOLERANCE:
        return (f"quaternion at offset 56: norm {norm:.9g} is not 1 (within "
                f"{QUATERNION_NORM_TOLERANCE:g})")
    return None


class _Packet:
    KIND = 0
    NAME = ""
    LAYOUT = None

    def encode(self):
        """The datagram bytes in the packet's version; ValueError naming the field if a value
        does not fit."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        if values["version"] not in range(OLDEST_VERSION, VERSION + 1):
            raise ValueError(f"{self.NAME} packet: version {values['version']!r} is not "
                             f"{OLDEST_VERSION}..{VERSION}")
        values.update(magic=MAGIC, kind=self.KIND)
        self._encode_fields(values)
        packed = (_HEADER_LAYOUT.pack(self.NAME, values) +
                  self._layout(values["version"]).pack(self.NAME, values))
        problem = self._problem(values)
        if problem:
            raise ValueError(f"{self.NAME} packet: {problem}")
        return packed

    def _encode_fields(self, values):
        pass

    @classmethod
    def _layout(cls, version):
        return cls.LAYOUT

    def _problem(self, values):
        return None

    @property
    def flag_names(self):
        return flag_names(self.flags)


@dataclass(frozen=True)
class PosePacket(_Packet):
    """Kind 1, 312 bytes (versions 2 and 3) or 144 (version 1): one loop cycle's pose (valid
    or not, see flags) and, from version 2, its covariance."""

    KIND = KIND_POSE
    NAME = "pose"
    LAYOUT = _POSE_LAYOUT_V2

    flags: int = 0
    seq: int = 0
    t_mono_ns: int = 0          # sample time, daemon's CLOCK_MONOTONIC
    t_unix_ns: int = 0          # same instant, CLOCK_REALTIME
    position: tuple = (0.0, 0.0, 0.0)           # m, world frame
    quaternion: tuple = (1.0, 0.0, 0.0, 0.0)    # w, x, y, z
    buttons: int = 0
    modes_found: int = 0        # assembly modes found by the FDP
    isolated_channel: int = NO_CHANNEL  # A/D channel isolated by the monitor, 255 none
    device_id: int = 0
    compute_ns: int = 0
    linear_velocity: tuple = (0.0, 0.0, 0.0)    # m/s, world frame
    angular_velocity: tuple = (0.0, 0.0, 0.0)   # rad/s, world frame
    # Row-major 6x6 of (x, y, z, rotation about world x, y, z): m², m·rad, rad², as ROS
    # PoseWithCovariance; all zero: unknown (always in version 1).
    covariance: tuple = (0.0,) * 36
    version: int = VERSION

    @classmethod
    def _layout(cls, version):
        return _POSE_LAYOUT_V2 if version >= 2 else _POSE_LAYOUT

    def _encode_fields(self, values):
        if len(self.covariance) != 36:
            raise ValueError(f"pose packet: covariance needs 36 values, got {len(self.covariance)}")
        values["covariance_upper"] = tuple(self.covariance[6 * r + c] for r, c in _UPPER)

    def _problem(self, values):
        return pose_problem(values)

    @property
    def position_sigma(self):
        """sqrt of the position covariance's trace, m; 0 when unknown."""
        return math.sqrt(max(0.0, self.covariance[0] + self.covariance[7] + self.covariance[14]))

    @property
    def valid(self):
        return bool(self.flags & PoseFlags.POSE_VALID)

    def button(self, i):
        return bool(self.buttons >> int(i) & 1)


@dataclass(frozen=True)
class StatsPacket(_Packet):
    """Kind 2, 304 bytes (version 3) or 232 (versions 1 and 2): the daemon's statistics,
    once a second (flags/seq: latest pose); from version 3 with the CAN bus."""

    KIND = KIND_STATS
    NAME = "stats"
    LAYOUT = _STATS_LAYOUT

    flags: int = 0
    seq: int = 0
    t_mono_ns: int = 0
    t_unix_ns: int = 0
    rate_hz: int = 0
    interval_ms: int = 0
    cycles: int = 0             # totals since the daemon started
    overruns: int = 0
    lost_input_frames: int = 0
    invalid_cycles: int = 0
    compute_p50_ns: int = 0     # over the interval
    compute_p99_ns: int = 0
    compute_max_ns: int = 0
    jitter_p99_ns: int = 0
    jitter_max_ns: int = 0
    device_id: int = 0
    backend: int = Backend.SIM
    model_hash: int = 0
    model_name: str = ""
    # bucket 0: |jitter| < 1 us; k = 1..14: 2^(k-1) <= |jitter| < 2^k us; 15: >= 16384 us
    jitter_histogram: tuple = (0,) * HISTOGRAM_BUCKETS
    # version 3: the CAN bus, totals since start (all zero, state NONE, without a bus and in
    # versions 1 and 2)
    bus_state: int = BusState.NONE
    bus_error_frames: int = 0       # kernel CAN error frames
    bus_warnings: int = 0           # entries into error-warning
    bus_passives: int = 0           # entries into error-passive
    bus_offs: int = 0               # bus-off events
    bus_restarts: int = 0           # controller restarts after bus-off
    rx_queue_dropped: int = 0       # frames dropped on the full socket receive queue (SO_RXQ_OVFL)
    controller_overflows: int = 0   # controller RX/TX buffer overflows
    bus_fault_cycles: int = 0       # pose packets sent with the bus-fault flag
    reserved: int = field(default=0, repr=False)
    bus_reserved: bytes = field(default=bytes(7), repr=False)
    version: int = VERSION

    @classmethod
    def _layout(cls, version):
        return _STATS_LAYOUT_V3 if version >= 3 else _STATS_LAYOUT

    def _encode_fields(self, values):
        name = self.model_name.encode("utf-8")
        if len(name) > 64 or b"\0" in name:
            raise ValueError(f"stats packet: model_name {self.model_name!r} is longer than 64 "
                             "UTF-8 bytes or holds a NUL")
        values["model_name"] = name
        values["backend"] = int(self.backend)
        if self.bus_state not in BusState.__members__.values():
            raise ValueError(f"stats packet: bus_state {self.bus_state!r} is not 0..4")
        values["bus_state"] = int(self.bus_state)
        if self.version < 3:
            carried = [n for n in _BUS_FIELDS if getattr(self, n)]
            if carried:
                raise ValueError(f"stats packet: {carried[0]} {getattr(self, carried[0])!r} needs "
                                 f"version 3 (version {self.version} has no bus fields)")
        if not isinstance(self.bus_reserved, bytes) or len(self.bus_reserved) != 7:
            raise ValueError(f"stats packet: bus_reserved {self.bus_reserved!r} is not 7 bytes")

    @property
    def bus_state_label(self):
        """"none", "error-active", "error-warning", "error-passive", "bus-off"."""
        return BusState(self.bus_state).label


def decode(data):
    """PosePacket or StatsPacket from one datagram (bytes-like). Raises PacketError."""
    data = memoryview(data)
    if len(data) < 6:
        raise PacketError(f"length {len(data)} bytes: shorter than the header's magic, "
                          "version and kind (6)")
    if bytes(data[0:4]) != MAGIC:
        raise PacketError(f"magic {bytes(data[0:4])!r} at offset 0, expected {MAGIC!r}")
    version = data[4]
    if not OLDEST_VERSION <= version <= VERSION:
        raise PacketError(f"version {version} at offset 4, expected {OLDEST_VERSION}..{VERSION}")
    kind = data[5]
    if kind == KIND_POSE:
        cls, size = PosePacket, POSE_SIZE if version >= 2 else POSE_SIZE_V1
    elif kind == KIND_STATS:
        cls, size = StatsPacket, STATS_SIZE if version >= 3 else STATS_SIZE_V1
    else:
        raise PacketError(f"kind {kind} at offset 5, expected {KIND_POSE} (pose) or "
                          f"{KIND_STATS} (stats)")
    if len(data) != size:
        raise PacketError(f"length {len(data)} bytes for a {cls.NAME} packet (kind {kind}, "
                          f"version {version}), expected {size}")
    values = _HEADER_LAYOUT.unpack(data, 0)
    values.update(cls._layout(version).unpack(data, _HEADER_LAYOUT.size))
    del values["magic"], values["kind"]
    if cls is PosePacket:
        covariance = [0.0] * 36
        for (r, c), x in zip(_UPPER, values.pop("covariance_upper", ())):
            covariance[6 * r + c] = covariance[6 * c + r] = x
        values["covariance"] = tuple(covariance)
        problem = pose_problem(values)
        if problem:
            raise PacketError(problem)
    if cls is StatsPacket:
        raw = values["model_name"]
        text = raw.split(b"\0", 1)[0]
        if raw[len(text):].strip(b"\0"):
            raise PacketError("model_name at offset 104: bytes after the first NUL are not "
                              "all NUL")
        try:
            values["model_name"] = text.decode("utf-8")
        except UnicodeDecodeError as e:
            raise PacketError(f"model_name at offset 104: not UTF-8 ({e.reason} at byte "
                              f"{e.start})") from None
        state = values.get("bus_state", BusState.NONE)
        if state not in BusState.__members__.values():
            raise PacketError(f"bus_state at offset 232: {state} is not 0..4")
        values["bus_state"] = BusState(state)
    return cls(**values)


def decode_pose(data):
    """PosePacket from one datagram; PacketError for anything else, a stats packet included."""
    packet = decode(data)
    if not isinstance(packet, PosePacket):
        raise PacketError(f"kind {KIND_STATS} (stats) at offset 5, expected {KIND_POSE} (pose)")
    return packet


# --- orientation ----------------------------------------------------------------------------

def rotation_from_quaternion(q):
    """3x3 rotation matrix (tuple of rows) of a quaternion (w, x, y, z), normalised first."""
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n == 0.0:
        raise ValueError("quaternion (0, 0, 0, 0) has no rotation")
    w, x, y, z = w / n, x / n, y / n, z / n
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def rpy_from_rotation(R):
    """(phi_z, theta_y, psi_x) with R = Rz Ry Rx, theta_y in [-pi/2, pi/2]; at gimbal lock
    psi_x = 0 (as parakin::rpy_from_rotation)."""
    cy = math.hypot(R[0][0], R[1][0])
    if cy > 1e-12:
        return (math.atan2(R[1][0], R[0][0]), math.atan2(-R[2][0], cy),
                math.atan2(R[2][1], R[2][2]))
    return (math.atan2(-R[0][1], R[1][1]), math.atan2(-R[2][0], cy), 0.0)


def quaternion_from_rpy(rpy):
    """Unit quaternion (w, x, y, z), w >= 0, of R = Rz(phi_z) Ry(theta_y) Rx(psi_x)."""
    phi, theta, psi = rpy
    cz, sz = math.cos(phi / 2), math.sin(phi / 2)
    cy, sy = math.cos(theta / 2), math.sin(theta / 2)
    cx, sx = math.cos(psi / 2), math.sin(psi / 2)
    q = (cz * cy * cx + sz * sy * sx, cz * cy * sx - sz * sy * cx,
         cz * sy * cx + sz * cy * sx, sz * cy * cx - cz * sy * sx)
    return tuple(-c for c in q) if q[0] < 0 else q


# --- link statistics ------------------------------------------------------------------------

def percentile(values, p):
    """The p-th percentile (0..100, nearest rank) of a sequence; None when empty."""
    if not values:
        return None
    ordered = sorted(values)
    rank = max(1, math.ceil(p / 100.0 * len(ordered)))
    return ordered[rank - 1]


@dataclass
class LinkStats:
    """What the receiver saw of the stream. Loss counts sequence numbers never received
    between the first and the highest one seen (a loss at the very end is not visible);
    a late packet within the window turns a counted loss back into a reordering."""

    packets: int = 0            # datagrams that decoded (pose + stats), duplicates included
    poses: int = 0
    stats: int = 0
    lost: int = 0
    reordered: int = 0          # arrived after a higher seq, not seen before
    duplicates: int = 0
    restarts: int = 0           # new runs: a restarted daemon, a seq far ahead (SequenceTracker)
    malformed: int = 0
    other_device: int = 0       # filtered out by device_id
    last_error: str = ""
    expected: int = 0           # sequence numbers spanned, over all runs

    @property
    def loss_ratio(self):
        return self.lost / self.expected if self.expected else 0.0


class SequenceTracker:
    """Loss / reordering / duplicate accounting over the pose sequence numbers, with a
    bounded window (bitmap) of recently seen numbers. A new run, counted in `restarts`,
    starts at a seq at or below the highest one whose sample time is newer than the highest
    one's, at a jump back beyond the window (a restarted daemon), and at a jump ahead beyond
    the window whose sample time does not fit the run's sample spacing (a forged or corrupt
    seq: the run after it re-synchronises the same way, so it costs no loss)."""

    SPACING_TOLERANCE = 0.25    # a far jump ahead is a gap if its sample time fits within this

    def __init__(self, stats, window=4096):
        self.s = stats
        self.window = window
        self.seen = bytearray(window)
        self.first = self.highest = self.first_t = self.highest_t = None
        self.expected_closed = 0    # sequence numbers spanned by earlier runs

    def _gap_fits(self, seq, t_mono_ns):
        """A jump ahead of the window is a gap of lost packets: its sample time is about
        the run's sample spacing times the jump."""
        if self.highest == self.first:
            return False
        spacing = (self.highest_t - self.first_t) / (self.highest - self.first)
        expected = spacing * (seq - self.highest)
        return expected > 0 and (abs(t_mono_ns - self.highest_t - expected)
                                 <= self.SPACING_TOLERANCE * expected)

    def add(self, seq, t_mono_ns):
        """Account one pose; returns "new" (the highest so far, in the run), "restart" (the
        first of a new run), "reordered" or "duplicate"."""
        s, w = self.s, self.window
        if self.first is None:
            kind = "new"
        elif seq + w <= self.highest or (seq <= self.highest and t_mono_ns > self.highest_t) \
                or (seq >= self.highest + w and not self._gap_fits(seq, t_mono_ns)):
            s.restarts += 1
            self.expected_closed = s.expected
            kind = "restart"
        elif seq > self.highest:
            if seq - self.highest >= w:
                self.seen = bytearray(w)
            else:
                for n in range(self.highest + 1, seq):
                    self.seen[n % w] = 0
            s.lost += seq - self.highest - 1
            kind = "ahead"
        elif self.seen[seq % w]:
            s.duplicates += 1
            return "duplicate"
        else:
            s.reordered += 1
            if seq < self.first:  # late, and older than the first one seen
                s.lost += self.first - seq - 1
                self.first, self.first_t = seq, t_mono_ns
            else:
                s.lost -= 1
            kind = "reordered"
        if kind in ("new", "restart"):
            self.seen = bytearray(w)
            self.first, self.first_t = seq, t_mono_ns
        if kind != "reordered":
            self.highest, self.highest_t = seq, t_mono_ns
        self.seen[seq % w] = 1
        s.expected = self.expected_closed + self.highest - self.first + 1
        return "new" if kind == "ahead" else kind


class _Window:
    """The last `size` samples of a figure, for percentiles."""

    def __init__(self, size):
        self.size = size
        self.values = []
        self.next = 0
        self.max = None

    def add(self, v):
        if len(self.values) < self.size:
            self.values.append(v)
        else:
            self.values[self.next] = v
            self.next = (self.next + 1) % self.size
        self.max = v if self.max is None else max(self.max, v)

    def p(self, q):
        return percentile(self.values, q)


# Kernel receive timestamps (CLOCK_REALTIME); Python does not export the constant.
_SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35 if sys.platform == "linux" else None)
_TIMESPEC = struct.Struct("@qq")


def parse_host_port(text, default_port=None):
    """(host, port) from "HOST:PORT", "[V6]:PORT", ":PORT" or "HOST" (with default_port).
    ValueError naming the text."""
    host, sep, port = text.rpartition(":")
    if not sep or (host and host.count(":") and not host.startswith("[")):
        host, port = text, None
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    if port is None:
        if default_port is None:
            raise ValueError(f"{text!r} is not HOST:PORT")
        port = default_port
    else:
        if not port.isdigit() or not 0 <= int(port) <= 65535:
            raise ValueError(f"{text!r}: port {port!r} is not 0..65535")
        port = int(port)
    return host or "0.0.0.0", port


class Receiver:
    """Receives hcd's pose and stats packets on a UDP port.

    Receiver("127.0.0.1", 45454) binds that address; a multicast host (224.0.0.0/4 or
    ff00::/8) is joined on `interface` (an IPv4 address or an IPv6 interface name; default:
    any). `on_pose(packet)`, if given, is called for every pose that becomes the latest
    (not for late or duplicate ones), so a client misses none. poll(timeout) reads every datagram
    waiting (blocking at most `timeout` seconds for the first one) and updates the latest
    pose, the latest stats packet and the link figures. Not thread-safe; never blocks
    beyond the timeout. Close with close() or use as a context manager.
    """

    def __init__(self, host="127.0.0.1", port=DEFAULT_PORT, *, interface=None, device_id=None,
                 window=10000, rcvbuf=4 << 20, on_pose=None):
        family, _, _, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)[0]
        self.sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self._set_rcvbuf(rcvbuf)
            self.multicast = ipaddress.ip_address(address[0]).is_multicast
            self.sock.bind(address)
            if self.multicast:
                self._join(family, address[0], interface)
            self.sock.setblocking(False)
            self.kernel_stamps = False
            if _SO_TIMESTAMPNS is not None:
                try:
                    self.sock.setsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS, 1)
                    self.kernel_stamps = True
                except OSError:
                    pass
        except BaseException:
            self.sock.close()
            raise
        self.address = self.sock.getsockname()[:2]
        self.device_id = device_id
        self.on_pose = on_pose    # called with each pose that becomes the latest, in order
        self.link = LinkStats()
        self._seq = SequenceTracker(self.link)
        self.pose = None          # latest PosePacket (highest seq), None before the first
        self.last_stats = None    # latest StatsPacket
        self.pose_arrival_ns = None   # arrival of self.pose, CLOCK_REALTIME
        self._prev = None             # (seq, arrival_ns, t_mono_ns) of the previous in-order pose
        self.jitter_ns = _Window(window)
        self.latency_ns = _Window(window)

    def _set_rcvbuf(self, size):
        force = getattr(socket, "SO_RCVBUFFORCE", None)
        try:
            self.sock.setsockopt(socket.SOL_SOCKET, force if force else socket.SO_RCVBUF, size)
        except OSError:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, size)

    def _join(self, family, group, interface):
        if family == socket.AF_INET:
            mreq = socket.inet_aton(group) + socket.inet_aton(interface or "0.0.0.0")
            self.sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
        else:
            index = socket.if_nametoindex(interface) if interface else 0
            mreq = socket.inet_pton(socket.AF_INET6, group) + struct.pack("@I", index)
            self.sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_JOIN_GROUP, mreq)

    def close(self):
        self.sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def fileno(self):
        return self.sock.fileno()

    def _recv(self):
        if self.kernel_stamps:
            data, ancdata, _, _ = self.sock.recvmsg(2048, socket.CMSG_SPACE(_TIMESPEC.size))
            for level, kind, cdata in ancdata:
                if level == socket.SOL_SOCKET and kind == _SO_TIMESTAMPNS:
                    sec, nsec = _TIMESPEC.unpack_from(cdata)
                    return data, sec * 1_000_000_000 + nsec
            return data, time.time_ns()
        return self.sock.recv(2048), time.time_ns()

    def poll(self, timeout=0.0):
        """Read every waiting datagram; wait up to `timeout` s (None: forever) for the first.
        Returns the decoded packets in arrival order (malformed ones are counted in
        link.malformed with link.last_error, not raised)."""
        if timeout != 0.0:
            ready, _, _ = select.select([self.sock], [], [], timeout)
            if not ready:
                return []
        packets = []
        while True:
            try:
                data, arrival_ns = self._recv()
            except (BlockingIOError, InterruptedError):
                break
            except OSError as e:  # ICMP errors from an earlier send; keep receiving
                if e.errno in (errno.ECONNREFUSED, errno.EHOSTUNREACH, errno.ENETUNREACH):
                    continue
                raise
            packet = self.feed(data, arrival_ns)
            if packet is not None:
                packets.append(packet)
        return packets

    def feed(self, data, arrival_ns):
        """Account one datagram received at arrival_ns (CLOCK_REALTIME); the packet or None."""
        try:
            packet = decode(data)
        except PacketError as e:
            self.link.malformed += 1
            self.link.last_error = str(e)
            return None
        if self.device_id is not None and packet.device_id != self.device_id:
            self.link.other_device += 1
            return None
        self.link.packets += 1
        if isinstance(packet, StatsPacket):
            self.link.stats += 1
            self.last_stats = packet
            return packet
        self.link.poses += 1
        kind = self._seq.add(packet.seq, packet.t_mono_ns)
        if kind in ("new", "restart"):
            prev = self._prev
            if prev is not None and kind == "new":
                # inter-arrival minus sample spacing of the same two packets (RFC 3550 D)
                self.jitter_ns.add(abs((arrival_ns - prev[1]) - (packet.t_mono_ns - prev[2])))
            self._prev = (packet.seq, arrival_ns, packet.t_mono_ns)
            self.pose = packet
            self.pose_arrival_ns = arrival_ns
            self.latency_ns.add(arrival_ns - packet.t_unix_ns)
            if self.on_pose is not None:
                self.on_pose(packet)
        return packet

    # --- haptics-style accessors (the latest pose; LookupError before the first) -------

    def _latest(self):
        if self.pose is None:
            raise LookupError("no pose packet received yet")
        return self.pose

    def position(self):
        """(x, y, z) in metres, world frame."""
        return self._latest().position

    def orientation(self):
        """Unit quaternion (w, x, y, z) of the platform in the world frame."""
        return self._latest().quaternion

    def rotation(self):
        """3x3 rotation matrix (rows) of orientation()."""
        return rotation_from_quaternion(self.orientation())

    def rpy(self):
        """(phi_z, theta_y, psi_x) in radians, R = Rz Ry Rx."""
        return rpy_from_rotation(self.rotation())

    def velocity(self):
        """((vx, vy, vz) m/s, (wx, wy, wz) rad/s), world frame."""
        p = self._latest()
        return p.linear_velocity, p.angular_velocity

    def button(self, i):
        """State of button bit i (Button.TRIGGER_IN .. Button.GRIP)."""
        return self._latest().button(i)

    def buttons(self):
        return self._latest().buttons

    def status(self):
        """Status of the latest pose: flags decoded by name, monitor and solver figures."""
        p = self._latest()
        return Status(flags=PoseFlags(p.flags & 0x3FF), raw_flags=p.flags,
                      names=flag_names(p.flags), valid=p.valid, seq=p.seq,
                      modes_found=p.modes_found,
                      isolated_channel=None if p.isolated_channel == NO_CHANNEL
                      else p.isolated_channel,
                      device_id=p.device_id, compute_ns=p.compute_ns)

    def stats(self):
        """The latest StatsPacket, None before the first."""
        return self.last_stats

    def jitter(self, p=99):
        """p-th percentile of the inter-arrival jitter in ns over the window, None if < 2."""
        return self.jitter_ns.p(p)


@dataclass(frozen=True)
class Status:
    flags: PoseFlags
    raw_flags: int
    names: tuple
    valid: bool
    seq: int
    modes_found: int
    isolated_channel: object    # int A/D channel or None
    device_id: int
    compute_ns: int

    def __getattr__(self, name):
        # status().stale_input, status().fault_detected, ...
        try:
            return bool(self.raw_flags & PoseFlags[name.upper()])
        except KeyError:
            raise AttributeError(name) from None
