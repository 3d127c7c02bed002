"""Tick stamps: simulated time in integer nanoseconds and its builtin_interfaces/Time form.

Ticks are stamped in integer ns so that the stamp a plant publishes and the stamp a controller
answers with match exactly (a float time would not survive the round trip).
"""
from __future__ import annotations

from builtin_interfaces.msg import Time

NS_PER_S = 1_000_000_000


def period_ns(period_s: float) -> int:
    """A period in whole nanoseconds (ticks are stamped in integer ns so that they match exactly)."""
    return int(round(period_s * NS_PER_S))


def stamp_from_ns(t_ns: int) -> Time:
    """builtin_interfaces/Time of an integer time in ns (>= 0)."""
    sec, nanosec = divmod(int(t_ns), NS_PER_S)
    return Time(sec=int(sec), nanosec=int(nanosec))


def ns_from_stamp(stamp: Time) -> int:
    """Integer ns of a builtin_interfaces/Time."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def seconds_from_stamp(stamp: Time) -> float:
    """Time of a stamp in s (float)."""
    return ns_from_stamp(stamp) / NS_PER_S
