"""The loop's hand-packed CDR bytes (ffr_ros.wire) against the middleware's own serializer.

The nodes publish `wire`'s bytes and read raw subscriptions with it, so any byte it gets wrong
would reach every DDS peer. Each encoder's bytes must deserialize (rclpy, the middleware's
C serializer) to exactly the message the object-building functions of `ffr_ros.convert` make,
and each decoder must read back exactly what rclpy serialized, in either byte order.
"""
from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import Vector3Stamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from ffr.gnc.guidance import Reference
from ffr.plant.interface import HubState
from ffr_bag.bag_io import bench_typestore
from ffr_msgs.msg import ControllerStatus, Energy, PanelStates, PlantState
from ffr_msgs.msg import Reference as ReferenceMsg
from ffr_ros import convert, stamps, wire

# Frame ids of every length mod 4 and 8 (the padding before the first float64 differs), and
# an empty one; times on both sides of a whole second.
FRAMES = ['base_link', 'b', 'ab', 'abc', 'abcd', 'abcdefg', '']
TIMES_NS = [0, 999_999_999, 12_345_678_901]


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


def random_state(rng) -> HubState:
    return HubState(t=0.0, q_BN=rng.normal(size=4), omega_BN_B=rng.normal(size=3),
                    omega_dot_BN_B=rng.normal(size=3), theta_pseudo=rng.normal(size=3))


def random_reference(rng, phase: str) -> Reference:
    return Reference(t=0.0, omega_RN_R=rng.normal(size=3), theta_R=rng.normal(size=3), q_RN=rng.normal(size=4),
                     omega_dot_RN_R=rng.normal(size=3), phase=phase)


@pytest.mark.parametrize('frame', FRAMES)
@pytest.mark.parametrize('t_ns', TIMES_NS)
def test_encoders_give_the_messages_convert_builds(frame, t_ns, rng):
    state = random_state(rng)
    assert deserialize_message(wire.clock(t_ns), Clock) == Clock(clock=stamps.stamp_from_ns(t_ns))
    packed = wire.plant_state(state.q_BN, state.omega_BN_B, state.omega_dot_BN_B, state.theta_pseudo, 42, t_ns, frame)
    assert deserialize_message(packed, PlantState) == convert.plant_state_msg(state, 42, t_ns, frame)
    assert deserialize_message(wire.imu(state.q_BN, state.omega_BN_B, t_ns, frame), Imu) == \
        convert.imu_msg(state, t_ns, frame)
    noisy = deserialize_message(wire.imu(state.q_BN, state.omega_BN_B, t_ns, frame, 3e-6, 2e-8), Imu)
    assert noisy == convert.imu_msg(state, t_ns, frame, 3e-6, 2e-8)
    np.testing.assert_array_equal(np.reshape(noisy.orientation_covariance, (3, 3)), 3e-6 * np.eye(3))
    np.testing.assert_array_equal(np.reshape(noisy.angular_velocity_covariance, (3, 3)), 2e-8 * np.eye(3))
    assert noisy.linear_acceleration_covariance[0] == -1.0
    torque = rng.normal(size=3) * 100.0
    assert deserialize_message(wire.vector3_stamped(torque, t_ns, frame), Vector3Stamped) == \
        convert.torque_msg(torque, t_ns, frame)
    energy = dict(zip(('kinetic', 'elastic', 'external_work', 'total'), rng.normal(size=4).tolist()))
    assert deserialize_message(wire.energy(energy, t_ns, frame), Energy) == convert.energy_msg(energy, t_ns, frame)
    for phase in ('', 'synchronisation', 'rate_damping'):
        ref = random_reference(rng, phase)
        packed = wire.reference(ref.omega_RN_R, ref.theta_R, ref.q_RN, ref.omega_dot_RN_R, phase, 7, t_ns, frame)
        assert deserialize_message(packed, ReferenceMsg) == convert.reference_msg(ref, 7, t_ns, frame)
        saturated = rng.random(3) > 0.5
        errors = rng.normal(size=(3, 3))
        packed = wire.controller_status(phase, saturated, *errors, 9, t_ns, frame)
        assert deserialize_message(packed, ControllerStatus) == \
            convert.status_msg(phase, saturated, *errors, 9, t_ns, frame)


@pytest.mark.parametrize('names', [(), ('panel',), ('chaser_panel', 'envisat_panel_x')])
def test_panel_states_with_any_number_of_panels(names, rng):
    tips = {name: rng.normal(size=3) for name in names}
    positions = {name: rng.normal(size=3) for name in names[:1]}  # a panel without a position: zeros
    velocities = {name: rng.normal(size=3) for name in names[1:]}
    packed = wire.panel_states(tips, positions, velocities, 5_000_000, 'base_link')
    assert deserialize_message(packed, PanelStates) == \
        convert.panels_msg(tips, positions, velocities, 5_000_000, 'base_link')


@pytest.mark.parametrize('frame', FRAMES)
def test_decoders_read_what_rclpy_serialized(frame, rng):
    state = random_state(rng)
    decoded = wire.decode_plant_state(serialize_message(convert.plant_state_msg(state, 3, 1_500_000_000, frame)))
    assert (decoded.stamp_ns, decoded.frame_id, decoded.tick) == (1_500_000_000, frame, 3)
    for got, expected in ((decoded.q_BN, state.q_BN), (decoded.omega_BN_B, state.omega_BN_B),
                          (decoded.omega_dot_BN_B, state.omega_dot_BN_B), (decoded.theta_pseudo, state.theta_pseudo)):
        np.testing.assert_array_equal(got, expected)
    hub = convert.hub_state_of(decoded)
    assert hub.t == convert.hub_state_from_msg(convert.plant_state_msg(state, 3, 1_500_000_000, frame)).t

    ref = random_reference(rng, 'hold')
    decoded_ref = wire.decode_reference(serialize_message(convert.reference_msg(ref, 4, 20_000_000, frame)))
    assert (decoded_ref.stamp_ns, decoded_ref.frame_id, decoded_ref.phase, decoded_ref.tick) == \
        (20_000_000, frame, 'hold', 4)
    np.testing.assert_array_equal(decoded_ref.q_RN, ref.q_RN)
    np.testing.assert_array_equal(decoded_ref.omega_dot_RN_R, ref.omega_dot_RN_R)

    torque = rng.normal(size=3)
    command = wire.decode_vector3_stamped(serialize_message(convert.torque_msg(torque, 10, frame)))
    assert (command.stamp_ns, command.frame_id) == (10, frame)
    np.testing.assert_array_equal(command.vector, torque)


def test_decoders_read_big_endian_cdr():
    """A big-endian flight computer (LEON, PowerPC) sends CDR_BE: the plant must read it too."""
    store = bench_typestore(['ffr_msgs/msg/PlantState'])
    Vector3Stamped_ = store.types['geometry_msgs/msg/Vector3Stamped']
    Header = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    Vector3 = store.types['geometry_msgs/msg/Vector3']
    msg = Vector3Stamped_(header=Header(stamp=Time(sec=2, nanosec=30_000_000), frame_id='base_link'),
                          vector=Vector3(x=1.5, y=-2.25, z=1e-300))
    big = bytes(store.serialize_cdr(msg, 'geometry_msgs/msg/Vector3Stamped', little_endian=False))
    assert big[:2] == b'\x00\x00'
    command = wire.decode_vector3_stamped(big)
    assert (command.stamp_ns, command.frame_id) == (2_030_000_000, 'base_link')
    np.testing.assert_array_equal(command.vector, [1.5, -2.25, 1e-300])


@pytest.mark.parametrize('data', [b'', b'\x00\x01', b'\x00\x01\x00\x00\x01\x00\x00\x00',
                                  b'\x00\x01\x00\x00' + b'\x00' * 8 + b'\xff\xff\x00\x00abc'])
def test_bytes_that_are_no_message_raise_wire_format_error(data):
    with pytest.raises(wire.WireFormatError):
        wire.decode_vector3_stamped(data)
    with pytest.raises(wire.WireFormatError):
        wire.decode_plant_state(data)


@pytest.mark.parametrize('little_endian', [True, False])
@pytest.mark.parametrize('sec, nanosec', [(0, 0), (0, 1), (2, 30_000_000), (-1, 999_999_999), (2**31 - 1, 5)])
def test_stamp_alone_is_the_stamp_of_the_whole_decode(sec, nanosec, little_endian):
    """The plant's flood filter reads the stamp alone: the same ns as the full decode, either byte order."""
    store = bench_typestore(['ffr_msgs/msg/PlantState'])
    types = store.types
    msg = types['geometry_msgs/msg/Vector3Stamped'](
        header=types['std_msgs/msg/Header'](stamp=types['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec),
                                            frame_id='base_link'),
        vector=types['geometry_msgs/msg/Vector3'](x=1.0, y=2.0, z=3.0))
    data = bytes(store.serialize_cdr(msg, 'geometry_msgs/msg/Vector3Stamped', little_endian=little_endian))
    assert wire.decode_stamp_ns(data) == wire.decode_vector3_stamped(data).stamp_ns == sec * 10**9 + nanosec


@pytest.mark.parametrize('data', [b'', b'\x00\x01', b'\x00\x01\x00\x00\x01\x00\x00\x00'])
def test_stamp_alone_of_bytes_too_short_raises_wire_format_error(data):
    with pytest.raises(wire.WireFormatError):
        wire.decode_stamp_ns(data)


def test_stamp_alone_refuses_a_stamp_that_is_not_normalised():
    data = b'\x00\x01\x00\x00' + (5).to_bytes(4, 'little') + (10**9).to_bytes(4, 'little')
    with pytest.raises(wire.StampError, match='nanosec = 1000000000'):
        wire.decode_stamp_ns(data)
