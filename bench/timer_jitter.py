"""How late this machine wakes a 1 kHz loop that does nothing: the floor under real-time figures.

A process with one ROS node and the plant's executor (EventsExecutor, spin_once with the time
left to each 1 ms deadline) and no other work; prints a JSON line with the lateness of its
wake-ups. Run it under the same scheduling as the real-time bench (``chrt -f P``): a wake-up
late by more than a control period here means the platform itself, not the bench, stalled.

Usage: python bench/timer_jitter.py SECONDS
"""
from __future__ import annotations

import json
import sys
import time

import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

STEP_S = 0.001


def main() -> int:
    seconds = float(sys.argv[1])
    rclpy.init()
    node = Node('timer_jitter')
    executor = EventsExecutor()
    executor.add_node(node)
    steps = int(round(seconds / STEP_S))
    late = np.empty(steps)
    start = time.monotonic()
    for j in range(steps):
        deadline = start + (j + 1) * STEP_S
        while (remaining := deadline - time.monotonic()) > 0.0:
            executor.spin_once(timeout_sec=remaining)
        late[j] = time.monotonic() - deadline
    node.destroy_node()
    rclpy.try_shutdown()
    ms = late * 1e3
    print(json.dumps({
        'seconds': seconds, 'steps': steps, 'median_ms': float(np.median(ms)),
        'p99_ms': float(np.percentile(ms, 99)), 'max_ms': float(ms.max()),
        'late_over_1ms': int((ms > 1.0).sum()), 'late_over_10ms': int((ms > 10.0).sum()),
    }))
    return 0


if __name__ == '__main__':
    sys.exit(main())
