"""An intruder: a second writer on plant/state, as a stray process (a replay, a test tool) would be.

It publishes ffr_msgs/PlantState at 100 Hz with a large body rate (1 rad/s on every axis) and
the stamp of tick 0, which would reset a control law or hang the guidance if anyone used it.
When its writer first matches a reader it prints ``matched at <time.time()>`` (wall clock, s),
so a test can tell how soon the plant named it. Run: python state_spoofer.py; stops on
SIGINT / SIGTERM.
"""
import signal
import sys
import time

import rclpy
from ffr_msgs.msg import PlantState
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions


def main() -> int:
    stopped = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda s, f: stopped.append(s))
    rclpy.init(args=sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    node = Node('state_spoofer')
    pub = node.create_publisher(PlantState, 'plant/state', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    msg = PlantState()
    msg.header.frame_id = 'base_link'
    msg.omega_bn_b.x = msg.omega_bn_b.y = msg.omega_bn_b.z = 1.0
    msg.q_bn.w = 1.0
    matched = False
    while not stopped:
        if not matched and pub.get_subscription_count() > 0:
            matched = True
            print(f'matched at {time.time():.6f}', flush=True)
        pub.publish(msg)
        time.sleep(0.01)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
