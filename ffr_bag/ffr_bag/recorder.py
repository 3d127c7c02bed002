"""Record ROS 2 topics as their wire (CDR) bytes into a rosbag2 MCAP bag.

Run as ``ffr_recorder --ros-args -p bag_path:=runs/x/bag -p "topics:=[plant/state, plant/imu]"``.
Parameters:

- ``bag_path`` (string, required): folder of the new bag; must not exist yet.
- ``topics`` (string array, required): topics to record (relative names resolve in the node's
  namespace).
- ``topic_types`` (string array, optional): message type of each topic, same order, e.g.
  ``sensor_msgs/msg/Imu``; an empty entry or a missing list means "take the type from the
  graph" once a publisher of that topic appears.
- ``timestamp_source`` (string, default ``receive``): ``receive`` stamps each message with the
  node clock at reception (sim time when ``use_sim_time`` is true), like ``ros2 bag record``;
  ``header`` uses the message's own ``header.stamp`` where its type starts with a
  std_msgs/Header, the time itself for rosgraph_msgs/Clock (so a lock-step run gives the same
  bag twice), and for other types (plant/outcome) the latest stamp the bag holds so far: the
  node clock is the wall clock, which would put one message 57 years after the rest of a
  sim-time bag and stretch its timeline in Foxglove and ``ros2 bag info`` to match.
- ``qos_depth`` (integer, default 1000): keep-last depth of every subscription.
- ``ready_file`` (string, optional): a file the recorder writes once every topic of
  ``ready_topics`` (default: all of ``topics``) has at least one matched publisher, so that a
  process that must not publish before the recorder listens (the lock-step plant) can wait for it.
- ``stats_file`` (string, optional): a JSON file rewritten (atomically) every second and at the
  end: messages per topic, stamps that could not be read, and the recorder's ``state``
  (``recording``, ``closed``, ``disk_full``, ``write_failed``) with the error, for the run script.

The bag is written by ``ffr.bagfile.mcap_bag.BagWriter``: every message as the bytes it arrived
as (raw subscriptions; nothing is parsed but the leading stamp with ``timestamp_source:=header``),
in chunks closed at least every ``CHUNK_AGE_S``, so a SIGKILL loses at most the last fraction of a
second and ``ffr-sim bag recover`` finishes the rest. Each topic's channel is made at its first
message and carries its publishers' offered QoS and type hash (as ``ros2 bag record`` writes them).

SIGINT, SIGTERM and SIGHUP stop the recorder; messages queued or in flight at the signal are
still taken (see `drain`) and the bag is closed (MCAP summary and metadata.yaml written) on every
way out. A topic whose type cannot be resolved is logged and left out; the others go on. A full
disk stops the recording: the space kept in reserve is given back, the bag is closed with what it
holds, and the recorder exits with EXIT_DISK_FULL (7); any other write error gives
EXIT_WRITE_FAILED (5).
"""
from __future__ import annotations

import errno
import importlib
import json
import os
import struct
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import rclpy
from rclpy.exceptions import ParameterUninitializedException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription
from rclpy.task import Future
from rosbags.typesys.base import Nodetype

from ffr.bagfile.mcap_bag import BagWriter
from ffr_bag.bag_io import RESERVE_BYTES, MessageTypeError, bench_typestore, ensure_msgtype
from ffr_ros.node_process import StopFlag, run_node_process
from ffr_ros.qos import EitherReliability, is_torque_topic

if TYPE_CHECKING:
    from rclpy.qos import QoSProfile as _QoS
    from rosbags.typesys.store import Typestore

#: Exit codes of the recorder (the run script maps them onto its own table, docs/faults.md).
EXIT_WRITE_FAILED = 5
EXIT_DISK_FULL = 7
STATS_PERIOD_S = 1.0

# The plant steps at 1 kHz and may publish every step. Reliable delivery so that nothing is
# dropped by the middleware; keep-last 1000 holds one second of 1 kHz traffic per topic, which
# rides out a stall of the recorder's Python thread (garbage collection, a slow disk write)
# without the reader queue overwriting unread samples. Volatile: the recorder only wants what is
# published while it runs.
DEFAULT_QOS_DEPTH = 1000

# Granularity of the spin loop: how quickly a stop signal and topic discovery are noticed.
SPIN_PERIOD_S = 0.05
# After a stop request: how long to keep spinning for messages still in flight, how many empty
# non-blocking spins in a row mean the queues are empty (an executor event that is not a message,
# such as a graph change, also makes one spin take no message), and a bound on the whole drain.
DRAIN_GRACE_S = 0.05
DRAIN_EMPTY_SPINS = 3
DRAIN_LIMIT_S = 2.0

TIMESTAMP_SOURCES = ('receive', 'header')

# CDR encapsulation header: 2 bytes representation identifier, 2 bytes options; an odd second
# byte means little endian (CDR_LE, PL_CDR_LE, CDR2_LE, ...).
_CDR_HEADER_BYTES = 4


class RecorderError(RuntimeError):
    """A recorder parameter is missing or invalid."""


def recorder_qos(depth: int) -> QoSProfile:
    """Return the subscription QoS: reliable, volatile, keep-last `depth` (DEFAULT_QOS_DEPTH)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


# Types whose first field puts a builtin_interfaces/Time right after the CDR encapsulation header.
_LEADING_STAMP_TYPES = (
    (Nodetype.NAME, 'std_msgs/msg/Header'),
    (Nodetype.NAME, 'builtin_interfaces/msg/Time'),
)


def starts_with_stamp(typestore: Typestore, msgtype: str) -> bool:
    """Return True when the first field of `msgtype` is a std_msgs/Header or a Time.

    A Header starts with its stamp; rosgraph_msgs/Clock's only field is a Time.
    """
    fields = typestore.fielddefs[msgtype][1]
    return bool(fields) and fields[0][1] in _LEADING_STAMP_TYPES


# Array types whose elements start with a std_msgs/Header: the stamp of the first element (after
# the uint32 element count) stamps the message, so that plant/markers sits on the bag's sim-time
# axis with the other topics (Foxglove plays a bag by these timestamps).
_FIRST_ELEMENT_STAMP_TYPES = {'visualization_msgs/msg/MarkerArray': 4}


def leading_stamp_ns(raw: bytes, offset: int = 0) -> int:
    """Return the leading stamp in ns from the CDR bytes of a message for which
    `starts_with_stamp` holds.

    The stamp (int32 sec, uint32 nanosec) is the first thing after the encapsulation header and
    is 4-byte aligned there, in the byte order the encapsulation header names.
    """
    sec, nanosec = (_STAMP_LE if raw[1] & 1 else _STAMP_BE).unpack_from(raw, _CDR_HEADER_BYTES + offset)
    return sec * 1_000_000_000 + nanosec


_STAMP_LE = struct.Struct('<iI')
_STAMP_BE = struct.Struct('>iI')


@dataclass
class TopicRecording:
    """What the recorder knows about one topic it records."""

    topic: str
    msgtype: str | None
    channel: int | None = None  # the bag's channel id, made at the first message
    stamp_from_message: bool = False
    stamp_offset: int = 0  # bytes between the encapsulation header and the stamp
    count: int = 0
    refused: bool = False  # its type could not be used: not recorded, logged once
    last_timestamp_ns: int = 0
    unreadable_stamps: int = 0  # messages whose bytes hold no usable stamp (recorded anyway)
    subscription: Subscription | None = None


_INFINITE_S = 2147483647  # rmw's "infinite" duration: sec 2^31 - 1, nsec 2^32 - 1


def _duration(duration: object) -> dict[str, int]:
    nanoseconds = int(getattr(duration, 'nanoseconds', 0))
    sec, nsec = divmod(nanoseconds, 1_000_000_000)
    if sec >= _INFINITE_S:
        return {'sec': _INFINITE_S, 'nsec': 4294967295}
    return {'sec': int(sec), 'nsec': int(nsec)}


def qos_dict(qos: _QoS) -> dict[str, object]:
    """An offered QoS profile as rosbag2 Jazzy writes it (metadata version 9)."""
    return {
        'history': qos.history.name.lower(), 'depth': int(qos.depth),
        'reliability': qos.reliability.name.lower(), 'durability': qos.durability.name.lower(),
        'deadline': _duration(qos.deadline), 'lifespan': _duration(qos.lifespan),
        'liveliness': qos.liveliness.name.lower(),
        'liveliness_lease_duration': _duration(qos.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(qos.avoid_ros_namespace_conventions),
    }


def type_hash_text(type_hash: object) -> str:
    """An rclpy TypeHash as the RIHS string rosbag2 writes (``RIHS01_<64 hex digits>``); '' if unset."""
    version = int(getattr(type_hash, 'version', -1))
    value = bytes(getattr(type_hash, 'value', b''))
    return f'RIHS{version:02d}_{value.hex()}' if version > 0 else ''


class BagRecorder:
    """Owns the bag writer, and the space kept in reserve beside it for closing it on a full disk."""

    def __init__(self, bag_path: Path, typestore: Typestore) -> None:
        self._typestore = typestore
        self._writer = BagWriter(bag_path)
        self._reserve = bag_path / '.ffr_reserve'
        with open(self._reserve, 'wb') as handle:
            os.posix_fallocate(handle.fileno(), 0, RESERVE_BYTES)
        self._closed = False

    def add_topic(self, topic: str, msgtype: str, offered_qos: list[dict[str, object]], type_hash: str) -> int:
        """Add the topic's channel (its schema from the .msg files once per type); its channel id."""
        ensure_msgtype(self._typestore, msgtype)
        msgdef, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)
        return self._writer.add_channel(topic, msgtype, msgdef, offered_qos,
                                        type_hash or self._typestore.hash_rihs01(msgtype))

    def write(self, channel: int, timestamp_ns: int, raw: bytes, sequence: int) -> None:
        """Append one message's wire bytes at `timestamp_ns`."""
        self._writer.write(channel, timestamp_ns, raw, sequence)

    def tick(self) -> None:
        """Close the open chunk when it is old enough (see BagWriter.tick)."""
        self._writer.tick()

    def release_reserve(self) -> None:
        """Give the reserved space back to the file system (before closing on a full disk)."""
        try:
            self._reserve.unlink()
        except FileNotFoundError:
            pass

    def close(self, custom_data: dict[str, str] | None = None) -> None:
        """Finish the bag (MCAP summary and metadata.yaml); safe to call twice."""
        if not self._closed:
            self._closed = True
            self.release_reserve()
            self._writer.close(custom_data)


class RecorderNode(Node):
    """Subscribes with raw=True to the configured topics and writes every message to a bag."""

    def __init__(self) -> None:
        super().__init__('ffr_recorder')
        self.declare_parameter('bag_path', Parameter.Type.STRING)
        self.declare_parameter('topics', Parameter.Type.STRING_ARRAY)
        self.declare_parameter('topic_types', Parameter.Type.STRING_ARRAY)
        self.declare_parameter('timestamp_source', 'receive')
        self.declare_parameter('qos_depth', DEFAULT_QOS_DEPTH)
        self.declare_parameter('ready_file', '')
        self.declare_parameter('ready_topics', Parameter.Type.STRING_ARRAY)
        self.declare_parameter('stats_file', '')

        bag_path = self._required('bag_path')
        topics = list(self._required('topics'))
        types = self._optional('topic_types') or []
        self._timestamp_source = self.get_parameter('timestamp_source').value
        self._latest_stamp_ns = 0  # the latest timestamp written, over all topics
        depth = self.get_parameter('qos_depth').value
        self._validate(bag_path, topics, types, depth)
        self._bag_path = bag_path

        self._qos = recorder_qos(depth)
        self._typestore = bench_typestore()
        self._recordings: dict[str, TopicRecording] = {}
        for topic, msgtype in zip(topics, types + [''] * (len(topics) - len(types))):
            resolved = self.resolve_topic_name(topic)
            if resolved in self._recordings:
                raise RecorderError(
                    f'parameter topics={topics!r} names {resolved} twice; allowed: each once')
            self._recordings[resolved] = TopicRecording(resolved, msgtype or None)
        for recording in self._recordings.values():
            if recording.msgtype is not None:
                ensure_msgtype(self._typestore, recording.msgtype)
                _import_message_class(recording.msgtype)
        self.messages_received = 0
        self._ready_file = str(self.get_parameter('ready_file').value or '')
        ready_topics = self._optional('ready_topics')
        self._ready_topics = (
            [self.resolve_topic_name(t) for t in ready_topics] if ready_topics else list(self._recordings))
        unknown = sorted(set(self._ready_topics) - set(self._recordings))
        if unknown:
            raise RecorderError(
                f'parameter ready_topics names {unknown}, which are not in topics; allowed: recorded topics')
        self._ready_written = not self._ready_file
        self._stats_file = str(self.get_parameter('stats_file').value or '')
        self._next_stats = 0.0
        #: recording, closed, disk_full or write_failed (then ``error`` says what happened)
        self.state = 'recording'
        self.error = ''
        try:
            self._bag = BagRecorder(Path(bag_path), self._typestore)
        except OSError as error:
            raise RecorderError(f'parameter bag_path={bag_path!r}: the bag cannot be written there '
                                f'({error.strerror or error})') from None
        try:
            for recording in self._recordings.values():
                if recording.msgtype is not None:
                    self._subscribe(recording)
        except BaseException:
            self._bag.close()
            raise
        self.get_logger().info(
            f'recording {sorted(self._recordings)} into {bag_path} '
            f'(timestamps: {self._timestamp_source}, qos depth {depth})')

    def _required(self, name: str) -> object:
        value = self._optional(name)
        if value is None or value == '' or value == []:
            raise RecorderError(f'parameter {name!r} is required and was not set')
        return value

    def _optional(self, name: str) -> object:
        try:
            parameter = self.get_parameter(name)
        except ParameterUninitializedException:
            return None
        if parameter.type_ == Parameter.Type.NOT_SET:
            return None
        return parameter.value

    def _validate(self, bag_path: str, topics: list[str], types: list[str], depth: int) -> None:
        if Path(bag_path).exists():
            raise RecorderError(
                f'parameter bag_path={bag_path!r} already exists; a new bag needs a new folder')
        if len(types) > len(topics):
            raise RecorderError(
                f'parameter topic_types has {len(types)} entries for {len(topics)} topics; '
                'allowed: at most one type per topic, in the same order')
        if self._timestamp_source not in TIMESTAMP_SOURCES:
            raise RecorderError(
                f'parameter timestamp_source={self._timestamp_source!r}; '
                f'allowed: {", ".join(TIMESTAMP_SOURCES)}')
        if not isinstance(depth, int) or depth < 1:
            raise RecorderError(f'parameter qos_depth={depth!r}; allowed: an integer >= 1')

    def _subscribe(self, recording: TopicRecording) -> None:
        assert recording.msgtype is not None
        recording.stamp_from_message = (
            self._timestamp_source == 'header'
            and (starts_with_stamp(self._typestore, recording.msgtype)
                 or recording.msgtype in _FIRST_ELEMENT_STAMP_TYPES))
        recording.stamp_offset = _FIRST_ELEMENT_STAMP_TYPES.get(recording.msgtype, 0)
        msg_class = _import_message_class(recording.msgtype)

        def on_message(raw: bytes) -> None:
            self._record(recording, raw)

        if is_torque_topic(recording.topic):  # reliable or best-effort writers (ffr_ros.qos)
            recording.subscription = EitherReliability(self, msg_class, recording.topic, on_message,
                                                       self._qos.depth).subscription
        else:
            # No message-lost event: with the events executor, taking it while Fast DDS reports a
            # loss deadlocks the recorder (rmw_fastrtps' take_event / on_sample_lost lock-order
            # inversion, fixed upstream in ros2/rmw_fastrtps#890, not in the pinned Jazzy wheels;
            # seen here in 2 of 7 five-second pauses). What is missing is found by comparing the bag
            # with what the nodes published (ffr_bag.run_support.record_check).
            recording.subscription = self.create_subscription(
                msg_class, recording.topic, on_message, self._qos, raw=True)
        self.get_logger().info(f'subscribed to {recording.topic} [{recording.msgtype}]')

    def _open_channel(self, recording: TopicRecording) -> int:
        """The topic's bag channel, made now with its publishers' offered QoS and type hash."""
        assert recording.msgtype is not None
        publishers = self.get_publishers_info_by_topic(recording.topic)
        offered = [qos_dict(info.qos_profile) for info in publishers]
        hashes = [type_hash_text(info.topic_type_hash) for info in publishers if info.topic_type == recording.msgtype]
        recording.channel = self._bag.add_topic(recording.topic, recording.msgtype, offered,
                                                next((h for h in hashes if h), ''))
        return recording.channel

    def _stamp(self, recording: TopicRecording, raw: bytes) -> int:
        if recording.stamp_from_message:
            try:
                timestamp = leading_stamp_ns(raw, recording.stamp_offset)
            except (struct.error, IndexError):
                timestamp = -1
            if timestamp >= 0:
                return timestamp
            # Bytes too short for a stamp, or a negative one (a faulty publisher): recorded all the
            # same, at the topic's last timestamp so that the bag stays in order.
            recording.unreadable_stamps += 1
            self.get_logger().warning(
                f'{recording.topic}: a message of {len(raw)} bytes has no usable stamp; recorded at '
                f'the topic\'s last timestamp', throttle_duration_sec=1.0)
            return recording.last_timestamp_ns
        if self._timestamp_source == 'header':
            # no stamp of its own: on the bag's time axis, with what was recorded last
            return self._latest_stamp_ns
        return max(0, self.get_clock().now().nanoseconds)

    def _record(self, recording: TopicRecording, raw: bytes) -> None:
        if self.state != 'recording':
            return
        timestamp = self._stamp(recording, raw)
        try:
            channel = recording.channel if recording.channel is not None else self._open_channel(recording)
            self._bag.write(channel, timestamp, raw, recording.count)
        except OSError as error:
            self._write_failed(error)
            return
        recording.last_timestamp_ns = timestamp
        self._latest_stamp_ns = max(self._latest_stamp_ns, timestamp)
        recording.count += 1
        self.messages_received += 1

    def _write_failed(self, error: OSError) -> None:
        """Stop recording after a write error; a full disk is told apart (the bag is closed by close_bag)."""
        self.state = 'disk_full' if error.errno in (errno.ENOSPC, errno.EDQUOT) else 'write_failed'
        self.error = f'{error.strerror or error} ({error.filename or self._bag_path})'
        self.get_logger().error(
            f'writing the bag failed: {self.error}; recording stopped with '
            f'{self.messages_received} messages: {self.counts()}')
        self._bag.release_reserve()

    def counts(self) -> dict[str, int]:
        """Messages recorded per topic."""
        return {r.topic: r.count for r in self._recordings.values()}

    def write_stats(self, force: bool = False) -> None:
        """Rewrite ``stats_file`` (atomically) once a second, or now with `force`."""
        now = time.monotonic()
        if not self._stats_file or (not force and now < self._next_stats):
            return
        self._next_stats = now + STATS_PERIOD_S
        stats = {'state': self.state, 'error': self.error, 'counts': self.counts(),
                 'unreadable_stamps': {r.topic: r.unreadable_stamps for r in self._recordings.values()
                                       if r.unreadable_stamps}}
        tmp = self._stats_file + '.tmp'
        try:
            with open(tmp, 'w') as handle:
                json.dump(stats, handle)
            os.replace(tmp, self._stats_file)
        except OSError as error:
            self.get_logger().warning(f'could not write {self._stats_file}: {error}', throttle_duration_sec=10.0)

    def write_ready_file(self) -> None:
        """Write `ready_file` once every topic of `ready_topics` has a matched publisher."""
        if self._ready_written:
            return
        for topic in self._ready_topics:
            subscription = self._recordings[topic].subscription
            if subscription is None or subscription.get_publisher_count() < 1:
                return
        Path(self._ready_file).write_text('matched: ' + ' '.join(self._ready_topics) + '\n')
        self._ready_written = True
        self.get_logger().info(f'every ready topic has a matched publisher: wrote {self._ready_file}')

    def tick(self) -> None:
        """Between spins: close an old chunk, rewrite the stats file when due."""
        try:
            self._bag.tick()
        except OSError as error:
            if self.state == 'recording':
                self._write_failed(error)
        self.write_stats()

    def discover_types(self) -> None:
        """Subscribe to every still untyped topic whose type now shows in the graph."""
        untyped = [r for r in self._recordings.values() if r.msgtype is None and not r.refused]
        if not untyped:
            return
        graph = dict(self.get_topic_names_and_types())
        for recording in untyped:
            types = graph.get(recording.topic)
            if not types:
                continue
            if len(types) > 1:
                self.get_logger().error(
                    f'topic {recording.topic} carries several types {types}; not recorded, '
                    'name its type in topic_types')
                recording.refused = True
                continue
            try:
                ensure_msgtype(self._typestore, types[0])
                _import_message_class(types[0])
            except MessageTypeError as error:
                self.get_logger().error(f'topic {recording.topic} not recorded: {error}')
                recording.refused = True
                continue
            recording.msgtype = types[0]
            self._subscribe(recording)

    def close_bag(self) -> None:
        """Finish the bag (a channel for every subscribed topic, even without messages) and log
        how much each topic got; on a write error the bag keeps what was written before it."""
        try:
            if self.state == 'recording':
                for recording in self._recordings.values():
                    if recording.subscription is not None and recording.channel is None:
                        self._open_channel(recording)
            self._bag.close({'ffr_state': 'closed' if self.state == 'recording' else self.state})
            if self.state == 'recording':
                self.state = 'closed'
        except OSError as error:
            if self.state == 'recording':
                self._write_failed(error)
            self.get_logger().error(f'closing the bag failed: {error}; ffr-sim bag recover can finish it')
        self.write_stats(force=True)
        self.get_logger().info(f'bag {self.state}; messages per topic: {self.counts()}')


def _import_message_class(msgtype: str) -> type:
    """Import the rclpy message class of "pkg/msg/Name".

    Raises:
        MessageTypeError: the interface package's Python code is not installed.
    """
    package, _, name = msgtype.split('/')
    try:
        module = importlib.import_module(f'{package}.msg')
        return getattr(module, name)
    except (ImportError, AttributeError) as error:
        raise MessageTypeError(
            f'message type {msgtype!r} has no importable Python class ({error})') from error


def spin_until_stopped(node: RecorderNode, executor: EventsExecutor, stop: StopFlag) -> None:
    """Spin in slices of SPIN_PERIOD_S (the EventsExecutor's untimed spin hangs) until a stop signal.

    Each slice takes every message that arrives within it inside the executor
    (``spin_until_future_complete`` on a future that never completes), instead of one
    ``spin_once`` and one pass of this loop per message: the loop's bookkeeping (discovery, ready
    file, chunk age, stats) runs once a slice, and the recorder, which competes with the loop's
    nodes for the machine's cores, spends less CPU per message.
    """
    next_discovery = 0.0
    slice_end = Future()  # never completed: each spin lasts its whole slice
    while stop.signal_name is None and rclpy.ok() and node.state == 'recording':
        now = time.monotonic()
        if now >= next_discovery:
            node.discover_types()
            next_discovery = now + 0.1
        node.write_ready_file()
        executor.spin_until_future_complete(slice_end, timeout_sec=SPIN_PERIOD_S)
        node.tick()


def drain(node: RecorderNode, executor: EventsExecutor) -> None:
    """Take the messages still queued or in flight when the stop signal came, then return.

    First DRAIN_GRACE_S of normal spinning takes messages that were still in the middleware
    (loopback delivery is ~1 ms, p99 ~2 ms); then non-blocking spins until DRAIN_EMPTY_SPINS in
    a row take no message, so a topic that keeps streaming does not hold the recorder open.
    Bounded by DRAIN_LIMIT_S in all.
    """
    start = time.monotonic()
    while rclpy.ok() and time.monotonic() < start + DRAIN_GRACE_S:
        executor.spin_once(timeout_sec=0.01)
    empty_spins = 0
    deadline = start + DRAIN_LIMIT_S
    while rclpy.ok() and empty_spins < DRAIN_EMPTY_SPINS and time.monotonic() < deadline and node.state == 'recording':
        before = node.messages_received
        executor.spin_once(timeout_sec=0.0)
        empty_spins = empty_spins + 1 if node.messages_received == before else 0


def record(node: RecorderNode, executor: EventsExecutor, stop: StopFlag) -> int:
    """Record until a stop signal, then take what is still in flight (the bag closes on the way out)."""
    spin_until_stopped(node, executor, stop)
    if node.state == 'recording':
        drain(node, executor)
    if stop.signal_name is not None:
        node.get_logger().info(f'stopping on {stop.signal_name}')
    node.close_bag()
    return {'disk_full': EXIT_DISK_FULL, 'write_failed': EXIT_WRITE_FAILED}.get(node.state, 0)


def main(args: list[str] | None = None) -> int:
    """Console script ``ffr_recorder``: record until a signal, then close the bag."""
    return run_node_process(RecorderNode, 'ffr_recorder', args, (RecorderError, MessageTypeError), record,
                            before_destroy=RecorderNode.close_bag)

if __name__ == '__main__':
    sys.exit(main())
