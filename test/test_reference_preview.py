"""The guidance node's reference preview and the controller's pairing by tick and stamp.

The nodes run in this process on a private ROS_DOMAIN_ID; their publishers are replaced by
recorders of the bytes they would send, and states and references are handed to their
callbacks as the wire bytes a subscription delivers. What must hold:

- with ``preview_next_tick`` and a profile whose reference depends on time alone, the state of
  tick 0 is answered with the references of ticks 0 and 1, each later state with the reference
  of the next tick only, none past ``last_tick``; each previewed reference equals the profile's
  reference at its stamp (t_k + one control period, exact in ns);
- a profile that depends on the state (detumbling, which latches the attitude it holds) answers
  each state with its own reference even with ``preview_next_tick``;
- a guidance whose control rate is not the plant's notices the first wrongly stamped preview,
  answers that state at once and previews no more;
- the controller answers a state only with the reference of the same tick and stamp: a
  reference of that tick with another stamp is not used, the one that matches is.
"""
from __future__ import annotations

import sys
from pathlib import Path


import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import node_class  # noqa: E402
import rclpy

from ffr.scenario.factory import build_guidance
from ffr_ros import wire
from ffr_ros.processes import domain_id_for

PERIOD_NS = 10_000_000
SYNC = ['profile:=synchronisation', 'target_rates_deg_s:=[3.5, 3.5, 3.5]']


class SentBytes:
    """Stands in for a publisher: keeps what would have been sent."""

    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def publish(self, data: bytes) -> None:
        self.sent.append(data)

    def get_subscription_count(self) -> int:
        return 1


@pytest.fixture
def ros(monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id_for('reference-preview')))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    made = []

    def node(cls, parameters):
        rclpy.init(args=['--ros-args', *[a for p in parameters for a in ('-p', p)]])
        made.append(cls())
        return made[-1]

    yield node
    for n in made:
        n.destroy_node()
    if rclpy.ok():
        rclpy.shutdown()


def _state(tick: int, t_ns: int, rates=(0.01, -0.02, 0.03)) -> bytes:
    return wire.plant_state(np.array([0.0, 0.0, 0.0, 1.0]), np.array(rates), np.zeros(3), np.zeros(3),
                            tick, t_ns, 'base_link')


def _guidance(ros, *parameters):
    node = ros(node_class('guidance_node', 'GuidanceNode'), [*parameters, 'wait_for_subscribers:=0'])
    node.reference_pub = SentBytes()
    return node


def _sent(node) -> list[tuple[int, int]]:
    return [(r.tick, r.stamp_ns) for r in map(wire.decode_reference, node.reference_pub.sent)]


def test_preview_answers_each_state_with_the_next_reference(ros):
    node = _guidance(ros, *SYNC, 'preview_next_tick:=true', 'control_rate_hz:=100.0', 'last_tick:=3')
    t0 = 7 * PERIOD_NS
    for k in range(4):
        node._on_state(_state(k, t0 + k * PERIOD_NS))
    assert _sent(node) == [(0, t0), (1, t0 + PERIOD_NS), (2, t0 + 2 * PERIOD_NS), (3, t0 + 3 * PERIOD_NS)]
    profile = build_guidance({'profile': 'synchronisation', 'target_rates_deg_s': [3.5, 3.5, 3.5]})
    for data in node.reference_pub.sent:
        got = wire.decode_reference(data)
        want = profile.reference(got.stamp_ns / 1e9)
        np.testing.assert_array_equal(got.q_RN, want.q_RN)
        np.testing.assert_array_equal(got.omega_RN_R, want.omega_RN_R)
        np.testing.assert_array_equal(got.omega_dot_RN_R, want.omega_dot_RN_R)


def test_state_dependent_profile_is_not_previewed(ros):
    node = _guidance(ros, 'profile:=detumbling', 'angle_reference:=hold', 'preview_next_tick:=true')
    for k in range(3):
        node._on_state(_state(k, k * PERIOD_NS))
    assert _sent(node) == [(0, 0), (1, PERIOD_NS), (2, 2 * PERIOD_NS)]


def test_preview_stops_when_the_control_rate_is_not_the_plants(ros):
    node = _guidance(ros, *SYNC, 'preview_next_tick:=true', 'control_rate_hz:=50.0')
    for k in range(3):
        node._on_state(_state(k, k * PERIOD_NS))
    # tick 1 was previewed at 20 ms; its state came at 10 ms: answered then, no preview after it
    assert _sent(node) == [(0, 0), (1, 2 * PERIOD_NS), (1, PERIOD_NS), (2, 2 * PERIOD_NS)]
    assert node.preview is False


def test_bad_preview_parameters_are_refused_by_name(ros):
    from ffr_ros.node_parameters import NodeParameterError
    GuidanceNode = node_class('guidance_node', 'GuidanceNode')
    with pytest.raises(NodeParameterError, match=r'guidance_node\.control_rate_hz'):
        ros(GuidanceNode, [*SYNC, 'control_rate_hz:=300.0'])
    rclpy.shutdown()
    with pytest.raises(NodeParameterError, match=r'guidance_node\.preview_next_tick'):
        ros(GuidanceNode, [*SYNC, 'preview_next_tick:=sometimes'])


def test_controller_pairs_state_and_reference_by_tick_and_stamp(ros):
    node = ros(node_class('controller_node', 'ControllerNode'), ['law:=pd', 'strategy:=full_state', 'wait_for_subscribers:=0'])
    node.torque_pub, node.status_pub = SentBytes(), SentBytes()
    profile = build_guidance({'profile': 'synchronisation'})

    def reference(tick: int, t_ns: int) -> bytes:
        ref = profile.reference(t_ns / 1e9)
        return wire.reference(ref.omega_RN_R, ref.theta_R, ref.q_RN, ref.omega_dot_RN_R, ref.phase, tick, t_ns,
                              'base_link')

    node._on_reference(reference(1, 2 * PERIOD_NS))  # tick 1 previewed with a wrong stamp
    node._on_state(_state(1, PERIOD_NS))
    assert node.torque_pub.sent == []
    node._on_reference(reference(1, PERIOD_NS))
    assert [wire.decode_vector3_stamped(d).stamp_ns for d in node.torque_pub.sent] == [PERIOD_NS]
