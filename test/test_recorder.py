"""The bag recorder as a real process: every message published while it runs is in the bag.

The recorder (console script ffr_recorder) and a publisher run as separate processes on a
private domain id on this host; the recorder is stopped by a signal right after the publisher
has had every message acknowledged, and the bag is read back with rosbags.
"""
from __future__ import annotations

import signal
import sys
import textwrap
import time
from pathlib import Path

import pytest
from rosbags.rosbag2 import StoragePlugin, Writer

from ffr_bag.bag_io import BagReadError, bench_typestore, open_bag_reader, read_messages
from ffr_ros.processes import ProcessGroup, domain_id_for, ros_environment

RECORDER = str(Path(sys.executable).parent / 'ffr_recorder')

COUNTS = {'/clock': 30, '/plant/state': 150, '/plant/imu': 150, '/controller/status': 40}
TYPES = {
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/plant/state': 'ffr_msgs/msg/PlantState',
    '/plant/imu': 'sensor_msgs/msg/Imu',
    '/controller/status': 'ffr_msgs/msg/ControllerStatus',
}

# Publishes COUNTS messages per topic, interleaved, with values that encode the index k, once
# the recorder has subscribed to all three topics; exits after every message is acknowledged.
PUBLISHER = textwrap.dedent('''
    import sys, time
    import rclpy
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from ffr_msgs.msg import ControllerStatus, PlantState
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu

    n_clock, n_state, n_imu, n_status = (int(a) for a in sys.argv[1:5])
    rclpy.init()
    node = Node('recorder_test_publisher')
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    state = node.create_publisher(PlantState, 'plant/state', qos)
    imu = node.create_publisher(Imu, 'plant/imu', qos)
    status = node.create_publisher(ControllerStatus, 'controller/status', qos)
    clock = node.create_publisher(Clock, '/clock', qos)
    pubs = (clock, state, imu, status)
    deadline = time.monotonic() + 20.0
    while min(p.get_subscription_count() for p in pubs) == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    for k in range(max(n_clock, n_state, n_imu, n_status)):
        sec, nanosec = 100 + k // 1000, (k % 1000) * 1_000_000
        if k < n_clock:
            m = Clock()
            m.clock.sec, m.clock.nanosec = sec, nanosec
            clock.publish(m)
        if k < n_state:
            m = PlantState(tick=k)
            m.header.stamp.sec, m.header.stamp.nanosec = sec, nanosec
            m.omega_bn_b.y = 1e-3 * k
            m.q_bn.w = 1.0
            state.publish(m)
        if k < n_imu:
            m = Imu()
            m.header.stamp.sec, m.header.stamp.nanosec = sec, nanosec
            m.header.frame_id = 'hub'
            m.angular_velocity.z = -2e-3 * k
            m.orientation_covariance[4] = float(k)
            imu.publish(m)
        if k < n_status:
            m = ControllerStatus(mode='rate' if k % 2 else 'full_state', tick=k)
            m.header.stamp.sec, m.header.stamp.nanosec = sec, nanosec
            m.saturated = [k % 3 == 0, False, True]
            m.torque_unsaturated_b.x = 0.25 * k
            status.publish(m)
    for p in pubs:
        assert p.wait_for_all_acked(Duration(seconds=10))
    node.destroy_node()
    rclpy.try_shutdown()
''')


def topic_parameters(discover_status_type: bool) -> list[str]:
    """--ros-args values for the three topics; the last type left to discovery if asked."""
    topics = list(TYPES)
    types = [TYPES[t] for t in topics]
    if discover_status_type:
        types = types[:-1]
    return ['-p', f'topics:=[{", ".join(topics)}]', '-p', f'topic_types:=[{", ".join(types)}]']


def wait_for_log(group: ProcessGroup, name: str, text: str, count: int, timeout_s: float) -> None:
    """Wait until `text` appears `count` times in process `name`'s log."""
    deadline = time.monotonic() + timeout_s
    while group.log(name).count(text) < count:
        assert group.processes[name].poll() is None, group.log(name)
        assert time.monotonic() < deadline, f'no {count} x {text!r} in log:\n{group.log(name)}'
        time.sleep(0.05)


def record_run(tmp_path: Path, stop_signal: int, timestamp_source: str,
               discover_status_type: bool) -> tuple[Path, float, float]:
    """Record one publisher run; return the bag path and the wall-clock window of the run."""
    bag = tmp_path / 'bag'
    (tmp_path / 'pub.py').write_text(PUBLISHER)
    env = ros_environment(domain_id_for(f'recorder-{stop_signal}-{timestamp_source}'))
    start_ns = time.time_ns()
    with ProcessGroup(env, tmp_path / 'logs') as group:
        group.start('recorder', [
            RECORDER, '--ros-args', '-p', f'bag_path:={bag}',
            '-p', f'timestamp_source:={timestamp_source}',
            *topic_parameters(discover_status_type)])
        wait_for_log(group, 'recorder', 'recording [', 1, timeout_s=15)
        group.start('pub', [sys.executable, str(tmp_path / 'pub.py'),
                            *(str(COUNTS[t]) for t in TYPES)])
        assert group.processes['pub'].wait(timeout=30) == 0, group.log('pub')
        assert group.stop('recorder', stop_signal) == 0, group.log('recorder')
    return bag, start_ns, time.time_ns()


@pytest.mark.parametrize(('stop_signal', 'timestamp_source', 'discover'), [
    pytest.param(signal.SIGINT, 'header', False, id='SIGINT-header-stamps-given-types'),
    pytest.param(signal.SIGTERM, 'receive', True, id='SIGTERM-receive-stamps-discovered-type'),
])
def test_recorder_keeps_every_message_until_stopped(tmp_path, stop_signal, timestamp_source,
                                                    discover):
    """After SIGINT or SIGTERM the bag holds each published message exactly once (counts equal,
    per-topic order kept), decoded fields equal what was published (exact: the bytes are the
    wire bytes), type hashes are stored, and timestamps are the header stamps (the /clock time
    for Clock; exact) or receive times inside the run's wall-clock window."""
    bag, start_ns, end_ns = record_run(tmp_path, stop_signal, timestamp_source, discover)

    with open_bag_reader(bag) as reader:
        assert reader.topics == TYPES
        assert reader.message_counts == COUNTS
        messages = list(reader.messages())
    by_topic = {t: [m for m in messages if m.topic == t] for t in TYPES}

    for k, rec in enumerate(by_topic['/plant/state']):
        msg = rec.message
        assert (msg.tick, msg.omega_bn_b.y, msg.q_bn.w) == (k, 1e-3 * k, 1.0)
    for k, rec in enumerate(by_topic['/plant/imu']):
        msg = rec.message
        assert (msg.header.frame_id, msg.angular_velocity.z) == ('hub', -2e-3 * k)
        assert msg.orientation_covariance[4] == float(k)
    for k, rec in enumerate(by_topic['/controller/status']):
        msg = rec.message
        assert (msg.tick, msg.mode, msg.torque_unsaturated_b.x) == (
            k, 'rate' if k % 2 else 'full_state', 0.25 * k)
        assert list(msg.saturated) == [k % 3 == 0, False, True]

    for k, rec in enumerate(by_topic['/clock']):
        assert (rec.message.clock.sec, rec.message.clock.nanosec) == (100, k * 1_000_000)

    for rec in messages:
        stamp = rec.message.clock if rec.topic == '/clock' else rec.message.header.stamp
        stamp_ns = stamp.sec * 10**9 + stamp.nanosec
        if timestamp_source == 'header':
            assert rec.timestamp_ns == stamp_ns
        else:
            assert start_ns <= rec.timestamp_ns <= end_ns

    metadata = (bag / 'metadata.yaml').read_text()
    assert metadata.count('RIHS01_') == len(TYPES)
    assert 'storage_identifier: mcap' in metadata


# Publishes PlantState at ~1 kHz until killed; says so once `announce` messages are out.
STREAMER = textwrap.dedent('''
    import sys, time
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from ffr_msgs.msg import PlantState

    announce = int(sys.argv[1])
    rclpy.init()
    node = Node('recorder_test_streamer')
    pub = node.create_publisher(
        PlantState, 'plant/state', QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    while pub.get_subscription_count() == 0:
        time.sleep(0.01)
    start = time.monotonic()
    for k in range(60_000):
        pub.publish(PlantState(tick=k))
        if k + 1 == announce:
            print(f'published {announce}', flush=True)
        while time.monotonic() < start + (k + 1) * 1e-3:
            time.sleep(2e-4)
''')


def test_recorder_stopped_mid_stream_keeps_everything_published_before(tmp_path):
    """SIGINT while a 1 kHz stream runs: the bag holds ticks 0..M-1 without a gap, M at least
    the number published before the signal, and M equals the count the recorder logged."""
    announce = 300
    bag = tmp_path / 'bag'
    (tmp_path / 'stream.py').write_text(STREAMER)
    env = ros_environment(domain_id_for('recorder-stream'))
    with ProcessGroup(env, tmp_path / 'logs') as group:
        group.start('recorder', [
            RECORDER, '--ros-args', '-p', f'bag_path:={bag}', '-p', 'topics:=[plant/state]',
            '-p', 'topic_types:=[ffr_msgs/msg/PlantState]'])
        wait_for_log(group, 'recorder', 'recording [', 1, timeout_s=15)
        group.start('stream', [sys.executable, str(tmp_path / 'stream.py'), str(announce)])
        wait_for_log(group, 'stream', f'published {announce}', 1, timeout_s=20)
        assert group.stop('recorder', signal.SIGINT) == 0, group.log('recorder')
        log = group.log('recorder')
    ticks = [r.message.tick for r in read_messages(bag)]
    assert len(ticks) >= announce
    assert ticks == list(range(len(ticks)))
    assert f"'/plant/state': {len(ticks)}" in log


def test_recorder_refuses_an_existing_bag_folder(tmp_path):
    """A bag_path that exists is refused at start, naming the parameter, and left untouched."""
    existing = tmp_path / 'bag'
    existing.mkdir()
    (existing / 'keep.txt').write_text('earlier run')
    env = ros_environment(domain_id_for('recorder-refuse'))
    with ProcessGroup(env, tmp_path / 'logs') as group:
        process = group.start('recorder', [
            RECORDER, '--ros-args', '-p', f'bag_path:={existing}', '-p', 'topics:=[plant/imu]'])
        assert process.wait(timeout=20) == 2
        assert 'bag_path' in group.log('recorder') and 'already exists' in group.log('recorder')
    assert sorted(p.name for p in existing.iterdir()) == ['keep.txt']


def test_bag_reader_round_trip_and_missing_topic(tmp_path):
    """A bag written directly with rosbags reads back through bag_io with equal values and
    timestamps; asking for a topic the bag lacks raises BagReadError naming it."""
    typestore = bench_typestore(['ffr_msgs/msg/Energy'])
    energy = typestore.types['ffr_msgs/msg/Energy']
    header = typestore.types['std_msgs/msg/Header']
    stamp = typestore.types['builtin_interfaces/msg/Time']
    bag = tmp_path / 'bag'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection('/plant/energy', 'ffr_msgs/msg/Energy',
                                           typestore=typestore)
        for k in range(5):
            msg = energy(header=header(stamp=stamp(sec=k, nanosec=0), frame_id=''),
                         kinetic=10.0 * k, elastic=0.5, external_work=-1.0, total=10.0 * k + 1.5)
            writer.write(connection, 1_000 + k, typestore.serialize_cdr(msg, energy.__msgtype__))
    records = read_messages(bag)
    assert [(r.timestamp_ns, r.message.kinetic, r.message.header.stamp.sec) for r in records] == [
        (1_000 + k, 10.0 * k, k) for k in range(5)]
    with pytest.raises(BagReadError, match='plant/torque'):
        read_messages(bag, ['/plant/torque'])
