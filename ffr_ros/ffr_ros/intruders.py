"""Foreign writers on the bench's topics: who they are (graph queries), when they appear (QoS events).

A run is only true if the plant's torque came from one controller and the plant's topics from the
plant alone. Three kinds of intruder break that: a second writer on ``controller/torque`` (it
would take over ticks), any other writer on the plant's own topics or ``/clock`` (a spoofer
resetting the control law or the guidance), and a second plant on the same domain id (two runs
mixed into one bag). This module names them from the ROS graph:

1. Identity: every endpoint of one process shares its DDS participant's GUID prefix, the first 12
   of the 16 bytes of an endpoint GID (Fast DDS, Cyclone DDS and Connext all build GUIDs so). The
   plant learns its own prefix from a publisher on a topic nobody else uses (``identity_topic``).
2. When: a graph query costs about 230 us per topic (20 us for a bare count), too much for every
   tick on two cores. So the plant is told instead: its torque reader's matched event, and on each
   of its own topics a *sentinel* reader (``ffr_ros.qos.SENTINEL_QOS``, transient-local) that no
   bench writer matches: every writer discovered on the topic raises its matched or its
   incompatible-QoS event. Only then is the graph read, and each tick costs one flag test and one
   matched-publisher count (1 us).
3. Who: ``Node.get_publishers_info_by_topic`` gives node name, namespace, QoS and GID of each
   writer. A writer of another DDS vendor without ROS carries no node name
   (``_NODE_NAME_UNKNOWN_``) and is named by its GID.

Per sample, a foreign torque cannot be told from the controller's in this rclpy (7.1.6): the
message info a subscription takes carries source and reception time stamps and sequence numbers,
but not the publisher GID that rcl's ``rmw_message_info_t`` holds, and the raw subscription
callbacks of the EventsExecutor get the bytes alone. So the intruder policy acts per endpoint:
``stop`` ends the run before a sample of the foreign writer can be applied (the plant checks the
matched-writer count before it applies any command), ``warn`` names it and goes on.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import uuid
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ffr_ros import topics

if TYPE_CHECKING:
    from rclpy.node import Node
    from rclpy.topic_endpoint_info import TopicEndpointInfo

#: Bytes of an endpoint GID that name its DDS participant (the GUID prefix).
PARTICIPANT_PREFIX_BYTES = 12
#: The bench's node that owns the plant topics (a second one on the domain is a second plant).
PLANT_NODE_NAME = 'ffr_plant_node'
#: Topics only a bench's plant publishes: a writer on any of them means a bench runs on the domain.
PLANT_TOPICS = (topics.CLOCK_TOPIC, topics.STATE_TOPIC, topics.IMU_TOPIC, topics.ENERGY_TOPIC, topics.PANELS_TOPIC,
                topics.APPLIED_TORQUE_TOPIC, topics.TRUE_STATE_TOPIC)


@dataclass(frozen=True)
class Endpoint:
    """One writer of a topic, as the graph names it."""

    topic: str
    node: str
    gid: str  # hex of the 16-byte GID
    reliability: str

    @property
    def participant(self) -> str:
        return self.gid[:2 * PARTICIPANT_PREFIX_BYTES]

    @property
    def named(self) -> bool:
        """False while the graph has the writer but not yet its node (or never: a plain DDS writer)."""
        return '_NODE_NAME_UNKNOWN_' not in self.node

    def describe(self) -> str:
        if 'BARE_DDS' in self.node:
            node = 'no ROS node (a plain DDS writer)'
        elif not self.named:
            node = 'node not in the graph (yet)'
        else:
            node = f'node {self.node}'
        return f'{node}, writer GID {self.gid}, {self.reliability}'

    def as_dict(self) -> dict[str, str]:
        return {'topic': self.topic, 'node': self.node, 'gid': self.gid, 'reliability': self.reliability}


def endpoint_of(topic: str, info: TopicEndpointInfo) -> Endpoint:
    namespace = info.node_namespace.rstrip('/')
    return Endpoint(topic, f'{namespace}/{info.node_name}', bytes(info.endpoint_gid).hex(),
                    info.qos_profile.reliability.name.lower())


def writers(node: Node, topic: str) -> list[Endpoint]:
    """Every writer of `topic` the node's graph knows now."""
    name = node.resolve_topic_name(topic)
    return [endpoint_of(name, info) for info in node.get_publishers_info_by_topic(name)]


def identity_topic() -> str:
    """A hidden topic name no other process uses: its one writer tells a node its own GUID prefix."""
    return f'_ffr_identity/p{os.getpid()}_{uuid.uuid4().hex[:12]}'


def own_participant(node: Node, topic: str, timeout_s: float = 2.0) -> str:
    """The GUID prefix (hex) of `node`'s participant, from its own writer on `topic`.

    The graph lists a node's own endpoints at once (they are local); the loop only guards against
    a middleware that lists them a moment later.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        found = writers(node, topic)
        if found:
            return found[0].participant
        if time.monotonic() > deadline:
            raise RuntimeError(f'own writer on {topic} not in the graph after {timeout_s:g} s')
        time.sleep(0.01)


def foreign_writers(node: Node, topic_names: list[str], own_participant_hex: str,
                    allowed_gids: frozenset[str] = frozenset()) -> list[Endpoint]:
    """Writers of `topic_names` that are neither this participant's nor in `allowed_gids`."""
    found = []
    for topic in topic_names:
        for endpoint in writers(node, topic):
            if endpoint.participant != own_participant_hex and endpoint.gid not in allowed_gids:
                found.append(endpoint)
    return found


def describe_intruder(endpoint: Endpoint) -> str:
    """One line for the log and the run report: what the foreign writer is and where."""
    if endpoint.node.endswith('/' + PLANT_NODE_NAME):
        kind = 'a second plant on this domain'
    elif endpoint.topic.endswith(topics.TORQUE_TOPIC):
        kind = 'a second writer'
    else:
        kind = 'a foreign writer'
    return f'{kind} on {endpoint.topic}: {endpoint.describe()}'


def benches_on_domain(node: Node) -> list[Endpoint]:
    """Writers of the plant's topics, or endpoints of a node named ffr_plant_node, seen by `node`."""
    found = []
    for topic in PLANT_TOPICS:
        found.extend(writers(node, topic))
    if not found:
        for name, namespace in node.get_node_names_and_namespaces():
            if name == PLANT_NODE_NAME:
                found.append(Endpoint('(graph)', f'{namespace.rstrip("/")}/{name}', '', ''))
    return found


#: RTPS well-known ports (DDSI-RTPS 2.x, 9.6.1.1, used by Fast DDS, Cyclone DDS and Connext alike):
#: domain d owns the UDP ports PB + DG * d ... PB + DG * (d + 1) - 1.
RTPS_PORT_BASE = 7400
RTPS_DOMAIN_GAIN = 250


def udp_ports_in_use() -> set[int]:
    """Local UDP ports bound on this host (Linux: /proc/net/udp and udp6); empty where unreadable."""
    ports: set[int] = set()
    for name in ('/proc/net/udp', '/proc/net/udp6'):
        try:
            with open(name) as table:
                next(table, None)
                for line in table:
                    local = line.split()[1]
                    ports.add(int(local.rsplit(':', 1)[1], 16))
        except (OSError, ValueError, IndexError):
            continue
    return ports


def participants_on_this_host(domain_id: int) -> bool:
    """True when some DDS participant on this host holds a port of `domain_id` (any vendor)."""
    low = RTPS_PORT_BASE + RTPS_DOMAIN_GAIN * domain_id
    return any(low <= port < low + RTPS_DOMAIN_GAIN for port in udp_ports_in_use())


def check_domain(wait_s: float) -> int:
    """``python -m ffr_ros.intruders check-domain``: exit 2 when a bench already runs on this domain.

    First the ports: a participant on this host binds UDP ports of its domain's RTPS port block,
    so with localhost discovery and no port of the block bound there is nobody to ask, and the
    check ends at once (the usual case). Otherwise it listens for `wait_s` (discovery answered
    within 1.5 s on the loaded two-core machine; 1 s missed a running bench once) on the domain of
    the environment (``ROS_DOMAIN_ID``) and looks for a writer of any plant topic. The run script
    calls it before it starts a node, so a second run never joins a running one.
    """
    domain = int(os.environ.get('ROS_DOMAIN_ID', '0') or 0)
    local_only = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET') in ('LOCALHOST', 'OFF')
    if local_only and not participants_on_this_host(domain):
        return 0
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = Node('ffr_domain_check')
        end = time.monotonic() + wait_s
        found: list[Endpoint] = []
        while time.monotonic() < end and not found:
            time.sleep(0.05)
            found = benches_on_domain(node)
        names_end = time.monotonic() + 0.5  # a ROS writer's node name follows the writer
        while found and not all(e.named for e in found) and time.monotonic() < names_end:
            time.sleep(0.05)
            found = benches_on_domain(node) or found
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    if found:
        names = '; '.join(f'{e.topic}: {e.describe()}' if e.gid else f'node {e.node} in the graph' for e in found[:4])
        print(f'run_scenario.sh: ROS_DOMAIN_ID = {domain} is not allowed: another bench runs on it ({names}); '
              'allowed: a domain without a running bench (ffr_plant_node.domain_id of the file)', file=sys.stderr)
        return 2
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='python -m ffr_ros.intruders')
    sub = parser.add_subparsers(dest='command', required=True)
    p_check = sub.add_parser('check-domain', help='exit 2 if a bench already runs on ROS_DOMAIN_ID')
    p_check.add_argument('--wait', type=float, default=3.0, help='seconds of discovery (default 3.0)')
    args = parser.parse_args(argv)
    return check_domain(args.wait)


if __name__ == '__main__':
    sys.exit(main())


def guard_single_writer_inputs(node: Node) -> Node:
    """Make every subscription of a responder node (guidance, controller) refuse a second writer.

    The plant learns of a foreign writer on plant/state or guidance/reference only when its own
    participant discovers it, which on a loaded machine can be a few hundred ms after the
    controller's did (discovery runs pair by pair), and a spoofed state used by the controller
    meanwhile changes the torques. So each responder guards its own inputs: a sample is taken
    only while its subscription has at most one matched writer (a writer's samples reach a reader
    only after the reader has matched it, so the count is up when the first foreign sample
    arrives: a check of about 1 us per sample). On the first sample seen with two or more
    writers the node stops answering for good and logs the writers; the plant, which waits for
    the torque of its tick, then stops on its own detection (intruder) or its fault policy.
    Returns the node, with each subscription's callback wrapped.
    """
    refused: list[str] = []
    logger = node.get_logger()
    for subscription in list(node.subscriptions):
        topic = subscription.topic_name
        if topic.startswith(('/parameter_events', '/rosout')):
            continue
        original = subscription.callback

        def guarded(data, _original=original, _subscription=subscription, _topic=topic):
            if refused:
                return
            if _subscription.get_publisher_count() > 1:
                refused.append(_topic)
                logger.error(f'{_topic} has {_subscription.get_publisher_count()} writers, one expected: '
                             + '; '.join(e.describe() for e in writers(node, _topic))
                             + '; this node answers no more samples')
                return
            _original(data)

        subscription.callback = guarded
    return node
