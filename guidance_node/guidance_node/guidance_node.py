"""ROS 2 node `guidance_node`: publishes the rigid-body attitude reference of every control tick.

It builds the guidance profile with ``ffr.controller_factory.build_guidance`` from its section of
the scenario file. For each ``plant/state`` message (control tick k) it lets the profile
observe the state, as the batch loop does (the detumbling profiles latch the attitude they
hold from it), and publishes ``guidance/reference`` stamped with the state's time and tick.
It reacts to the state message, not to a timer, so it runs at the pace the plant sets in
either timing mode.
"""
from __future__ import annotations

import sys

from rclpy.node import Node

from ffr.controller_factory import build_guidance
from ffr_msgs.msg import PlantState
from ffr_msgs.msg import Reference as ReferenceMsg
from ffr_plant_node import contract, wire
from ffr_plant_node.node_parameters import (
    GUIDANCE_SPECS,
    QOS_DEPTH_SPEC,
    ParameterSpec,
    check_integer,
    check_topic,
    declare,
    library_section,
    log_configuration,
    topic_spec,
)
from ffr_plant_node.responder_main import serve_until_signal

NODE_NAME = 'guidance_node'

SPECS = GUIDANCE_SPECS + (
    QOS_DEPTH_SPEC,
    topic_spec('state_topic', contract.STATE_TOPIC, 'the hub state it observes'),
    topic_spec('reference_topic', contract.REFERENCE_TOPIC, 'the reference it publishes'),
    ParameterSpec('wait_for_subscribers', 'matched subscriptions of its reference publisher before it answers '
                  '(states arriving earlier are held and answered then)', 'an integer >= 0', 0),
)


class GuidanceNode(Node):
    """Reference publisher of one scenario (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        values = declare(self, SPECS)
        log_configuration(self, values, SPECS)
        section = library_section(values)
        self.guidance = build_guidance(section)
        self.guidance.reset()
        qos = contract.loop_qos(check_integer(NODE_NAME, values, 'qos_depth', 1))
        self.reference_pub = self.create_publisher(
            ReferenceMsg, check_topic(NODE_NAME, values, 'reference_topic'), qos)
        # Raw bytes in and out, unpacked and packed by `wire` (see there why not message objects).
        self.create_subscription(PlantState, check_topic(NODE_NAME, values, 'state_topic'), self._on_state, qos,
                                 raw=True)
        self.references = 0
        self.wait_for_subscribers = check_integer(NODE_NAME, values, 'wait_for_subscribers', 0)
        self.ready = False
        self.pending: list[bytes] = []
        self.get_logger().info(f'guidance profile {type(self.guidance).__name__}')

    def _on_state(self, data: bytes) -> None:
        self.pending.append(data)
        self.flush()

    def flush(self) -> None:
        """Answer the held states once every expected reader of the reference is matched.

        A reference published before the controller's or the recorder's reader is matched would
        be lost to it; the plant waits for tick 0's torque, so holding the answer is safe.
        """
        if not self.ready:
            self.ready = self.reference_pub.get_subscription_count() >= self.wait_for_subscribers
            if not self.ready:
                return
        while self.pending:
            self._answer(self.pending.pop(0))

    def _answer(self, data: bytes) -> None:
        try:
            msg = wire.decode_plant_state(data)
        except wire.WireFormatError as error:
            self.get_logger().error(f'plant state ignored: {error}', throttle_duration_sec=1.0)
            return
        state = contract.hub_state_of(msg)
        self.guidance.observe(state)
        ref = self.guidance.reference(state.t)
        self.reference_pub.publish(wire.reference(
            ref.omega_RN_R, ref.theta_R, ref.q_RN, ref.omega_dot_RN_R, str(ref.phase), msg.tick, msg.stamp_ns,
            msg.frame_id))
        self.references += 1


def main(args: list[str] | None = None) -> int:
    """Console script ``guidance_node``: publish references until a signal."""
    return serve_until_signal(GuidanceNode, NODE_NAME, args, lambda node: (node.reference_pub,),
                              lambda node: f'{node.references} references published')


if __name__ == '__main__':
    sys.exit(main())
