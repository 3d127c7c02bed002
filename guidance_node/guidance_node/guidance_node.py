"""ROS 2 node `guidance_node`: publishes the rigid-body attitude reference of every control tick.

It builds the guidance profile with ``ffr.scenario.factory.build_guidance`` from its section of
the scenario file. For each ``plant/state`` message (control tick k) it lets the profile
observe the state, as the batch loop does (the detumbling profiles latch the attitude they
hold from it), and publishes ``guidance/reference`` stamped with the state's time and tick.
It reacts to the state message, not to a timer, so it runs at the pace the plant sets in
either timing mode.

Preview (``preview_next_tick``, off unless the run script turns it on): when the profile's
reference is a function of time alone (``state_independent``, e.g. synchronisation with the
tumbling target), the reference of tick k + 1 is published as soon as the state of tick k has
been answered, stamped t_k + one control period (``control_rate_hz``). The controller pairs
state and reference by tick and stamp, so in lock-step the guidance is then off the loop's
critical path (plant -> controller -> plant) and the trajectory is the same. The state of each
tick still checks the preview: a state whose stamp is not the one previewed (a control rate
that differs from the plant's) is answered at once, and previewing stops with a warning. No
reference is previewed past ``last_tick``, so the bag holds one reference per state.

Before tick 0 the profile computes what it can ahead (``prepare``: the tumbling target is
propagated over the whole run when ``last_tick`` is known, else over its first segment).
"""
from __future__ import annotations

import sys
import time

from rclpy.node import Node

from ffr.scenario.factory import ParameterError, build_guidance, control_period
from ffr.schema.scenario import GUIDANCE_SECTION
from ffr_msgs.msg import PlantState
from ffr_msgs.msg import Reference as ReferenceMsg
from ffr_ros import convert, stamps, topics, wire
from ffr_ros.node_parameters import (
    NodeParameterError,
    check,
    check_topic,
    declare,
    library_section,
    log_configuration,
    section_specs,
    topic_spec,
)
from ffr_ros.qos import loop_qos
from ffr_ros.responder_main import serve_until_signal

NODE_NAME = 'guidance_node'

# The file keys and the node-only keys (set by run_scenario.sh on the command line) come from
# the schema, ffr.schema.scenario.GUIDANCE_SECTION.
SPECS = section_specs(GUIDANCE_SECTION) + (
    topic_spec('state_topic', topics.STATE_TOPIC, 'the hub state it observes'),
    topic_spec('reference_topic', topics.REFERENCE_TOPIC, 'the reference it publishes'),
)
COMMAND_LINE_SPECS = section_specs(GUIDANCE_SECTION, node_only=True)


class GuidanceNode(Node):
    """Reference publisher of one scenario (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        specs = SPECS + COMMAND_LINE_SPECS
        values = declare(self, specs)
        log_configuration(self, values, specs)
        section = library_section(values, COMMAND_LINE_SPECS)
        self.guidance = build_guidance(section)
        self.guidance.reset()
        qos = loop_qos(check(NODE_NAME, values, GUIDANCE_SECTION['qos_depth']))
        self.reference_pub = self.create_publisher(
            ReferenceMsg, check_topic(NODE_NAME, values, 'reference_topic'), qos)
        # Raw bytes in and out, unpacked and packed by `wire` (see there why not message objects).
        self.create_subscription(PlantState, check_topic(NODE_NAME, values, 'state_topic'), self._on_state, qos,
                                 raw=True)
        self.references = 0
        self.wait_for_subscribers = check(NODE_NAME, values, GUIDANCE_SECTION['wait_for_subscribers'])
        self.ready = False
        self.pending: list[bytes] = []
        preview = check(NODE_NAME, values, GUIDANCE_SECTION['preview_next_tick'])
        try:
            self.period_ns = stamps.period_ns(
                control_period({'control_rate_hz': values['control_rate_hz']}, section=NODE_NAME))
        except ParameterError as error:  # a node parameter of this node, as the others it refuses
            raise NodeParameterError(str(error)) from None
        self.preview = preview and self.guidance.state_independent
        self.last_tick = check(NODE_NAME, values, GUIDANCE_SECTION['last_tick'])
        # (tick, stamp) of the reference published ahead, None when the next state is answered on arrival.
        self.previewed: tuple[int, int] | None = None
        # Whatever the profile can compute ahead (the target's propagation: some 40 ms per 200 s
        # segment) is computed before tick 0, for the whole run when its length is known: in real
        # time a segment computed mid-run delays four ticks' answers past their deadlines.
        until_s = (max(self.last_tick, 1) * self.period_ns) / stamps.NS_PER_S
        started = time.perf_counter()
        self.guidance.prepare(until_s)
        self.get_logger().info(f'profile prepared up to t = {until_s:g} s in {time.perf_counter() - started:.3f} s')
        self.get_logger().info(
            f'guidance profile {type(self.guidance).__name__}; '
            + ('the reference of each next tick is published ahead' if self.preview else
               'each reference answers its state' + (' (no preview: the reference depends on the state)'
                                                      if preview else '')))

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
        state = convert.hub_state_of(msg)
        self.guidance.observe(state)
        previewed, self.previewed = self.previewed, None
        if previewed != (msg.tick, msg.stamp_ns):
            # Not previewed (tick 0, a lost state, a replay that restarted) or previewed wrong.
            if previewed is not None and previewed[0] == msg.tick:
                self.preview = False
                self.get_logger().warning(
                    f'state of tick {msg.tick} stamped {msg.stamp_ns} ns, its reference was previewed at '
                    f'{previewed[1]} ns: control_rate_hz differs from the plant\'s; preview stopped')
            self._publish(msg.tick, msg.stamp_ns, msg.frame_id)
        if self.preview and (self.last_tick < 0 or msg.tick < self.last_tick):
            self.previewed = (msg.tick + 1, msg.stamp_ns + self.period_ns)
            self._publish(*self.previewed, msg.frame_id)

    def _publish(self, tick: int, t_ns: int, frame_id: str) -> None:
        ref = self.guidance.reference(t_ns / stamps.NS_PER_S)
        self.reference_pub.publish(wire.reference(
            ref.omega_RN_R, ref.theta_R, ref.q_RN, ref.omega_dot_RN_R, str(ref.phase), tick, t_ns, frame_id))
        self.references += 1


def main(args: list[str] | None = None) -> int:
    """Console script ``guidance_node``: publish references until a signal."""
    return serve_until_signal(GuidanceNode, NODE_NAME, args, lambda node: (node.reference_pub,),
                              lambda node: f'{node.references} references published')


if __name__ == '__main__':
    sys.exit(main())
