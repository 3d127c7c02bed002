"""The ROS 2 Jazzy environment of the venv: rclpy, the ffr_msgs interface package, DDS on this host.

Nodes run as real processes on a domain id of their own (1..100, from the pid and test name),
with discovery restricted to this host; every process a test starts is stopped when it ends.
"""
from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore

from ffr_bag.bag_io import bench_typestore, find_msg_file
from ffr_ros.processes import ProcessGroup, domain_id_for, ros_environment

REPO = Path(__file__).resolve().parents[1]
FFR_MSG_TYPES = ['PlantState', 'PanelState', 'PanelStates', 'Energy', 'Reference',
                 'ControllerStatus']


def pinned_version(constraints: Path, name: str) -> str:
    """Return the version pinned for `name` in a constraints file."""
    match = re.search(rf'^{re.escape(name)}==(\S+)$', constraints.read_text(), re.MULTILINE)
    assert match, f'{name} is not pinned in {constraints}'
    return match.group(1)


def test_rclpy_and_numpy_come_from_this_venv_at_the_pinned_versions():
    """rclpy, the Fast DDS middleware and numpy are the venv's own, numpy at the core pin."""
    assert Path(rclpy.__file__).is_relative_to(sys.prefix)
    from rclpy.utilities import get_rmw_implementation_identifier
    assert get_rmw_implementation_identifier() == 'rmw_fastrtps_cpp'
    assert np.__version__ == pinned_version(REPO / 'constraints.txt', 'numpy')


def _filled(name: str):
    """Return an ffr_msgs message of type `name` with every field set to a distinct value."""
    from geometry_msgs.msg import Point, Quaternion, Vector3

    import ffr_msgs.msg as m

    def vec(a: float) -> Vector3:
        return Vector3(x=a, y=-2.0 * a, z=a / 3.0)

    def header(msg) -> None:
        msg.header.stamp.sec = 1234
        msg.header.stamp.nanosec = 567_000_000
        msg.header.frame_id = 'hub'

    quat = Quaternion(x=0.1, y=-0.2, z=0.3, w=math.sqrt(1.0 - 0.14))
    panel = m.PanelState(name='solar_array_1', tip_position_n=Point(x=12.5, y=-0.25, z=3.0),
                         tip_deflection_b=vec(0.0125), tip_velocity_n=vec(-0.75))
    if name == 'PanelState':
        return panel
    msg = getattr(m, name)()
    header(msg)
    if name == 'PlantState':
        msg.omega_bn_b, msg.omega_dot_bn_b, msg.theta_pseudo = vec(0.05), vec(-1e-4), vec(0.3)
        msg.q_bn, msg.tick = quat, 2**40 + 7
    elif name == 'PanelStates':
        other = m.PanelState(name='solar_array_2', tip_deflection_b=vec(-0.5))
        msg.panels = [panel, other]
    elif name == 'Energy':
        msg.kinetic, msg.elastic, msg.external_work = 1.5e3, 2.25, -7.0
        msg.total = msg.kinetic + msg.elastic - msg.external_work
    elif name == 'Reference':
        msg.omega_rn_r, msg.theta_pseudo_r, msg.omega_dot_rn_r = vec(0.04), vec(-0.1), vec(1e-3)
        msg.q_rn, msg.phase, msg.tick = quat, 'detumble', 99
    elif name == 'ControllerStatus':
        msg.mode, msg.saturated = 'full_state', [True, False, True]
        msg.rate_error, msg.angle_error = vec(1e-3), vec(-2e-2)
        msg.torque_unsaturated_b, msg.tick = vec(0.6), 3
    return msg


def _as_plain(value):
    """Nested plain-Python view of an rclpy or rosbags message, for comparing the two."""
    if hasattr(value, 'get_fields_and_field_types'):
        return {k: _as_plain(getattr(value, k)) for k in value.get_fields_and_field_types()}
    if hasattr(value, '__msgtype__'):
        return {k: _as_plain(getattr(value, k)) for k in value.__dataclass_fields__
                if k != '__msgtype__'}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_as_plain(v) for v in value]
    if isinstance(value, (np.bool_, np.integer, np.floating)):
        return value.item()
    return value


@pytest.mark.parametrize('name', FFR_MSG_TYPES)
def test_ffr_msgs_round_trip_and_decode_independently(name):
    """Serialise with rclpy: rclpy gets back an equal message, and rosbags' independent CDR
    decoder (types parsed from the installed .msg text) reads the same values, exactly."""
    msg = _filled(name)
    raw = serialize_message(msg)
    assert deserialize_message(raw, type(msg)) == msg
    msgtype = f'ffr_msgs/msg/{name}'
    decoded = bench_typestore([msgtype]).deserialize_cdr(raw, msgtype)
    assert _as_plain(decoded) == _as_plain(msg)


@pytest.mark.parametrize('name', FFR_MSG_TYPES)
def test_rosbags_type_hash_equals_the_rosidl_generated_hash(name):
    """The RIHS01 hash rosbags computes from the .msg text equals the one rosidl generated at
    build time, so bags carry the hash a Jazzy `ros2 bag` expects."""
    msgtype = f'ffr_msgs/msg/{name}'
    generated = json.loads(find_msg_file(msgtype).with_suffix('.json').read_text())
    expected = {h['type_name']: h['hash_string'] for h in generated['type_hashes']}[msgtype]
    assert bench_typestore([msgtype]).hash_rihs01(msgtype) == expected


def test_imu_covariance_is_a_numpy_float64_array():
    """The generated Python code of a fixed-size float64 array works with the pinned numpy."""
    from sensor_msgs.msg import Imu
    msg = Imu()
    msg.orientation_covariance = np.arange(9, dtype=np.float64) * 0.5
    back = deserialize_message(serialize_message(msg), Imu)
    assert isinstance(back.orientation_covariance, np.ndarray)
    assert back.orientation_covariance.dtype == np.float64
    np.testing.assert_array_equal(back.orientation_covariance, np.arange(9) * 0.5)
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    decoded = jazzy.deserialize_cdr(serialize_message(msg), 'sensor_msgs/msg/Imu')
    np.testing.assert_array_equal(decoded.orientation_covariance, np.arange(9) * 0.5)


def test_field_check_refuses_an_int_in_a_float_field():
    """With ROS_PYTHON_CHECK_FIELDS=1 (set by the bench's environment) an int assigned to a
    float64 field raises instead of being sent as garbage."""
    code = textwrap.dedent('''
        from ffr_msgs.msg import Energy
        msg = Energy()
        msg.kinetic = 1.0
        try:
            msg.elastic = 3
        except AssertionError:
            print('refused')
    ''')
    out = subprocess.run([sys.executable, '-c', code], env=ros_environment(domain_id_for('check')),
                         capture_output=True, text=True, timeout=30, check=True)
    assert out.stdout.strip() == 'refused', out.stderr


PUBLISHER = textwrap.dedent('''
    import sys, time
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.duration import Duration
    from ffr_msgs.msg import PlantState

    count = int(sys.argv[1])
    rclpy.init()
    node = Node('env_test_publisher')
    qos = QoSProfile(depth=count, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(PlantState, 'plant/state', qos)
    deadline = time.monotonic() + 20.0
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    for k in range(count):
        msg = PlantState(tick=k)
        msg.omega_bn_b.x = 0.001 * k
        msg.theta_pseudo.z = -0.5 * k
        pub.publish(msg)
    pub.wait_for_all_acked(Duration(seconds=10))
    node.destroy_node()
    rclpy.try_shutdown()
''')

SUBSCRIBER = textwrap.dedent('''
    import json, sys, time
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.experimental import EventsExecutor
    from ffr_msgs.msg import PlantState

    count, out = int(sys.argv[1]), sys.argv[2]
    rclpy.init()
    node = Node('env_test_subscriber')
    got = []
    qos = QoSProfile(depth=count, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(PlantState, 'plant/state',
                             lambda m: got.append([m.tick, m.omega_bn_b.x, m.theta_pseudo.z]), qos)
    executor = EventsExecutor()
    executor.add_node(node)
    deadline = time.monotonic() + 25.0
    while len(got) < count and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    with open(out, 'w') as f:
        json.dump(got, f)
    node.destroy_node()
    rclpy.try_shutdown()
''')


def test_publisher_and_subscriber_processes_exchange_every_message(tmp_path):
    """Two processes on a private domain: all N reliable messages arrive once, in order, with
    their float values bit-exact (CDR carries IEEE doubles unchanged)."""
    count = 200
    (tmp_path / 'pub.py').write_text(PUBLISHER)
    (tmp_path / 'sub.py').write_text(SUBSCRIBER)
    result = tmp_path / 'received.json'
    env = ros_environment(domain_id_for('pubsub'))
    with ProcessGroup(env, tmp_path / 'logs') as group:
        group.start('sub', [sys.executable, str(tmp_path / 'sub.py'), str(count), str(result)])
        group.start('pub', [sys.executable, str(tmp_path / 'pub.py'), str(count)])
        assert group.processes['pub'].wait(timeout=30) == 0, group.log('pub')
        assert group.processes['sub'].wait(timeout=30) == 0, group.log('sub')
    received = json.loads(result.read_text())
    assert received == [[k, 0.001 * k, -0.5 * k] for k in range(count)]
