#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""hcd's CAN backends against independent senders on a real kernel's vcan (run in a QEMU VM
by run_canopen_vm.sh): `--backend canopen` against CiA 401 modules simulated with the Python
`canopen` package (its LocalNode: SDO server, NMT slave, heartbeat producer; the harness sends
the TPDOs from each node's object dictionary: on SYNC for transmission types 1..240, on its
event timer for 254/255), and `--backend socketcan` against frames sent by can-utils'
cansend, encoded from docs/can-frame-layout.md. Prints "canopen-test: PASS" when every case
passes, one "canopen-test: FAIL CASE: reason" line per failure otherwise.
"""
import argparse
import csv
import os
import random
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time

import canopen
from canopen.sdo.exceptions import SdoAbortedError

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "python"))
from parakin import stream as ps  # noqa: E402

RATE_HZ = 10           # SYNC rate: the simulated nodes answer within half a period under TCG on a loaded host
HEARTBEAT_MS = 200
POT_CHANNELS = list(range(18, 27))
SWITCH_CHANNELS = list(range(27, 32))
SCALE, OFFSET = 1 / 16, 2048  # the preset's: a 16-bit +-10 V input as the thesis' 12-bit counts


def say(line):
    print("canopen-test: " + line, flush=True)


class Module:
    """A simulated CiA 401 module (8 analog inputs, 8 digital inputs: cia401_module.eds)."""

    def __init__(self, network, node_id, eds):
        self.node = canopen.LocalNode(node_id, eds)
        network.add_node(self.node)
        self.network = network
        self.silent = False
        self.layout = None  # {on_sync: [(COB-ID, [(index, sub, bytes)])]}, from the OD when needed
        self.abort_on_write = {}  # (index, sub) -> SDO abort code
        self.node.add_write_callback(self._on_write)

    def _on_write(self, index, subindex, od, data):
        code = self.abort_on_write.get((index, subindex))
        if code:
            raise SdoAbortedError(code)
        self.layout = None  # the mapping or a transmission type may have changed

    def boot(self, heartbeat_ms):
        """Power-on: the EDS's defaults, then pre-operational with its heartbeat."""
        self.node.nmt.stop_heartbeat()
        self.node.data_store.clear()
        self.silent = False
        self.layout = None
        self.abort_on_write = {}
        self.node.nmt._state = 0  # initialising
        self.node.sdo[0x1017].raw = heartbeat_ms
        self.node.nmt.send_command(0x80)  # initialising -> pre-operational: boot-up, heartbeat

    def set_analog(self, k, value):
        self.node.set_data(0x6401, k, struct.pack("<h", value))

    def set_digital(self, bits):
        self.node.set_data(0x6000, 1, bytes([bits]))

    def get(self, index, sub, fmt):
        return struct.unpack(fmt, self.node.get_data(index, sub))[0]

    def tpdos(self, on_sync):
        """The (COB-ID, data) of the valid TPDOs of this transmission kind, as mapped now."""
        if self.silent or self.node.nmt.state != "OPERATIONAL":
            return []
        if self.layout is None:
            self.layout = {True: [], False: []}
            for n in range(4):
                cob = self.get(0x1800 + n, 1, "<I")
                if cob & 0x80000000:
                    continue
                kind = self.get(0x1800 + n, 2, "B")
                entries = []
                for k in range(1, self.get(0x1A00 + n, 0, "B") + 1):
                    m = self.get(0x1A00 + n, k, "<I")
                    entries.append((m >> 16, (m >> 8) & 0xFF, (m & 0xFF) // 8))
                self.layout[1 <= kind <= 240].append((cob & 0x7FF, entries))
        store = self.node.data_store
        return [(cob, b"".join(store.get(i, {}).get(s) or self.node.get_data(i, s)[:n] for i, s, n in entries))
                for cob, entries in self.layout[on_sync]]

    def event_period_s(self):
        timer = self.get(0x1800 + 1, 5, "<H")
        return (timer or 10) / 1000


class Bus:
    """The simulated nodes on one vcan: answers SYNC, sends event-driven TPDOs."""

    def __init__(self, interface, eds, node_ids):
        self.network = canopen.Network()
        self.network.connect(interface="socketcan", channel=interface)
        self.modules = {i: Module(self.network, i, eds) for i in node_ids}
        self.syncs = 0
        self.network.subscribe(0x80, self._on_sync)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._events, daemon=True)
        self.thread.start()

    def _on_sync(self, can_id, data, timestamp):
        self.syncs += 1
        for m in self.modules.values():
            for cob, payload in m.tpdos(True):
                self.network.send_message(cob, payload)

    def _events(self):
        while not self.stop.is_set():
            period = 0.01
            for m in self.modules.values():
                for cob, payload in m.tpdos(False):
                    self.network.send_message(cob, payload)
                period = m.event_period_s()
            time.sleep(period)

    def close(self):
        self.stop.set()
        self.thread.join()
        for m in self.modules.values():
            m.node.nmt.stop_heartbeat()
        self.network.disconnect()


class Hcd:
    """hcd with a config, its stderr lines time-stamped as they come, its pose packets."""

    def __init__(self, args, work, config, duration_s, extra=()):
        self.cfg = os.path.join(work, "hcd.yaml")
        with open(self.cfg, "w") as f:
            f.write(config)
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.bind(("127.0.0.1", 0))
        self.udp.settimeout(0.2)
        self.record = os.path.join(work, "hcd.rec")
        cmd = [args.hcd, "--config", self.cfg, "--can-if", args.interface, "--rate", str(RATE_HZ),
               "--duration", str(duration_s), "--realtime", "false", "--control-socket", "none",
               "--dest", "127.0.0.1:%d" % self.udp.getsockname()[1], "--record", self.record,
               "--invalid-limit", "1", "--stream-version", "1", *extra]
        self.lines = []   # (time, line)
        self.poses = []   # (time, PosePacket)
        self.proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
        self.threads = [threading.Thread(target=self._stderr, daemon=True),
                        threading.Thread(target=self._packets, daemon=True)]
        for t in self.threads:
            t.start()

    def _stderr(self):
        for line in self.proc.stderr:
            self.lines.append((time.monotonic(), line.rstrip("\n")))

    def _packets(self):
        while True:
            try:
                data = self.udp.recv(2048)
            except socket.timeout:
                if self.proc.poll() is not None:
                    return
                continue
            try:
                p = ps.decode(data)
            except ps.PacketError as e:
                self.lines.append((time.monotonic(), "harness: bad packet: %s" % e))
                continue
            if isinstance(p, ps.PosePacket):
                self.poses.append((time.monotonic(), p))

    def started(self, timeout=60):
        """Waits for the first pose packet (the loop runs)."""
        end = time.monotonic() + timeout
        while not self.poses and self.proc.poll() is None and time.monotonic() < end:
            time.sleep(0.05)
        return bool(self.poses)

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        return self.wait()

    def wait(self, timeout=120):
        rc = self.proc.wait(timeout)
        for t in self.threads:
            t.join(2)
        return rc

    def line(self, text):
        """The time of the first stderr line containing `text`, None if none."""
        return next((t for t, l in self.lines if text in l), None)

    def log(self):
        return " | ".join(l for _, l in self.lines[-6:])

    def recorded(self):
        """The recording's samples (docs/protocol.md, "Recording format"): {channel: count}
        of the channels with status ok."""
        with open(self.record, "rb") as f:
            data = f.read()
        rows = []
        for at in range(16, len(data) - 311, 312):
            counts = struct.unpack_from("<32d", data, at + 16)
            status = data[at + 272:at + 304]
            rows.append({ch: counts[ch] for ch in range(32) if status[ch] == 1})
        return rows


def rest_counts(args, work):
    """The noise-free counts of rsi-nominal at its rest pose (hcd's simulator)."""
    rec, out = os.path.join(work, "rest.rec"), os.path.join(work, "rest.csv")
    subprocess.run([args.hcd, "--backend", "sim", "--sim-trajectory", "rest", "--sim-noise", "0", "--rate", "100",
                    "--duration", "0.05", "--realtime", "false", "--control-socket", "none", "--dest", "127.0.0.1:9",
                    "--record", rec], check=True, stderr=subprocess.DEVNULL)
    subprocess.run([args.hcd, "--export-csv", rec, out], check=True, stderr=subprocess.DEVNULL)
    with open(out) as f:
        row = next(csv.DictReader(f))
    return {ch: float(row["ch%d" % ch]) for ch in POT_CHANNELS}


def rsi_config(sync=True, configure=True, extra_nodes=""):
    return ("backend: canopen\ncanopen:\n  sync: %s\n  configure: %s\n  heartbeat_ms: %d\n  event_timer_ms: %d\n"
            "  nodes:\n"
            "    - {id: 1, preset: cia401, analog: [18, 19, 20, 21, 22, 23, 24, 25]}\n"
            "    - {id: 2, preset: cia401, analog: [26], switches: [27, 28, 29, 30, 31]}\n%s"
            % ("true" if sync else "false", "true" if configure else "false", HEARTBEAT_MS, 1000 // RATE_HZ,
               extra_nodes))


def load_rest(bus, counts, switches=0b00101):
    """The modules' inputs at the rest pose; returns the counts hcd should deliver."""
    want = {}
    for ch in POT_CHANNELS:
        node, k = (1, ch - 17) if ch <= 25 else (2, 1)
        v = round((counts[ch] - OFFSET) / SCALE)
        bus.modules[node].set_analog(k, v)
        want[ch] = v * SCALE + OFFSET
    bus.modules[2].set_digital(switches)
    for i, ch in enumerate(SWITCH_CHANNELS):
        want[ch] = 4095.0 if switches >> i & 1 else 0.0
    return want


class Cases:
    def __init__(self, args):
        self.args = args
        self.failures = []
        self.counts = None
        self.shared_bus = None

    def check(self, case, ok, reason):
        if not ok:
            self.failures.append(case)
            say("FAIL %s: %s" % (case, reason))
        return ok

    def bus(self):
        """The two simulated nodes, powered on afresh (one Bus for every case: the package's
        start-up takes seconds under TCG)."""
        if self.shared_bus is None:
            self.shared_bus = Bus(self.args.interface, self.args.eds, (1, 2))
        for m in self.shared_bus.modules.values():
            m.boot(HEARTBEAT_MS)
        return self.shared_bus

    def stream(self, case, sync, rate_hz):
        """Poses from two nodes' values: every recorded sample equals the modules' inputs,
        the poses are valid and at the rest pose."""
        work = tempfile.mkdtemp(prefix=case)
        bus = self.bus()
        want = load_rest(bus, self.counts)
        duration = 30 / rate_hz
        hcd = Hcd(self.args, work, rsi_config(sync=sync), duration, extra=["--rate", str(rate_hz)])
        rc = hcd.wait()
        if not self.check(case, rc == 0, "hcd exit %s: %s" % (rc, hcd.log())):
            return
        self.check(case, hcd.line("canopen: node 1: vendor 0x50414b49 product 0x00000191") is not None,
                   "no identity line: " + hcd.log())
        rows = hcd.recorded()
        good = [r for r in rows if all(ch in r for ch in want)]
        self.check(case, len(good) >= 0.8 * len(rows) and len(rows) >= 15,
                   "%d of %d samples with every channel ok" % (len(good), len(rows)))
        bad = [r for r in good if any(abs(r[ch] - want[ch]) > 1e-9 for ch in want)]
        self.check(case, not bad, "samples differ from the modules' inputs: %s" % (bad[:1],))
        poses = [p for _, p in hcd.poses]
        valid = [p for p in poses if p.valid]
        self.check(case, len(valid) >= 0.8 * len(poses) and poses, "%d of %d poses valid" % (len(valid), len(poses)))
        far = [p.position for p in valid if abs(p.position[2] + 0.0677164) > 1e-3 or abs(p.position[0]) > 1e-3]
        self.check(case, not far, "poses away from the rest pose: %s" % (far[:1],))
        buttons = {p.buttons for p in valid}
        self.check(case, buttons == {0b00101}, "buttons %s, not {0b00101}" % buttons)
        say("%s: %d samples, %d poses (%d valid), %d SYNCs answered" % (case, len(rows), len(poses), len(valid),
                                                                       bus.syncs))

    def fault(self, case, act, expect, heal=None, expect_after=None):
        """A fault `act(bus)` 1.5 s into a 4 s run; `expect`: the log line it must cause."""
        work = tempfile.mkdtemp(prefix=case)
        bus = self.bus()
        load_rest(bus, self.counts)
        # The monitor off: its latched faults would keep the pose invalid after the node's return.
        hcd = Hcd(self.args, work, rsi_config(configure=False), 5, extra=["--monitor", "false"])
        hcd.started()
        time.sleep(0.5)
        t_fault = time.monotonic()
        act(bus)
        time.sleep(1.2)
        if heal:
            heal(bus)
        rc = hcd.wait()
        if not self.check(case, rc == 0, "hcd exit %s: %s" % (rc, hcd.log())):
            return
        t = hcd.line(expect)
        if not self.check(case, t is not None, "no log line \"%s\": %s" % (expect, hcd.log())):
            return
        after = [p for s, p in hcd.poses if t_fault + 2.5 / RATE_HZ < s < t_fault + 1.1]
        self.check(case, after and not any(p.valid for p in after),
                   "%d of %d poses valid after the fault" % (sum(p.valid for p in after), len(after)))
        if expect_after:
            self.check(case, hcd.line(expect_after) is not None, "no log line \"%s\"" % expect_after)
            late = [p for s, p in hcd.poses if s > t_fault + 1.6]
            self.check(case, late and late[-1].valid, "the pose did not come back")
        say("%s: log line %.0f ms after the fault" % (case, 1000 * (t - t_fault)))
        return t - t_fault

    def silent(self):
        def act(bus):
            bus.modules[1].silent = True
            bus.modules[1].node.nmt.stop_heartbeat()
        dt = self.fault("silent_node", act, "canopen: node 1: no heartbeat for")
        if dt is not None:
            # 1.5 producer times, plus the loop's cycle and the logging thread; TCG adds latency.
            self.check("silent_node", dt <= 2 * HEARTBEAT_MS / 1000 + 0.1,
                       "log line %.0f ms after the node fell silent (2 heartbeats: %d ms)" % (1000 * dt, 2 * HEARTBEAT_MS))

    def stopped(self):
        self.fault("stopped_node", lambda bus: bus.modules[1].node.nmt.send_command(0x02),
                   "canopen: node 1: NMT state stopped: its channels are missing",
                   heal=lambda bus: bus.modules[1].node.nmt.send_command(0x01),
                   expect_after="canopen: node 1: operational: its channels are back")

    def emcy(self):
        work = tempfile.mkdtemp(prefix="emcy")
        bus = self.bus()
        load_rest(bus, self.counts)
        hcd = Hcd(self.args, work, rsi_config(configure=False), 2.5)
        hcd.started()
        bus.modules[2].node.emcy.send(0x3210, 0x05, b"\x01\x02\x03\x04\x05")
        rc = hcd.wait()
        self.check("emcy", rc == 0, "hcd exit %s" % rc)
        self.check("emcy", hcd.line("canopen: node 2: EMCY 0x3210 (voltage), error register 0x05, vendor 01 02 03 04 05")
                   is not None, "no EMCY line: " + hcd.log())

    def refused(self, case, config, abort, expect):
        work = tempfile.mkdtemp(prefix=case)
        bus = self.bus()
        for key, code in abort.items():
            bus.modules[2].abort_on_write[key] = code
        hcd = Hcd(self.args, work, config, 1)
        rc = hcd.wait()
        self.check(case, rc != 0, "hcd started")
        self.check(case, any(l == expect for _, l in hcd.lines), "not the line \"%s\": %s" % (expect, hcd.log()))

    def sdo_abort(self):
        self.refused("sdo_abort", rsi_config(), {(0x1017, 0): 0x06010002},
                     "hcd: canopen: node 2: SDO download 0x1017 sub 0 = 0x%04x (heartbeat producer time): "
                     "abort 0x06010002 (attempt to write a read-only object)" % HEARTBEAT_MS)

    def wrong_mapping(self):
        config = ("backend: canopen\ncanopen:\n  nodes:\n"
                  "    - id: 2\n      channels:\n        - {channel: 18, object: 0x6401, sub: 9}\n")
        self.refused("wrong_mapping", config, {},
                     "hcd: canopen: node 2: channel 18: object 0x6401 sub 9 is not in a valid TPDO of the node "
                     "(TPDO1 0x182: 0x6000/1) (TPDO2 0x282: 0x6401/1 0x6401/2 0x6401/3 0x6401/4) "
                     "(TPDO3 0x382: 0x6401/5 0x6401/6 0x6401/7 0x6401/8)")

    def native_cansend(self):
        """The socketcan backend's layout, encoded from docs/can-frame-layout.md, sent by
        can-utils: cansend for one sample, then canplayer for a stream (a process per frame
        takes longer under TCG than the layout's 1.5-period window for a sample's parts)."""
        case = "native_cansend"
        work = tempfile.mkdtemp(prefix=case)
        rng = random.Random(21)
        samples = [[rng.randrange(0, 4096) for _ in range(14)] for _ in range(20)]

        def frames(seq, values):
            for k in range(5):
                data = bytes([seq]) + b"".join(v.to_bytes(2, "little") for v in values[3 * k:3 * k + 3])
                yield "%03X#%s" % (0x180 + k, data.hex().upper())

        # The module at 2 Hz, the loop at 4 Hz: every sample is read once.
        hcd = Hcd(self.args, work, "backend: socketcan\n", 0, extra=["--rate", "4"])
        if not self.check(case, hcd.started(), "hcd did not start: " + hcd.log()):
            hcd.stop()
            return
        subprocess.run(["cansend", self.args.interface, next(frames(0, samples[0]))], check=True)
        log = os.path.join(work, "module.log")
        with open(log, "w") as f:
            for seq, values in enumerate(samples):
                for k, frame in enumerate(frames(seq, values)):
                    f.write("(%d.%06d) %s %s\n" % (seq // 2, (seq % 2) * 500000 + k * 100, self.args.interface, frame))
        subprocess.run(["canplayer", "-I", log], check=True)
        time.sleep(1)
        rc = hcd.stop()
        if not self.check(case, rc == 0, "hcd exit %s: %s" % (rc, hcd.log())):
            return
        recorded = hcd.recorded()
        rows = [r for r in recorded if all(ch in r for ch in range(18, 32))]
        got = [[int(r[ch]) for ch in range(18, 32)] for r in rows]
        self.check(case, got == samples[len(samples) - len(got):] and len(got) >= 15,
                   "recorded %d samples (%d with every channel ok), %s; sent %s: %s" %
                   (len(recorded), len(got), got[:2], samples[:2], hcd.log()))
        say("%s: %d of %d samples recorded as sent" % (case, len(got), len(samples)))


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--hcd", required=True)
    parser.add_argument("--eds", required=True)
    parser.add_argument("--interface", default="vcan0")
    parser.add_argument("cases", nargs="*")
    args = parser.parse_args()
    t0 = time.monotonic()
    cases = Cases(args)
    work = tempfile.mkdtemp(prefix="rest")
    cases.counts = rest_counts(args, work)
    run = {
        # SYNC mode wants each SYNC's TPDOs within half a period: the simulated nodes
        # (Python under TCG on a loaded 2-vCPU host) answer within about 100 ms.
        "sync_stream": lambda: cases.stream("sync_stream", True, 4),
        "event_stream": lambda: cases.stream("event_stream", False, RATE_HZ),
        "silent_node": cases.silent,
        "stopped_node": cases.stopped,
        "emcy": cases.emcy,
        "sdo_abort": cases.sdo_abort,
        "wrong_mapping": cases.wrong_mapping,
        "native_cansend": cases.native_cansend,
    }
    for name in args.cases or run:
        t = time.monotonic()
        try:
            run[name]()
        except Exception as e:  # a harness error fails the case, the others still run
            cases.check(name, False, "%s: %s" % (type(e).__name__, e))
        say("%s done in %.1f s" % (name, time.monotonic() - t))
    if cases.shared_bus:
        cases.shared_bus.close()
    say("%d cases in %.1f s" % (len(args.cases or run), time.monotonic() - t0))
    if cases.failures:
        say("FAILED: " + " ".join(cases.failures))
        return 1
    say("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
