"""QoS of the loop's topics, and the wait for reliable readers' acknowledgements before a node exits."""
from __future__ import annotations

import time
from typing import TYPE_CHECKING

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ffr_ros.stamps import NS_PER_S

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
