# SPDX-License-Identifier: BSD-3-Clause
"""hcd's ROS 2 topics (docs/ros2.md), read by plain DDS subscribers (PyPI `cyclonedds`,
ros2_types.py) on loopback with unicast discovery, while the same run's UDP stream is
received alongside: every topic found by its ROS 2 name and type, values equal to the
stream's, QoS a ROS 2 sensor-data subscriber matches, type hashes equal to REP-2011 hashes
computed from the .msg definitions (rihs.py), a wrongly named type not matched.

    test_ros2.py --list
    test_ros2.py HCD [TEST ...]        # exit 77: no cyclonedds module or hcd without DDS
"""
import os
import random
import socket
import struct
import subprocess
import sys
import time
import unittest

import rihs

HCD = None
SKIP = 77
LOOPBACK_ONLY = ("<CycloneDDS><Domain><General><Interfaces><NetworkInterface name='lo'/></Interfaces>"
                 "<AllowMulticast>false</AllowMulticast></General><Discovery><Peers>"
                 "<Peer address='127.0.0.1'/></Peers><ParticipantIndex>auto</ParticipantIndex>"
                 "</Discovery></Domain></CycloneDDS>")
os.environ['CYCLONEDDS_URI'] = LOOPBACK_ONLY

# ROS 2 Jazzy's published hashes (rosidl-generated code), to check rihs.py itself.
JAZZY_HASHES = {
    'geometry_msgs/msg/PoseStamped': 'RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8',
    'geometry_msgs/msg/PoseWithCovarianceStamped':
        'RIHS01_26432f9803e43727d3c8f668d1fdb3c630f548af631e2f4e31382371bfea3b6e',
    'sensor_msgs/msg/Joy': 'RIHS01_0d356c79cad3401e35ffeb75a96a96e08be3ef896b8b83841d73e890989372c5',
    'diagnostic_msgs/msg/DiagnosticArray': 'RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e',
    'std_msgs/msg/Header': 'RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01',
}


def udp_pose(data):
    """The fields of an hcd pose datagram (docs/protocol.md) this test compares, or None."""
    if len(data) not in (144, 312) or data[:4] != b'PKHC' or data[5] != 1:
        return None
    flags, seq, t_mono, t_unix = struct.unpack_from('<HQQQ', data, 6)
    cov = [0.0] * 36
    if len(data) == 312:  # version 2: the upper triangle, row by row
        upper = struct.unpack_from('<21d', data, 144)
        k = 0
        for r in range(6):
            for c in range(r, 6):
                cov[6 * r + c] = cov[6 * c + r] = upper[k]
                k += 1
    return {'flags': flags, 'seq': seq, 't_mono': t_mono, 't_unix': t_unix,
            'position': struct.unpack_from('<3d', data, 32), 'wxyz': struct.unpack_from('<4d', data, 56),
            'buttons': data[88], 'linear': struct.unpack_from('<3d', data, 96),
            'angular': struct.unpack_from('<3d', data, 120), 'covariance': cov}


def stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


class Run:
    """One hcd run on the sim backend with ROS 2 on, and what was received of it."""

    def __init__(self, seconds=4.0, extra=(), readers=(), ns='hand_controller'):
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
        self.domain = random.randint(1, 200)  # apart from other runs on this host
        self.dp = DomainParticipant(self.domain)
        self.publications = BuiltinDataReader(self.dp, BuiltinTopicDcpsPublication)
        self.readers = {name: make(self.dp) for name, make in readers}
        self.samples = {name: [] for name in self.readers}
        self.endpoints = {}
        udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        udp.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
        udp.bind(('127.0.0.1', 0))
        udp.setblocking(False)
        self.udp = {}
        cmd = [HCD, '--rate', '200', '--duration', str(seconds), '--realtime', 'false', '--control-socket', 'none',
               '--dest', f'127.0.0.1:{udp.getsockname()[1]}', '--ros2-enable', 'true', '--ros2-domain-id',
               str(self.domain), '--ros2-namespace', ns, *extra]
        proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + seconds + 10
        while proc.poll() is None and time.monotonic() < deadline:
            self._drain(udp)
            time.sleep(0.005)
        if proc.poll() is None:
            proc.kill()
        self.stderr = proc.communicate()[1]
        self.returncode = proc.returncode
        time.sleep(0.2)
        self._drain(udp)
        udp.close()

    def _drain(self, udp):
        while True:
            try:
                p = udp_pose(udp.recv(2048))
            except BlockingIOError:
                break
            if p:
                self.udp[p['seq']] = p
        for name, reader in self.readers.items():
            from cyclonedds.internal import InvalidSample  # the writer's disposal at hcd's exit
            self.samples[name].extend(s for s in reader.take(256) if not isinstance(s, InvalidSample))
        for e in self.publications.take(64):
            if getattr(e, 'topic_name', None):
                self.endpoints[e.topic_name] = e

    def close(self):
        self.readers.clear()
        self.dp = None


def sensor_data_qos(depth=1000):
    """ROS 2's sensor-data subscriber (best effort, volatile, keep last); deep here so that
    this test's polling loses nothing."""
    from cyclonedds.core import Policy, Qos
    return Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile, Policy.History.KeepLast(depth))


def reliable_qos(depth=100):
    """ROS 2's default subscriber: reliable, volatile, keep last."""
    from cyclonedds.core import Policy, Qos
    return Qos(Policy.Reliability.Reliable(0), Policy.Durability.Volatile, Policy.History.KeepLast(depth))


def reader(topic, cls, qos):
    def make(dp):
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        return DataReader(dp, Topic(dp, topic, cls), qos=qos)
    return make


def all_readers(ns='hand_controller', tf=False):
    import ros2_types as t
    topics = t.TOPICS + ([t.TF_TOPIC] if tf else [])
    out = []
    for name, _, cls, reliable in topics:
        dds = 'rt' + (name if name.startswith('/') else f'/{ns}/{name}')
        out.append((name, reader(dds, cls, reliable_qos() if reliable else sensor_data_qos())))
    return out


class TypeHashes(unittest.TestCase):
    def test_rihs_reproduces_the_published_jazzy_hashes(self):
        for ros_type, published in JAZZY_HASHES.items():
            self.assertEqual(rihs.type_hash(ros_type), published, ros_type)

    def test_hash_changes_with_a_field(self):
        import tempfile, shutil, pathlib
        with tempfile.TemporaryDirectory() as d:
            shutil.copytree(rihs.MSG_DIR, pathlib.Path(d) / 'msg')
            p = pathlib.Path(d) / 'msg' / 'geometry_msgs' / 'Point.msg'
            p.write_text(p.read_text().replace('float64 z', 'float32 z'))
            self.assertNotEqual(rihs.type_hash('geometry_msgs/msg/PoseStamped', pathlib.Path(d) / 'msg'),
                                JAZZY_HASHES['geometry_msgs/msg/PoseStamped'])


class Topics(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.got = Run(seconds=4, extra=['--sim-button', '0:0.5:1', '--sim-button', '4:1.5',
                                        '--sim-seed', '3', '--sim-fault', '19:bias:9:1.5', '--ros2-tf', 'true'],
                      readers=all_readers(tf=True))

    @classmethod
    def tearDownClass(cls):
        cls.got.close()

    def test_hcd_ran_cleanly(self):
        self.assertEqual(self.got.returncode, 0, self.got.stderr)
        self.assertIn('hcd: ros2: domain', self.got.stderr)
        self.assertGreater(len(self.got.udp), 600)

    def test_every_topic_found_by_name_and_type_with_its_type_hash(self):
        import ros2_types as t
        for name, ros_type, _, reliable in t.TOPICS + [t.TF_TOPIC]:
            dds = 'rt' + (name if name.startswith('/') else f'/hand_controller/{name}')
            with self.subTest(topic=dds):
                e = self.got.endpoints.get(dds)
                self.assertIsNotNone(e, f'{dds} not discovered; found {sorted(self.got.endpoints)}')
                self.assertEqual(e.type_name, t.dds_name(ros_type))
                from cyclonedds.core import Policy
                user_data = e.qos[Policy.Userdata].data.decode()
                self.assertEqual(user_data, f'typehash={rihs.type_hash(ros_type)};')
                self.assertEqual(e.qos[Policy.Durability], Policy.Durability.Volatile)
                rel = e.qos[Policy.Reliability]
                self.assertEqual(isinstance(rel, Policy.Reliability.Reliable), reliable, rel)

    def matched(self, dds_pose):
        """The stream's packet of a DDS pose sample (same position and orientation)."""
        p = dds_pose.position, dds_pose.orientation
        key = ((p[0].x, p[0].y, p[0].z), (p[1].w, p[1].x, p[1].y, p[1].z))
        return [u for u in self.got.udp.values() if (u['position'], u['wxyz']) == key]

    def test_pose_and_covariance_equal_the_streams(self):
        cov = self.got.samples['pose_with_covariance']
        poses = self.got.samples['pose']
        valid = [u for u in self.got.udp.values() if u['flags'] & 1]
        self.assertGreater(len(cov), 0.5 * len(valid))
        self.assertGreater(len(poses), 0.5 * len(valid))
        offsets, clocks = [], time.time_ns() - time.monotonic_ns()
        for s in cov:
            candidates = self.matched(s.pose.pose)
            self.assertTrue(candidates, f'no stream packet with the pose of {s}')
            self.assertTrue(any(list(s.pose.covariance) == u['covariance'] for u in candidates))
            self.assertEqual(s.header.frame_id, 'world')
            # The stamp is the sample time (the packet's CLOCK_MONOTONIC t_mono) on
            # CLOCK_REALTIME: the two differ by the offset between the clocks.
            # (A held pose is in several packets, each with its cycle's t_mono.)
            offsets.append(min((stamp_ns(s.header) - u['t_mono'] for u in candidates), key=lambda o: abs(o - clocks)))
        self.assertLess(max(offsets) - min(offsets), 1e6)
        self.assertLess(abs(offsets[0] - clocks), 5e6)
        for s in poses:
            self.assertTrue(self.matched(s.pose))

    def by_stamp(self):
        return {stamp_ns(s.header): s for s in self.got.samples['pose_with_covariance']}

    def test_twist_equals_the_streams(self):
        poses = self.by_stamp()
        twists = self.got.samples['twist']
        self.assertGreater(len(twists), 0.5 * len(poses))
        for s in twists:
            pose = poses.get(stamp_ns(s.header))
            if pose is None:
                continue
            tw = s.twist
            got = ((tw.linear.x, tw.linear.y, tw.linear.z), (tw.angular.x, tw.angular.y, tw.angular.z))
            self.assertTrue(any((u['linear'], u['angular']) == got for u in self.matched(pose.pose.pose)))

    def test_joy_buttons_equal_the_streams(self):
        poses = self.by_stamp()
        joys = self.got.samples['joy']
        self.assertGreater(len(joys), 0.5 * len(poses))
        seen = set()
        for s in joys:
            self.assertEqual(len(s.buttons), 5)
            self.assertEqual(list(s.axes), [])
            seen.add(tuple(s.buttons))
            pose = poses.get(stamp_ns(s.header))
            if pose is not None:
                expected = [[(u['buttons'] >> i) & 1 for i in range(5)] for u in self.matched(pose.pose.pose)]
                self.assertIn(list(s.buttons), expected)
        self.assertIn((0, 0, 0, 0, 0), seen)
        self.assertIn((1, 0, 0, 0, 0), seen)  # button 0 from 0.5 s to 1.5 s
        self.assertIn((0, 0, 0, 0, 1), seen)  # the grip from 1.5 s on

    def test_tf_carries_the_handle_frame(self):
        tfs = self.got.samples['/tf']
        self.assertGreater(len(tfs), 100)
        for m in tfs[:50]:
            self.assertEqual(len(m.transforms), 1)
            t = m.transforms[0]
            self.assertEqual((t.header.frame_id, t.child_frame_id), ('world', 'hand_controller_handle'))
            import ros2_types
            pose = ros2_types.Pose(position=ros2_types.Point(*(getattr(t.transform.translation, a) for a in 'xyz')),
                                   orientation=t.transform.rotation)
            self.assertTrue(self.matched(pose))

    def test_diagnostics_flags_equal_the_streams(self):
        diags = self.got.samples['/diagnostics']
        self.assertGreaterEqual(len(diags), 2)  # 1 Hz over 4 s
        degraded = isolated = counted = False
        for d in diags:
            self.assertEqual(len(d.status), 1)
            st = d.status[0]
            values = {kv.key: kv.value for kv in st.values}
            for key in ('mode', 'fault_status', 'isolated_channel', 'latched_channels', 'conditioning', 'flags', 'seq',
                        'pose_frozen'):
                self.assertIn(key, values)
            if 'overruns' in values:  # from the loop's first stats packet on (after 1 s)
                counted = True
                int(values['overruns']), int(values['lost_input_frames']), int(values['invalid_cycles'])
            if values['seq'] == '0' and 'no pose' in st.message:
                continue
            u = self.got.udp.get(int(values['seq']))
            self.assertIsNotNone(u, values)
            self.assertEqual(int(values['flags'], 16), u['flags'])
            self.assertEqual(values['pose_valid'] == 'true', bool(u['flags'] & 1))
            self.assertEqual(values['degraded'] == 'true', bool(u['flags'] & 2))
            float(values['conditioning'])
            degraded |= values['degraded'] == 'true'
            if values['degraded'] == 'true':
                self.assertEqual(st.level, 1, st)  # WARN: a fault isolated, the pose valid
                isolated |= values['isolated_channel'] == '19' or '19' in values['latched_channels'].split(',')
        self.assertTrue(degraded, 'the injected bias on channel 19 never showed in /diagnostics')
        self.assertTrue(isolated, 'channel 19 never isolated or latched in /diagnostics')
        self.assertTrue(counted, 'no overruns / lost input counters in /diagnostics')


class Matching(unittest.TestCase):
    def test_sensor_data_subscriber_matched_default_reliable_one_not(self):
        import ros2_types as t
        run = Run(seconds=2.5, readers=[
            ('sensor', reader('rt/hand_controller/pose', t.PoseStamped, sensor_data_qos(5))),
            ('reliable', reader('rt/hand_controller/pose', t.PoseStamped, reliable_qos(10))),
            ('diagnostics', reader('rt/diagnostics', t.DiagnosticArray, reliable_qos(10)))])
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertGreater(len(run.samples['sensor']), 0)
        self.assertEqual(run.samples['reliable'], [])  # a reliable reader asks more than best effort offers
        self.assertGreater(len(run.samples['diagnostics']), 0)
        run.close()

    def test_wrong_type_name_not_matched(self):
        import ros2_types as t
        run = Run(seconds=2.5, readers=[
            ('right', reader('rt/hand_controller/pose', t.PoseStamped, sensor_data_qos())),
            ('wrong', reader('rt/hand_controller/pose', t.WronglyNamedPose, sensor_data_qos()))])
        self.assertGreater(len(run.samples['right']), 0)
        self.assertEqual(run.samples['wrong'], [])
        self.assertEqual(run.readers['wrong'].get_subscription_matched_status().total_count, 0)
        self.assertGreater(run.readers['right'].get_subscription_matched_status().total_count, 0)
        run.close()

    def test_namespace_and_frames_configured(self):
        import ros2_types as t
        run = Run(seconds=3, ns='/left_hand/', extra=['--ros2-world-frame', 'base', '--ros2-rate', '50'],
                  readers=[('pose', reader('rt/left_hand/pose', t.PoseStamped, sensor_data_qos()))])
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertIn('rt/left_hand/joy', run.endpoints)
        self.assertNotIn('rt/hand_controller/pose', run.endpoints)
        n = len(run.samples['pose'])
        self.assertTrue(75 <= n <= 200, n)  # 50 Hz for 3 s, not the loop's 200 Hz
        self.assertEqual(run.samples['pose'][0].header.frame_id, 'base')
        run.close()


def all_names():
    loader = unittest.TestLoader()
    return [f'{c.__name__}.{n}' for c in (TypeHashes, Topics, Matching) for n in loader.getTestCaseNames(c)]


if __name__ == '__main__':
    if sys.argv[1:] == ['--list']:
        print('\n'.join(all_names()))
        sys.exit(0)
    HCD, names = sys.argv[1], sys.argv[2:] or all_names()
    needs_dds = any(not n.startswith('TypeHashes.') for n in names)  # TypeHashes: the standard library only
    try:
        import cyclonedds.domain  # noqa: F401
    except ImportError as e:
        if needs_dds:
            print(f'test_ros2: skipped: no cyclonedds Python package ({e}); scripts/setup.sh installs it',
                  file=sys.stderr)
            sys.exit(SKIP)
    probe = subprocess.run([HCD, '--ros2-enable', 'true', '--duration', '0.01', '--realtime', 'false',
                            '--control-socket', 'none', '--ros2-domain-id', '231'],
                           capture_output=True, text=True, env=dict(os.environ))
    if needs_dds and 'without Cyclone DDS' in probe.stderr:
        print('test_ros2: skipped: hcd built without Cyclone DDS', file=sys.stderr)
        sys.exit(SKIP)
    suite = unittest.TestLoader().loadTestsFromNames(names, sys.modules[__name__])
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    sys.exit(0 if result.wasSuccessful() else 1)
