"""A stand-in flight computer that knows nothing of this repository: rclpy and standard messages only.

It subscribes to sensor_msgs/Imu on `plant/imu` and answers every sample with the rate-damping
torque -K omega (per axis, clipped to +/- LIMIT) as geometry_msgs/Vector3Stamped on
`controller/torque`, stamped with the IMU sample's stamp and frame. With --faults it also sends
bad commands at chosen ticks (a tick is stamp / 10 ms, the bench's default control period), so
that a test can check what the plant does with them:

  tick % 50 == 10: NaN on x            (plant: fault non_finite, fault policy applies)
  tick % 50 == 20: +inf on z           (plant: fault non_finite)
  tick % 50 == 30: frame "wrong_frame" (plant: fault wrong_frame)
  tick % 50 == 40: first a command stamped one tick earlier (stale), one a tick later
                   (future) and six bytes that are no message (malformed), then the good one
                   (plant: all three refused, the good one applied)

With --bad-samples, before the good command of each tick with tick % 50 == 25 it sends, from the
same writer, a command whose stamp is not normalised (sec - 1, nanosec + 1e9: the same instant
if nanosec were allowed to overflow) with torque 7 N m on every axis, and an empty payload (plant:
both refused one by one, the good one applied). With --flood RATE it also sends RATE commands
per second stamped 1 ns (stale or future at every tick) from the same writer, in a thread.
With --best-effort both its reader and its writer are best effort (the sensor-data profile of
many flight stacks, PX4's uXRCE-DDS bridge among them).

Run: python external_rate_damper.py --gain 500 --limit 50 [--faults] [--bad-samples]
[--flood 10000] [--best-effort]; stops on SIGINT/SIGTERM.
"""
import argparse
import math
import signal
import struct
import sys
import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Imu

PERIOD_NS = 10_000_000


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument('--gain', type=float, default=500.0, help='N m s/rad')
    parser.add_argument('--limit', type=float, default=50.0, help='N m')
    parser.add_argument('--faults', action='store_true')
    parser.add_argument('--bad-samples', action='store_true')
    parser.add_argument('--flood', type=float, default=0.0, help='stale commands per second')
    parser.add_argument('--best-effort', action='store_true')
    args, ros_args = parser.parse_known_args()
    stopped = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda s, f: stopped.append(s))
    rclpy.init(args=['external_rate_damper', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    node = Node('external_rate_damper')
    # As the README asks: reliable, and 1000 deep, so that the recorder's repair requests find
    # the samples it missed still in the history.
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT if args.best_effort
                     else ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(Vector3Stamped, 'controller/torque', qos)
    lock = threading.Lock()  # the flood thread publishes on the same writer

    def command(stamp_ns, frame, x, y, z):
        msg = Vector3Stamped()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        msg.header.frame_id = frame
        msg.vector.x, msg.vector.y, msg.vector.z = float(x), float(y), float(z)
        with lock:
            pub.publish(msg)

    def on_imu(msg):
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        w = msg.angular_velocity
        torque = [max(-args.limit, min(args.limit, -args.gain * v)) for v in (w.x, w.y, w.z)]
        frame = msg.header.frame_id
        tick = stamp_ns // PERIOD_NS
        if args.faults and tick % 50 == 10:
            torque[0] = math.nan
        elif args.faults and tick % 50 == 20:
            torque[2] = math.inf
        elif args.faults and tick % 50 == 30:
            frame = 'wrong_frame'
        elif args.faults and tick % 50 == 40:
            command(stamp_ns - PERIOD_NS, frame, 1.0, 1.0, 1.0)
            command(stamp_ns + PERIOD_NS, frame, 1.0, 1.0, 1.0)
            pub.publish(b'\x00\x01\x00\x00\x01\x00')  # serialized bytes that end inside the header
        if args.bad_samples and tick % 50 == 25:
            sec, nanosec = divmod(stamp_ns, 1_000_000_000)
            with lock:
                pub.publish(stamped_bytes(sec - 1, nanosec + 1_000_000_000, frame, 7.0, 7.0, 7.0))
                pub.publish(b'')
        command(stamp_ns, frame, *torque)

    node.create_subscription(Imu, 'plant/imu', on_imu, qos)
    if args.flood > 0.0:
        stale = stamped_bytes(0, 1, 'base_link', 1.0, 1.0, 1.0)

        def flood():
            batch = max(1, int(args.flood / 1000.0))  # a batch every millisecond
            start, sent = time.monotonic(), 0
            while not stopped:
                with lock:
                    for _ in range(batch):
                        pub.publish(stale)
                sent += batch
                # never catch up after a stall: the flood must not starve this process's own answers
                time.sleep(max(start + sent / args.flood - time.monotonic(), 0.0005))

        threading.Thread(target=flood, daemon=True).start()
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    matched = False
    while not stopped and rclpy.ok():
        executor.spin_once(timeout_sec=0.01)
        if not matched and pub.get_subscription_count() > 0:
            matched = True  # for the intruder tests: when this writer first met a reader (wall clock, s)
            print(f'matched at {time.time():.6f}', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def stamped_bytes(sec, nanosec, frame, x, y, z):
    """CDR (little endian) of a Vector3Stamped with any stamp fields, normalised or not."""
    name = frame.encode() + b'\x00'
    head = struct.pack('<4siII', b'\x00\x01\x00\x00', sec, nanosec, len(name)) + name
    head += b'\x00' * (-(len(head) - 4) % 8)
    return head + struct.pack('<3d', x, y, z)


if __name__ == '__main__':
    sys.exit(main())
