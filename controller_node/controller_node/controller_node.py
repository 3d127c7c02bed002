"""ROS 2 node `controller_node`: attitude control law and saturation of a scenario.

It builds the control law (PD / NDI / INDI with the rate-damping mode switch) and the actuator
saturation with ``ffr.scenario.factory`` from its section of the scenario file. When both
``plant/state`` and ``guidance/reference`` of control tick k have arrived (in either order) it
does what the batch loop does at that tick: compute the command from the state it received,
saturate it, tell the law the applied torque, and publish the saturated torque on
``controller/torque`` (geometry_msgs/Vector3Stamped, frame of the state message, stamped with
the tick's time) and ``controller/status``. State and reference pair by tick and stamp, so a
reference that arrives a tick early (the guidance node's preview) waits for its state. The
state is already the measured one: the plant node applies the scenario's sensor model (its
``sensor_*`` keys), so this node has none, and refuses ``sensor_*`` keys in its section. It
reacts to messages, never to timers, so it keeps the plant's pace in lock-step and in real time.
"""
from __future__ import annotations

import sys

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node

from ffr.gnc.laws.pd import status_errors
from ffr.scenario.factory import build_controller, build_saturation, control_period, refuse_sensor_keys
from ffr.schema.scenario import CONTROLLER_SECTION
from ffr_msgs.msg import ControllerStatus, PlantState
from ffr_msgs.msg import Reference as ReferenceMsg
from ffr_ros import convert, stamps, topics, wire
from ffr_ros.node_parameters import (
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

NODE_NAME = 'controller_node'

# The file keys and the node-only keys come from the schema, ffr.schema.scenario.CONTROLLER_SECTION.
SPECS = section_specs(CONTROLLER_SECTION, node_only=None) + (
    topic_spec('state_topic', topics.STATE_TOPIC, 'the hub state it controls'),
    topic_spec('reference_topic', topics.REFERENCE_TOPIC, 'the guidance reference'),
    topic_spec('torque_topic', topics.TORQUE_TOPIC, 'the saturated torque it publishes'),
    topic_spec('status_topic', topics.STATUS_TOPIC, 'its status'),
)

# Ticks kept waiting for their partner message; older ones are dropped (a reference whose state
# never came, e.g. during a replay started mid-bag).
PENDING_TICKS = 100


class ControllerNode(Node):
    """Controller of one scenario (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        # A file written when the sensor model was the controller's: say where its keys belong
        # now (declare would only call them unknown).
        refuse_sensor_keys({name: p.value for name, p in self._parameter_overrides.items()}, NODE_NAME)
        values = declare(self, SPECS)
        log_configuration(self, values, SPECS)
        section = library_section(values)
        self.controller = build_controller(section)
        self.saturation = build_saturation(section)
        self.control_dt = control_period(section)
        self.controller.reset()
        qos = loop_qos(check(NODE_NAME, values, CONTROLLER_SECTION['qos_depth']))
        self.torque_pub = self.create_publisher(Vector3Stamped, check_topic(NODE_NAME, values, 'torque_topic'), qos)
        self.status_pub = self.create_publisher(ControllerStatus, check_topic(NODE_NAME, values, 'status_topic'), qos)
        # Raw bytes in and out, unpacked and packed by `wire` (see there why not message objects).
        self.create_subscription(PlantState, check_topic(NODE_NAME, values, 'state_topic'), self._on_state, qos,
                                 raw=True)
        self.create_subscription(ReferenceMsg, check_topic(NODE_NAME, values, 'reference_topic'),
                                 self._on_reference, qos, raw=True)
        self.states: dict[int, wire.DecodedPlantState] = {}
        self.references: dict[int, wire.DecodedReference] = {}
        self.last_tick = -1
        self.commands = 0
        self.wait_for_subscribers = check(NODE_NAME, values, CONTROLLER_SECTION['wait_for_subscribers'])
        self.ready = False
        self.complete: list[tuple[wire.DecodedPlantState, wire.DecodedReference]] = []
        self.get_logger().info(
            f'controller {type(self.controller).__name__} (mode {getattr(self.controller, "mode", "")}, attitude error '
            f'{getattr(self.controller, "attitude_error", "")}), torque limit {self.saturation.limit.tolist()} N m')

    def _on_state(self, data: bytes) -> None:
        msg = self._decode(wire.decode_plant_state, data, 'plant state')
        if msg is not None:
            self.states[msg.tick] = msg
            self._try(msg.tick)

    def _on_reference(self, data: bytes) -> None:
        msg = self._decode(wire.decode_reference, data, 'reference')
        if msg is not None:
            self.references[msg.tick] = msg
            self._try(msg.tick)

    def _decode(self, decode, data: bytes, what: str):
        try:
            return decode(data)
        except wire.WireFormatError as error:
            self.get_logger().error(f'{what} ignored: {error}', throttle_duration_sec=1.0)
            return None

    def _try(self, tick: int) -> None:
        state, ref = self.states.get(tick), self.references.get(tick)
        # The stamps must agree too: a reference previewed for this tick with another stamp (a
        # guidance whose control rate is not the plant's) waits for the one that answers the state.
        if state is None or ref is None or state.stamp_ns != ref.stamp_ns:
            self._forget_before(tick - PENDING_TICKS)
            return
        self.complete.append((self.states.pop(tick), self.references.pop(tick)))
        self._forget_before(tick)
        self.flush()

    def flush(self) -> None:
        """Answer the complete ticks once the torque and status readers are matched."""
        if not self.ready:
            matched = self.torque_pub.get_subscription_count() + self.status_pub.get_subscription_count()
            self.ready = matched >= self.wait_for_subscribers
            if not self.ready:
                return
        while self.complete:
            self._answer(*self.complete.pop(0))

    def _answer(self, state_msg: wire.DecodedPlantState, ref_msg: wire.DecodedReference) -> None:
        tick = state_msg.tick
        if tick <= self.last_tick:
            # A repeated tick (a replay restarted): the law's memory belongs to a later tick.
            self.get_logger().warning(f'tick {tick} after tick {self.last_tick}: controller reset')
            self.controller.reset()
        self.last_tick = tick
        state = convert.hub_state_of(state_msg)  # measured by the plant's sensor model
        ref = convert.reference_of(ref_msg)
        t_ns = state_msg.stamp_ns
        command = np.asarray(self.controller.compute(state, ref, t_ns / stamps.NS_PER_S), dtype=float)
        applied, mask = self.saturation.apply(command)
        self.controller.record_applied(applied)
        frame = state_msg.frame_id
        self.torque_pub.publish(wire.vector3_stamped(applied, t_ns, frame))
        # the errors the law acts on: the true attitude's with attitude_error quaternion
        rate_err, angle_err = status_errors(state, ref, getattr(self.controller, 'attitude_error', 'pseudo_angles'))
        self.status_pub.publish(wire.controller_status(
            getattr(self.controller, 'mode', ''), mask, rate_err, angle_err, command, tick, t_ns, frame))
        self.commands += 1

    def _forget_before(self, tick: int) -> None:
        for pending in (self.states, self.references):
            for old in [k for k in pending if k < tick]:
                del pending[old]


def main(args: list[str] | None = None) -> int:
    """Console script ``controller_node``: control until a signal."""
    return serve_until_signal(ControllerNode, NODE_NAME, args, lambda node: (node.torque_pub, node.status_pub),
                              lambda node: f'{node.commands} torques published')


if __name__ == '__main__':
    sys.exit(main())
