"""What the bag recorder costs in CPU per message: the loop's topics fed to ``ffr_recorder`` at a fixed pace.

The recorder competes with the lock-step loop's nodes for the machine's two cores, so its CPU per
message is what matters, and CPU time (the process's utime + stime) is far less disturbed by the
machine's load than wall time. A publisher in this process sends the nine topics the run script
records (/clock, plant/*, guidance/reference, controller/torque, controller/status; rclpy default
messages with a stamp per tick) at one tick per ``--period`` s for ``--ticks`` ticks; the figure is
the recorder's CPU time from the first sample to the last acknowledgement, per message.

Several recorders (``--recorder PATH``, e.g. another worktree's ``.venv/bin/ffr_recorder``) are run
in alternation (A, B, A, B, ...) so that a change in the machine's load hits each alike; the
default is this venv's. Writes bench/out/recorder.json.

Usage: python bench/bench_recorder.py [--recorder PATH ...] [--repeats 3] [--ticks 5000] [--period 0.002]
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
TOPICS = ['/clock', 'plant/state', 'plant/imu', 'plant/energy', 'plant/panels', 'plant/applied_torque',
          'guidance/reference', 'controller/torque', 'controller/status']
TYPES = ['rosgraph_msgs/msg/Clock', 'ffr_msgs/msg/PlantState', 'sensor_msgs/msg/Imu', 'ffr_msgs/msg/Energy',
         'ffr_msgs/msg/PanelStates', 'geometry_msgs/msg/Vector3Stamped', 'ffr_msgs/msg/Reference',
         'geometry_msgs/msg/Vector3Stamped', 'ffr_msgs/msg/ControllerStatus']


def cpu_s(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def one_run(node, recorder: str, bag: Path, ticks: int, period: float) -> float:
    """Recorder CPU seconds per message for one feed of `ticks` ticks."""
    import rclpy
    from builtin_interfaces.msg import Time
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    process = subprocess.Popen(
        [recorder, '--ros-args', '-p', f'bag_path:={bag}', '-p', f'topics:=[{", ".join(TOPICS)}]',
         '-p', f'topic_types:=[{", ".join(TYPES)}]', '-p', 'timestamp_source:=header'],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
        publishers, messages = [], []
        for topic, msgtype in zip(TOPICS, TYPES):
            package, _, name = msgtype.split('/')
            cls = getattr(importlib.import_module(f'{package}.msg'), name)
            publishers.append(node.create_publisher(cls, topic, qos))
            messages.append(cls())
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not all(p.get_subscription_count() >= 1 for p in publishers):
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(1.0)  # the torque topic's second reader (reliable + best effort) matches a moment later
        start_cpu, start = cpu_s(process.pid), time.monotonic()
        for k in range(ticks):
            stamp = Time(sec=k // 100, nanosec=(k % 100) * 10_000_000)
            for publisher, message in zip(publishers, messages):
                if hasattr(message, 'header'):
                    message.header.stamp = stamp
                else:
                    message.clock = stamp
                publisher.publish(message)
            pause = start + (k + 1) * period - time.monotonic()
            if pause > 0:
                time.sleep(pause)
        for publisher in publishers:
            publisher.wait_for_all_acked(Duration(seconds=10))
        used = cpu_s(process.pid) - start_cpu
        for publisher in publishers:
            node.destroy_publisher(publisher)
        return used / (ticks * len(TOPICS))
    finally:
        process.send_signal(2)
        process.wait(30)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--recorder', action='append', help='an ffr_recorder executable (repeatable)')
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--ticks', type=int, default=5000)
    parser.add_argument('--period', type=float, default=0.002)
    args = parser.parse_args()
    recorders = args.recorder or [str(Path(sys.executable).parent / 'ffr_recorder')]

    from ffr_ros.processes import domain_id_for
    os.environ['ROS_DOMAIN_ID'] = str(domain_id_for('bench-recorder'))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    rclpy.init()
    node = rclpy.create_node('bench_recorder_feed')
    per_message: dict[str, list[float]] = {r: [] for r in recorders}
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(args.repeats):
            for i, recorder in enumerate(recorders):
                value = one_run(node, recorder, Path(tmp) / f'bag_{repeat}_{i}', args.ticks, args.period)
                per_message[recorder].append(value)
                print(f'{recorder}: {1e6 * value:.1f} us CPU per message', flush=True)
    node.destroy_node()
    rclpy.shutdown()
    result = {'ticks': args.ticks, 'period_s': args.period, 'topics': TOPICS,
              'cpu_us_per_message': {r: [1e6 * v for v in vs] for r, vs in per_message.items()},
              'median_cpu_us_per_message': {r: 1e6 * statistics.median(vs) for r, vs in per_message.items()}}
    (HERE / 'out').mkdir(exist_ok=True)
    (HERE / 'out' / 'recorder.json').write_text(json.dumps(result, indent=2) + '\n')
    print(json.dumps(result['median_cpu_us_per_message'], indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
