"""Publish a recorded bag back on its topics, with its timing, and compare a live controller's output.

Run as ``ffr_replay BAG [--rate R] [--topics T ...] [--compare controller/torque]``
(``scripts/replay.sh`` sets up the ROS environment first):

- every recorded message is published again as its recorded wire (CDR) bytes, in timestamp
  order, paced by the recorded timestamps divided by ``--rate`` (``--rate 0``: as fast as the
  readers take them); ``/clock`` is replayed with the rest, so ``use_sim_time`` nodes follow
  the bag's time;
- ``--topics`` limits the replay to the named topics;
- ``--compare TOPIC`` leaves TOPIC and the other controller outputs (``controller/status``) out
  of the replay, subscribes to TOPIC, and after the replay matches what a running controller
  published there with the recorded messages of the same stamp; it reports per-axis largest
  and RMS differences of the ``vector`` field (``geometry_msgs/Vector3Stamped``), and the
  stamps that had no live answer. ``--report FILE`` writes that report as JSON.

Publishers are reliable, keep-last 1000 (the bench's loop QoS). Before the first message the
replay waits up to ``--wait`` seconds for ``--subscribers`` matched readers on the replayed
topics and, with ``--compare``, for a publisher of the compared topic.
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from ffr_bag.bag_io import BagReadError, open_bag_reader
from ffr_bag.recorder import _import_message_class
from ffr_ros.convert import array3
from ffr_ros.qos import LOOP_QOS
from ffr_ros.stamps import NS_PER_S, ns_from_stamp
from ffr_ros.topics import STATUS_TOPIC, TORQUE_TOPIC

CONTROLLER_OUTPUTS = ('/' + TORQUE_TOPIC, '/' + STATUS_TOPIC)


class ReplayError(RuntimeError):
    """A replay argument does not fit the bag (unknown topic, compared topic not recorded)."""


def _absolute(topic: str) -> str:
    return topic if topic.startswith('/') else '/' + topic


class ReplayNode(Node):
    """Publishers of the replayed topics and the subscription of the compared one."""

    def __init__(self, topics: dict[str, str], compare: str | None, compare_type: str | None) -> None:
        super().__init__('ffr_replay')
        self.publishers_by_topic = {
            topic: self.create_publisher(_import_message_class(msgtype), topic, LOOP_QOS)
            for topic, msgtype in topics.items()}
        self.live: dict[int, np.ndarray] = {}
        self.compare_sub = None
        if compare is not None and compare_type is not None:
            self.compare_sub = self.create_subscription(
                _import_message_class(compare_type), compare, self._on_live, LOOP_QOS)

    def _on_live(self, msg: Any) -> None:
        self.live[ns_from_stamp(msg.header.stamp)] = array3(msg.vector)

    def matched(self) -> tuple[int, int]:
        """(matched readers over all replay publishers, publishers of the compared topic)."""
        readers = sum(p.get_subscription_count() for p in self.publishers_by_topic.values())
        writers = self.compare_sub.get_publisher_count() if self.compare_sub is not None else 0
        return readers, writers


def compare_report(recorded: dict[int, np.ndarray], live: dict[int, np.ndarray]) -> dict[str, Any]:
    """Per-axis differences live - recorded over the stamps both have; stamps without an answer."""
    common = sorted(set(recorded) & set(live))
    missing = sorted(set(recorded) - set(live))
    report: dict[str, Any] = {'recorded': len(recorded), 'live': len(live), 'matched': len(common),
                              'missing_stamps_ns': missing[:20], 'missing': len(missing)}
    if common:
        diff = np.array([live[s] - recorded[s] for s in common])
        report['max_abs_diff'] = np.max(np.abs(diff), axis=0).tolist()
        report['rms_diff'] = np.sqrt(np.mean(diff**2, axis=0)).tolist()
        worst = int(np.argmax(np.max(np.abs(diff), axis=1)))
        report['worst_stamp_ns'] = common[worst]
    return report


def main(argv: list[str] | None = None) -> int:
    """Console script ``ffr_replay``."""
    parser = argparse.ArgumentParser(prog='ffr_replay', description=__doc__.split('\n')[0])
    parser.add_argument('bag', type=Path)
    parser.add_argument('--rate', type=float, default=1.0, help='time scale (1: recorded pace, 0: unpaced)')
    parser.add_argument('--topics', nargs='+', help='replay only these topics')
    parser.add_argument('--compare', help='topic a live controller publishes (e.g. controller/torque)')
    parser.add_argument('--report', type=Path, help='JSON file for the comparison report')
    parser.add_argument('--subscribers', type=int, default=1, help='matched readers to wait for')
    parser.add_argument('--wait', type=float, default=20.0, help='seconds to wait for readers / the compared publisher')
    parser.add_argument('--settle', type=float, default=1.0, help='seconds to wait for late answers after the last message')
    args, ros_args = parser.parse_known_args(argv)
    if args.rate < 0.0 or not np.isfinite(args.rate):
        print(f'ffr_replay: --rate {args.rate!r} is not allowed; allowed: a number >= 0', file=sys.stderr)
        return 2

    stop: list[str] = []

    def on_signal(signum: int, frame: Any) -> None:
        stop.append(signal.Signals(signum).name)

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    try:
        with open_bag_reader(args.bag) as reader:
            bag_topics = reader.topics
            compare = _absolute(args.compare) if args.compare else None
            if compare is not None and compare not in bag_topics:
                raise ReplayError(f'--compare {args.compare}: the bag has no such topic; it has {sorted(bag_topics)}')
            wanted = [_absolute(t) for t in args.topics] if args.topics else list(bag_topics)
            unknown = sorted(set(wanted) - set(bag_topics))
            if unknown:
                raise ReplayError(f'--topics {unknown}: not in the bag; it has {sorted(bag_topics)}')
            if compare is not None:
                wanted = [t for t in wanted if t != compare and t not in CONTROLLER_OUTPUTS]
            messages = [(m.timestamp_ns, m.topic, m.raw) for m in reader.messages(wanted)]
            recorded = ({ns_from_stamp(m.message.header.stamp): array3(m.message.vector)
                         for m in reader.messages([compare])} if compare is not None else {})
    except (BagReadError, ReplayError) as error:
        print(f'ffr_replay: {error}', file=sys.stderr)
        return 2

    rclpy.init(args=['ffr_replay', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    node: ReplayNode | None = None
    try:
        node = ReplayNode({t: bag_topics[t] for t in wanted}, compare,
                          bag_topics.get(compare) if compare else None)
        executor = EventsExecutor()
        executor.add_node(node)
        deadline = time.monotonic() + args.wait
        while not stop and time.monotonic() < deadline:
            readers, writers = node.matched()
            if readers >= args.subscribers and (compare is None or writers >= 1):
                break
            executor.spin_once(timeout_sec=0.05)
        else:
            if not stop:
                readers, writers = node.matched()
                print(f'ffr_replay: after {args.wait:g} s {readers} of {args.subscribers} readers matched'
                      f'{"" if compare is None else f", {writers} publishers of {compare}"}', file=sys.stderr)
                return 4
        # Matches between the subscriber and its own publishers settle a moment after ours.
        settle = time.monotonic() + 0.5
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.05)
        node.get_logger().info(f'replaying {len(messages)} messages of {len(wanted)} topics at rate {args.rate:g}')
        start_wall = time.monotonic()
        first_ns = messages[0][0] if messages else 0
        for timestamp_ns, topic, raw in messages:
            if stop:
                break
            if args.rate > 0.0:
                due = start_wall + (timestamp_ns - first_ns) / NS_PER_S / args.rate
                while not stop and (remaining := due - time.monotonic()) > 0.0:
                    executor.spin_once(timeout_sec=remaining)
            node.publishers_by_topic[topic].publish(raw)
            executor.spin_once(timeout_sec=0.0)
        end = time.monotonic() + args.settle
        while time.monotonic() < end and not stop:
            executor.spin_once(timeout_sec=0.05)
            if compare is not None and len(node.live) >= len(recorded):
                break
        if compare is None:
            print(json.dumps({'published': len(messages), 'topics': wanted}))
            return 0
        report = compare_report(recorded, node.live)
        report['topic'] = compare
        text = json.dumps(report, indent=2)
        print(text)
        if args.report is not None:
            args.report.write_text(text + '\n')
        return 0 if not stop else 130
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
