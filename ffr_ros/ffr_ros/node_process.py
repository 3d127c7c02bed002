"""The life of one node process: signals, rclpy, the node, its executor, and a clean way out."""
from __future__ import annotations

import ctypes
import json
import os
import signal
import sys
import threading
from typing import TYPE_CHECKING, Callable

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions

from ffr_ros.process_tuning import freeze_startup_objects

if TYPE_CHECKING:
    from types import FrameType

    from rclpy.node import Node

# Longest single ``spin_once`` of a node's loop while it waits, s: a stop signal (and, in the
# plant, the end of a wait for a command) is noticed at most this late.
SPIN_SLICE_S = 0.05


class StopFlag:
    """Set by SIGINT, SIGTERM or SIGHUP; the node's loop polls it and ends at its next check."""

    def __init__(self) -> None:
        self.signal_name: str | None = None

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        self.signal_name = signal.Signals(signum).name

    def install(self) -> None:
        for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(signum, self)


#: Set by the run scripts for the processes they start: stop when the script dies.
STOP_WITH_PARENT_ENV = 'FFR_STOP_WITH_PARENT'
#: The pid of the script that set it (the process a node must find as its parent).
PARENT_PID_ENV = 'FFR_PARENT_PID'
_PR_SET_PDEATHSIG = 1


def stop_with_parent(stop: StopFlag) -> str:
    """With ``FFR_STOP_WITH_PARENT=1``, have the kernel send SIGTERM when the parent dies.

    A script killed by SIGKILL cannot stop what it started; the parent-death signal
    (``prctl(PR_SET_PDEATHSIG)``, Linux) does it for it, so the nodes end the documented way (the
    recorder closes its bag) within a spin slice. ``FFR_PARENT_PID`` names the script: a node whose
    parent is already another process (the script died before the request) stops at once.

    Returns:
        What was done, for the log: ``off``, ``armed``, ``parent gone`` or ``unavailable``.
    """
    if os.environ.get(STOP_WITH_PARENT_ENV) != '1':
        return 'off'
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
            return 'unavailable'
    except (OSError, AttributeError):
        return 'unavailable'
    expected = os.environ.get(PARENT_PID_ENV, '')
    if expected.isdigit() and os.getppid() != int(expected):
        stop.signal_name = 'SIGTERM (the run script was gone at start-up)'
        return 'parent gone'
    return 'armed'


#: Set by the run scripts: a folder where each node keeps ``<node name>.json``, the messages it has
#: published per topic, rewritten every PUBLISHED_PERIOD_S and at exit (so the count of a node
#: killed by SIGKILL is at most that old).
PUBLISHED_DIR_ENV = 'FFR_PUBLISHED_DIR'
PUBLISHED_PERIOD_S = 0.5


class PublicationCounter:
    """Counts what each publisher of a node publishes and keeps the counts in a JSON file."""

    def __init__(self, node: Node, path: str) -> None:
        self.path = path
        self.counts: dict[str, int] = {}
        self._stop = threading.Event()
        for publisher in list(node.publishers):
            self._wrap(publisher)
        self._thread = threading.Thread(target=self._keep_writing, name='publication-counter', daemon=True)
        self._thread.start()

    def _wrap(self, publisher: object) -> None:
        topic = publisher.topic_name
        counts = self.counts
        counts.setdefault(topic, 0)
        publish = publisher.publish

        def counted(msg: object) -> None:
            publish(msg)
            counts[topic] += 1

        publisher.publish = counted

    def write(self) -> None:
        """Write the counts (atomically: a temporary file, then rename)."""
        tmp = f'{self.path}.tmp'
        try:
            with open(tmp, 'w') as handle:
                json.dump(dict(self.counts), handle)
            os.replace(tmp, self.path)
        except OSError:
            pass  # a full disk: the run script reports what it cannot compare

    def _keep_writing(self) -> None:
        while not self._stop.wait(PUBLISHED_PERIOD_S):
            self.write()

    def close(self) -> None:
        self._stop.set()
        self.write()


def run_node_process(make_node: Callable[[], Node], node_name: str, args: list[str] | None,
                     refused: tuple[type[Exception], ...],
                     body: Callable[[Node, EventsExecutor, StopFlag], int],
                     before_destroy: Callable[[Node], None] | None = None) -> int:
    """Build the node, run ``body(node, executor, stop)`` and return its exit code.

    The signal handlers are ours, not rclpy's (rclpy's would shut the context down before the
    node has drained, acknowledged or closed what it must). A construction error of a type in
    ``refused`` (a bad parameter) is printed naming the node and gives exit code 2. The
    EventsExecutor is the one every node spins (``spin_once`` with a timeout; its untimed spin
    hangs in this rclpy build). With ``FFR_PUBLISHED_DIR`` set the node's publications are
    counted per topic (``PublicationCounter``). On every way out ``before_destroy(node)`` runs (the recorder
    closes its bag there), then the node is destroyed and rclpy shut down. A process started by
    the run scripts stops when the script dies, even by SIGKILL (``stop_with_parent``).
    """
    stop = StopFlag()
    stop.install()
    stop_with_parent(stop)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    counter = None
    try:
        try:
            node = make_node()
        except refused as error:
            print(f'{node_name}: {error}', file=sys.stderr)
            return 2
        published_dir = os.environ.get(PUBLISHED_DIR_ENV, '')
        if published_dir:
            counter = PublicationCounter(node, os.path.join(published_dir, f'{node_name}.json'))
        executor = EventsExecutor()
        executor.add_node(node)
        freeze_startup_objects()
        return body(node, executor, stop)
    finally:
        if counter is not None:
            counter.close()
        if node is not None:
            if before_destroy is not None:
                before_destroy(node)
            node.destroy_node()
        rclpy.try_shutdown()
