"""ffr_ros.qos.EitherReliability keeps each sample once whichever reader delivers it, in any order.

Both its readers match a reliable writer, so every sample of such a writer may come twice (or once,
when the best-effort reader lost it); a best-effort writer's samples come once. The readers are
driven here by hand (no middleware): what must hold is that a payload a writer sent n times is
delivered max(copies on the reliable reader, copies on the best-effort reader) times.
"""
from __future__ import annotations

import random

import pytest

from ffr_ros.qos import EitherReliability


class _Node:
    """Just enough of rclpy's Node: the subscriptions' callbacks, by reliability."""

    def __init__(self) -> None:
        self.callbacks = []

    def create_subscription(self, _type, _topic, callback, qos, raw, event_callbacks):
        assert raw
        self.callbacks.append((qos.reliability.name, callback))
        return object()


def _readers():
    node, delivered = _Node(), []
    either = EitherReliability(node, object, 'controller/torque', delivered.append, depth=10)
    by_kind = dict(node.callbacks)
    return either, by_kind['RELIABLE'], by_kind['BEST_EFFORT'], delivered


def test_a_reliable_writers_sample_is_kept_once_in_either_order():
    _, reliable, best_effort, delivered = _readers()
    reliable(b'tick-1')
    best_effort(b'tick-1')
    best_effort(b'tick-2')
    reliable(b'tick-2')
    reliable(b'tick-3')  # the best-effort reader lost this one
    assert delivered == [b'tick-1', b'tick-2', b'tick-3']


def test_a_best_effort_writers_samples_are_all_kept():
    _, _, best_effort, delivered = _readers()
    for k in range(5):
        best_effort(b'same')
    assert delivered == [b'same'] * 5


@pytest.mark.parametrize('seed', range(20))
def test_identical_samples_are_counted_as_often_as_the_fuller_reader_saw_them(seed):
    """A flood of identical payloads (the test flood of test_faults sends Vector3Stamped() 40 000
    times) interleaved at random, some lost by the best-effort reader: the count delivered is the
    reliable reader's, never more (the first version of this class, keyed on the first reader to
    see a payload, counted 40 418 of 40 000)."""
    rng = random.Random(seed)
    _, reliable, best_effort, delivered = _readers()
    n = 500
    events = [reliable] * n + [best_effort] * rng.randint(0, n)
    rng.shuffle(events)
    for event in events:
        event(b'flood')
    assert len(delivered) == n


class _FailingExecutor:
    """Raises what the EventsExecutor raises on an event of a destroyed reader (ros2/rclpy#1142)."""

    def __init__(self, failures: int) -> None:
        self.failures = failures
        self.spins = 0

    def spin_once(self, timeout_sec: float) -> None:
        from rclpy.exceptions import InvalidHandle

        self.spins += 1
        if self.failures:
            self.failures -= 1
            raise InvalidHandle('cannot use Destroyable because destruction was requested')


class _Readers:
    def __init__(self, single: bool) -> None:
        self.single = single


def test_spins_survive_the_destroyed_readers_events_only_after_the_swap():
    from rclpy.exceptions import InvalidHandle

    from ffr_ros.qos import ReaderSwapGuard

    # before keep_reliable_only (or without the two readers) an InvalidHandle is a fault: raised
    for readers in (_Readers(single=False), None):
        with pytest.raises(InvalidHandle):
            ReaderSwapGuard(_FailingExecutor(1), readers).spin_once(timeout_sec=0.0)
    # after it, the destroyed reader's queued events are passed over, up to the limit
    executor = _FailingExecutor(3)
    guard = ReaderSwapGuard(executor, _Readers(single=True), limit=3)
    for _ in range(4):
        guard.spin_once(timeout_sec=0.0)
    assert (guard.tolerated, executor.spins) == (3, 4)
    executor.failures = 1
    with pytest.raises(InvalidHandle):
        guard.spin_once(timeout_sec=0.0)
