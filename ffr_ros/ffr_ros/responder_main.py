"""The shared main loop of the nodes that answer each plant tick (guidance, controller)."""
from __future__ import annotations

from typing import Callable, Sequence

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from ffr.scenario.factory import ParameterError
from ffr_ros.intruders import guard_single_writer_inputs
from ffr_ros.node_parameters import NodeParameterError
from ffr_ros.node_process import SPIN_SLICE_S, StopFlag, run_node_process
from ffr_ros.qos import ACK_TIMEOUT_S, wait_for_acks


def serve_until_signal(make_node: Callable[[], Node], node_name: str, args: list[str] | None,
                       publishers: Callable[[Node], Sequence], summary: Callable[[Node], str]) -> int:
    """Run a responder node until SIGINT/SIGTERM; exit 2 on a bad parameter, 0 otherwise.

    Before exiting, the node waits for its readers to acknowledge what it published, so the
    recorder keeps every sample.
    """
    def serve(node: Node, executor: EventsExecutor, stop: StopFlag) -> int:
        while stop.signal_name is None and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_SLICE_S)
            node.flush()
        wait_for_acks(tuple(publishers(node)), ACK_TIMEOUT_S)
        node.get_logger().info(f'stopping on {stop.signal_name}: {summary(node)}')
        return 0

    def guarded_node() -> Node:
        # a second writer on an input is refused before any of its samples is used (ffr_ros.intruders)
        return guard_single_writer_inputs(make_node())

    return run_node_process(guarded_node, node_name, args, (ParameterError, NodeParameterError), serve)
