"""QoS of the loop's topics, and the wait for reliable readers' acknowledgements before a node exits."""
from __future__ import annotations

import time
from typing import TYPE_CHECKING

from rclpy.duration import Duration
from rclpy.exceptions import InvalidHandle
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ffr_ros.stamps import NS_PER_S
from ffr_ros.topics import TORQUE_TOPIC

if TYPE_CHECKING:
    from collections.abc import Iterable

    from rclpy.publisher import Publisher

# One QoS for every topic of the loop. Reliable: in lock-step a lost state or torque would
# stall a tick until the fault timeout. Keep-last 1000: one second of 1 kHz traffic, so that a
# slow reader (the recorder in a garbage-collection pause) does not lose samples that a
# reliable keep-last writer would otherwise overwrite before they are acknowledged. Volatile:
# a node that joins late wants the present, not history. Best-effort subscribers (a flight
# computer using the sensor-data profile) are compatible with these reliable writers.
LOOP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1000,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def loop_qos(depth: int) -> QoSProfile:
    """LOOP_QOS with the keep-last depth a node was given (its ``qos_depth`` parameter)."""
    return QoSProfile(history=LOOP_QOS.history, depth=int(depth), reliability=LOOP_QOS.reliability,
                      durability=LOOP_QOS.durability)


def torque_reader_qos(depth: int, reliability: str) -> QoSProfile:
    """QoS of the plant's controller/torque reader (``torque_reliability`` of its section).

    ``best_effort`` (the default): a best-effort reader matches reliable and best-effort writers
    alike (DDS's request/offer rule: a reader may ask for less than a writer offers), so a flight
    computer on the sensor-data profile, PX4's uXRCE-DDS bridge or a reliable rclpy publisher all
    close the loop. A reliable writer's samples then come best effort too: on one host a sample is
    lost only when the plant's reader queue is full, and in lock-step a lost sample is a timeout
    fault of its tick (``fault_policy``). ``reliable``: only reliable writers match, and their lost
    samples are repaired; a best-effort writer is refused with an incompatible-QoS event
    (RELIABILITY), which the plant logs naming the writer.
    """
    policy = ReliabilityPolicy.BEST_EFFORT if reliability == 'best_effort' else ReliabilityPolicy.RELIABLE
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth), reliability=policy,
                      durability=DurabilityPolicy.VOLATILE)


class EitherReliability:
    """Two readers of one topic, reliable and best effort, delivering each sample once.

    For controller/torque, whose writer may be either kind (the recorder's reader, and the plant's
    with ``torque_reliability: either``): a reliable reader never matches a best-effort writer, and
    a best-effort reader loses samples of a reliable writer under load (measured: 4 of 301 torques
    missing from a bag on the loaded machine). Both readers match a reliable writer, so its
    samples come twice, in either order. Per distinct payload the balance (copies from the
    reliable reader minus copies from the best-effort one) tells a second copy from a new
    sample: a copy arriving while the other reader is ahead is the second copy of a sample already
    delivered and is dropped; any other is delivered. So a payload that a writer sends n times is
    delivered max(reliable, best-effort) times: n when either reader had all n (a flood of
    identical samples included), and a torque sample (its bytes carry its stamp) once.
    ``subscription`` is the best-effort reader, which matches every writer, until
    ``keep_reliable_only``. `event_callbacks` are the best-effort reader's; `reliable_events`, if
    given, the reliable reader's (its incompatible-QoS event, raised by every best-effort writer,
    is not passed on while both readers read).
    """

    #: Payloads remembered for the balance: a second of torques at 1 kHz and more.
    REMEMBERED = 4096

    def __init__(self, node, msg_type, topic: str, callback, depth: int, event_callbacks=None,
                 reliable_events=None) -> None:
        from collections import OrderedDict

        self._callback = callback
        self._single = False  # the best-effort reader is gone (keep_reliable_only)
        # payload -> copies from the reliable reader minus copies from the best-effort one
        self._balance: OrderedDict[bytes, int] = OrderedDict()
        base = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth), durability=DurabilityPolicy.VOLATILE,
                          reliability=ReliabilityPolicy.RELIABLE)
        best_effort = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth),
                                 durability=DurabilityPolicy.VOLATILE, reliability=ReliabilityPolicy.BEST_EFFORT)
        # a best-effort writer is incompatible with the reliable reader by design: no warning
        # while the best-effort reader takes its samples
        from rclpy.event_handler import SubscriptionEventCallbacks
        incompatible = getattr(reliable_events, 'incompatible_qos', None)
        quiet = SubscriptionEventCallbacks(
            matched=getattr(reliable_events, 'matched', None),
            incompatible_qos=lambda event: incompatible(event) if self._single and incompatible else None)
        self.reliable = node.create_subscription(msg_type, topic, lambda data: self._on_sample(data, 1), base,
                                                 raw=True, event_callbacks=quiet)
        self.subscription = node.create_subscription(msg_type, topic, lambda data: self._on_sample(data, -1),
                                                     best_effort, raw=True, event_callbacks=event_callbacks)

    def keep_reliable_only(self, node) -> None:
        """Read with the reliable reader alone from now on (`subscription` becomes it).

        For a reader whose every writer is reliable (the plant's, at tick 0, with its flight
        computer matched): the best-effort copies only cost their taking and their refusal, twice
        the work of a flood, which on the loaded machine overflowed the reader histories. A
        best-effort writer arriving later raises the reliable reader's incompatible-QoS event.
        """
        if self._single:
            return
        self._single = True
        node.destroy_subscription(self.subscription)
        self.subscription = self.reliable
        self._balance.clear()

    @property
    def single(self) -> bool:
        """True once `keep_reliable_only` has destroyed the best-effort reader."""
        return self._single

    def _on_sample(self, data: bytes, step: int) -> None:
        """One copy from the reliable reader (`step` +1) or the best-effort one (-1)."""
        if self._single:
            self._callback(data)
            return
        key = bytes(data)
        balance = self._balance.pop(key, 0)
        second_copy = balance * step < 0  # the other reader is ahead on this payload
        balance += step
        if balance:
            self._balance[key] = balance  # (re)inserted last: the oldest payloads go first
            if len(self._balance) > self.REMEMBERED:
                self._balance.popitem(last=False)
        if not second_copy:
            self._callback(data)


class ReaderSwapGuard:
    """An executor's spins, surviving the queued events of the reader `keep_reliable_only` destroyed.

    The EventsExecutor keeps an event (a match, a QoS event) that a reader's middleware raised
    just before the reader was destroyed, and fails on it later with InvalidHandle (ros2/rclpy#1142;
    seen once in nine flooded runs on the loaded machine: a plant traceback mid-run). Such an
    event is of no use any more, so the spin goes on; only then, and at most `limit` times (the
    reader had a few event handlers, each with a few events at most): any other InvalidHandle is
    a fault of the node and raised.
    """

    def __init__(self, executor, readers: EitherReliability | None, limit: int = 16) -> None:
        self.executor = executor
        self.readers = readers
        self.limit = limit
        self.tolerated = 0

    def spin_once(self, timeout_sec: float) -> None:
        self._guarded(self.executor.spin_once, timeout_sec=timeout_sec)

    def spin_until_future_complete(self, future, timeout_sec: float) -> None:
        self._guarded(self.executor.spin_until_future_complete, future, timeout_sec=timeout_sec)

    def _guarded(self, spin, *args, **kwargs) -> None:
        try:
            spin(*args, **kwargs)
        except InvalidHandle:
            if self.readers is None or not self.readers.single or self.tolerated >= self.limit:
                raise
            self.tolerated += 1


def is_torque_topic(topic: str) -> bool:
    """True for controller/torque, in any namespace."""
    return ('/' + topic.lstrip('/')).endswith('/' + TORQUE_TOPIC)


# The plant's watch for foreign writers on its own topics (ffr_ros.intruders): a reader that
# no writer of the bench matches (the bench's writers are volatile), so it costs no data, but
# every writer discovered on the topic raises either its matched event (a transient-local
# reliable writer) or its incompatible-QoS event (any other): both counts together are the
# writers ever seen, without a graph query per tick.
SENTINEL_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)

# /clock: same reliable profile (rclpy's own /clock subscription is best effort, compatible).
CLOCK_QOS = LOOP_QOS

# How long a node waits for the acknowledgements before it exits, s. Longer than Fast DDS's
# reliable heartbeat period (3 s), after which lost samples are repaired.
ACK_TIMEOUT_S = 5.0


def wait_for_acks(publishers: Iterable[Publisher], timeout_s: float) -> bool:
    """Wait until every reliable reader has acknowledged every sample of `publishers`.

    A sample the middleware could not hand over at once (a reader's shared-memory queue full
    while its process was busy) is repaired on the next heartbeat, seconds later; a node that
    exits before then loses it for that reader. So every node calls this before it exits.
    Returns False when `timeout_s` passed first.
    """
    deadline = time.monotonic() + timeout_s
    acked = True
    for publisher in publishers:
        remaining = max(0.0, deadline - time.monotonic())
        acked = publisher.wait_for_all_acked(Duration(nanoseconds=int(remaining * NS_PER_S))) and acked
    return acked
