"""The shared main loop of the nodes that answer each plant tick (guidance, controller)."""
from __future__ import annotations

import sys
from typing import Callable, Sequence

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from ffr.controller_factory import ParameterError
from ffr_plant_node import contract
from ffr_plant_node.node_parameters import NodeParameterError
from ffr_plant_node.plant_node import ACK_TIMEOUT_S, SPIN_SLICE_S, StopFlag
from ffr_plant_node.process_tuning import freeze_startup_objects


def serve_until_signal(make_node: Callable[[], Node], node_name: str, args: list[str] | None,
                       publishers: Callable[[Node], Sequence], summary: Callable[[Node], str]) -> int:
    """Run a responder node until SIGINT/SIGTERM; exit 2 on a bad parameter, 0 otherwise.

    EventsExecutor with spin_once(timeout) (spin() without a timeout hangs in this rclpy build);
    before exiting, the node waits for its readers to acknowledge what it published, so the
    recorder keeps every sample.
    """
    stop = StopFlag()
    stop.install()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        try:
            node = make_node()
        except (ParameterError, NodeParameterError) as error:
            print(f'{node_name}: {error}', file=sys.stderr)
            return 2
        executor = EventsExecutor()
        executor.add_node(node)
        freeze_startup_objects()
        while stop.signal_name is None and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_SLICE_S)
            node.flush()
        contract.wait_for_acks(tuple(publishers(node)), ACK_TIMEOUT_S)
        node.get_logger().info(f'stopping on {stop.signal_name}: {summary(node)}')
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
