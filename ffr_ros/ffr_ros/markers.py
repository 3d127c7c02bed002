"""3D markers of the spacecraft (visualization_msgs/MarkerArray on ``plant/markers``).

The scene itself (hub box and axes, reference ghost axes, torque arrow, the appendages through
their nodes at true and exaggerated scale) is computed by ``ffr.report.markers``; this module
turns it into messages and publishes it from the plant at ``marker_rate_hz`` of simulated time.

``PlantMarkers`` is what the plant node holds: it subscribes (raw) to ``guidance/reference`` for
the reference attitude, and at each control tick ``tick(k, t_ns)`` is called once, after the
tick's loop inputs are out (so the markers are built while guidance and controller compute).
The markers of a marker tick k are sent stamped t_k once the torque the plant applied from t_k on
is known (the next tick) and the reference of tick k has been received (at most
``REFERENCE_WAIT_TICKS`` later: the same reference whatever the executor's order, so a lock-step
bag stays the same bag); ``finish()`` sends the rest. Standard types only, so Foxglove
and RViz draw them without custom definitions; every marker is in the inertial frame.
"""
from __future__ import annotations

import struct
import time
from typing import TYPE_CHECKING, Any, Callable, Iterable

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker as MarkerMsg
from visualization_msgs.msg import MarkerArray

from ffr.report import markers as scene_markers
from ffr_ros import topics, wire

if TYPE_CHECKING:
    from rclpy.node import Node

MARKERS_TOPIC = topics.MARKERS_TOPIC
MARKER_TYPE = 'visualization_msgs/msg/MarkerArray'

_KINDS = {
    scene_markers.CUBE: MarkerMsg.CUBE,
    scene_markers.ARROW: MarkerMsg.ARROW,
    scene_markers.LINE_STRIP: MarkerMsg.LINE_STRIP,
    scene_markers.LINE_LIST: MarkerMsg.LINE_LIST,
    scene_markers.TEXT: MarkerMsg.TEXT_VIEW_FACING,
}


def _point(p: np.ndarray) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _colour(c: Iterable[float]) -> ColorRGBA:
    r, g, b, a = (float(v) for v in c)
    return ColorRGBA(r=r, g=g, b=b, a=a)


def marker_message(marker: scene_markers.Marker, t_ns: int, frame_id: str) -> MarkerMsg:
    """One ``visualization_msgs/Marker`` (action ADD, no lifetime: it stays until replaced)."""
    msg = MarkerMsg()
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.header.frame_id = frame_id
    msg.ns = marker.ns
    msg.id = int(marker.id)
    msg.type = _KINDS[marker.kind]
    msg.action = MarkerMsg.ADD
    p, q = marker.position, marker.orientation
    msg.pose.position = _point(p)
    msg.pose.orientation.x, msg.pose.orientation.y = float(q[0]), float(q[1])
    msg.pose.orientation.z, msg.pose.orientation.w = float(q[2]), float(q[3])
    msg.scale.x, msg.scale.y, msg.scale.z = (float(v) for v in marker.scale)
    msg.color = _colour(marker.color)
    msg.lifetime = Duration(sec=0, nanosec=0)
    msg.frame_locked = False
    msg.points = [_point(p) for p in marker.points]
    msg.colors = [_colour(c) for c in marker.colors]
    msg.text = marker.text
    return msg


def marker_array(markers: Iterable[scene_markers.Marker], t_ns: int,
                 frame_id: str = topics.INERTIAL_FRAME_ID) -> MarkerArray:
    """The scene of one instant as a ``visualization_msgs/MarkerArray`` stamped ``t_ns``."""
    return MarkerArray(markers=[marker_message(m, t_ns, frame_id) for m in markers])


# How many ticks a captured scene waits for its tick's reference (a reference arrives on its own
# subscription and may be taken a few ticks after the torque it led to); past that the latest
# earlier reference is drawn.
REFERENCE_WAIT_TICKS = 20


class _CdrWriter:
    """Plain little-endian CDR (XCDR1, what Fast DDS writes for ROS 2 types): each primitive aligned
    to its size (at most 8) from the end of the 4-byte encapsulation header, strings as a uint32
    length with the NUL, sequences as a uint32 count (``ffr_ros.wire`` states the same rules)."""

    def __init__(self) -> None:
        self.buffer = bytearray(b'\x00\x01\x00\x00')

    def _align(self, size: int) -> None:
        pad = -(len(self.buffer) - 4) % size
        if pad:
            self.buffer += b'\x00' * pad

    def pack(self, code: str, size: int, *values: Any) -> None:
        self._align(size)
        self.buffer += struct.pack('<' + code, *values)

    def string(self, text: str) -> None:
        data = text.encode('utf-8') + b'\x00'
        self.pack('I', 4, len(data))
        self.buffer += data


def _encode_marker(w: _CdrWriter, m: scene_markers.Marker, sec: int, nanosec: int, frame_id: str) -> None:
    w.pack('iI', 4, sec, nanosec)                           # header.stamp
    w.string(frame_id)                                      # header.frame_id
    w.string(m.ns)
    w.pack('iii', 4, int(m.id), _KINDS[m.kind], MarkerMsg.ADD)
    p, q = m.position, m.orientation
    w.pack('7d', 8, float(p[0]), float(p[1]), float(p[2]), float(q[0]), float(q[1]), float(q[2]), float(q[3]))
    w.pack('3d', 8, *(float(v) for v in m.scale))
    w.pack('4f', 4, *(float(v) for v in m.color))
    w.pack('iI', 4, 0, 0)                                   # lifetime: forever (until replaced)
    w.pack('?', 1, False)                                   # frame_locked
    points = np.asarray(m.points, dtype='<f8').reshape(-1, 3)
    w.pack('I', 4, points.shape[0])
    if points.shape[0]:
        w._align(8)
        w.buffer += points.tobytes()
    colors = np.asarray(m.colors, dtype='<f4').reshape(-1, 4)
    w.pack('I', 4, colors.shape[0])
    w.buffer += colors.tobytes()
    _texture_fields(w)
    w.string(m.text)
    _mesh_fields(w)


def marker_array_cdr(markers: Iterable[scene_markers.Marker], t_ns: int,
                     frame_id: str = topics.INERTIAL_FRAME_ID) -> bytes:
    """The CDR bytes of ``marker_array(markers, t_ns, frame_id)``, packed directly (about twenty
    times cheaper than building the rclpy message and having it serialised)."""
    markers = list(markers)
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    buffer = bytearray(b'\x00\x01\x00\x00')
    buffer += _UINT32.pack(len(markers))
    head = _STAMP.pack(sec, nanosec) + _cdr_string(frame_id)  # header: stamp and frame_id
    for m in markers:
        _encode_marker_fast(buffer, m, head)
    return bytes(buffer)


# The same bytes as _encode_marker, with the constant runs packed once: the plant sends one array
# every few ticks, and the generic writer's two dozen pack calls per marker were most of its cost.
_UINT32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')
_KIND_ACTION = struct.Struct('<iii')
_POSE_SCALE_COLOUR = struct.Struct('<10d4f')  # pose (7 d), scale (3 d), then colour (4 f), no padding between
# lifetime (int32 0, uint32 0) and frame_locked False: 4-aligned after the colour
_LIFETIME_FRAME_LOCKED = bytes(9)


def _cdr_string(text: str) -> bytes:
    """A CDR string (uint32 length with the NUL, the bytes, the NUL), to be written 4-aligned."""
    data = text.encode('utf-8') + b'\x00'
    return _UINT32.pack(len(data)) + data


def _tail(start_mod_4: int, write: Callable[[_CdrWriter], None]) -> bytes:
    """The bytes `write` appends to a _CdrWriter whose body offset is `start_mod_4` (mod 4)."""
    w = _CdrWriter()
    w.buffer += bytes(start_mod_4)
    before = len(w.buffer)
    write(w)
    return bytes(w.buffer[before:])


def _texture_fields(w: _CdrWriter) -> None:
    w.string('')                                            # texture_resource
    w.pack('iI', 4, 0, 0)                                   # texture.header.stamp
    w.string('')                                            # texture.header.frame_id
    w.string('')                                            # texture.format
    w.pack('I', 4, 0)                                       # texture.data
    w.pack('I', 4, 0)                                       # uv_coordinates


def _mesh_fields(w: _CdrWriter) -> None:
    w.string('')                                            # mesh_resource
    w.string('')                                            # mesh_file.filename
    w.pack('I', 4, 0)                                       # mesh_file.data
    w.pack('?', 1, False)                                   # mesh_use_embedded_materials


# Only 4-byte alignment inside each run: its bytes depend on the start offset mod 4 alone.
_TEXTURE = _tail(0, _texture_fields)  # always starts 4-aligned (after the colours' float32s)
_MESH = tuple(_tail(r, _mesh_fields) for r in range(4))  # starts after the text: any offset
_PAD = tuple(bytes(n) for n in range(8))


def _encode_marker_fast(b: bytearray, m: scene_markers.Marker, head: bytes) -> None:
    """Append one Marker (as _encode_marker does) to `b`, a CDR buffer with its 4-byte header."""
    b += _PAD[-(len(b) - 4) % 4]
    b += head                                               # header.stamp, header.frame_id
    b += _PAD[-(len(b) - 4) % 4]
    b += _cdr_string(m.ns)
    b += _PAD[-(len(b) - 4) % 4]
    b += _KIND_ACTION.pack(int(m.id), _KINDS[m.kind], MarkerMsg.ADD)
    b += _PAD[-(len(b) - 4) % 8]
    p, q, sc, c = m.position, m.orientation, m.scale, m.color
    b += _POSE_SCALE_COLOUR.pack(float(p[0]), float(p[1]), float(p[2]), float(q[0]), float(q[1]), float(q[2]),
                                 float(q[3]), float(sc[0]), float(sc[1]), float(sc[2]),
                                 float(c[0]), float(c[1]), float(c[2]), float(c[3]))
    b += _LIFETIME_FRAME_LOCKED
    b += _PAD[-(len(b) - 4) % 4]
    points = np.asarray(m.points, dtype='<f8').reshape(-1, 3)
    b += _UINT32.pack(points.shape[0])
    if points.shape[0]:
        b += _PAD[-(len(b) - 4) % 8]
        b += points.tobytes()
    colors = np.asarray(m.colors, dtype='<f4').reshape(-1, 4)
    b += _UINT32.pack(colors.shape[0])
    b += colors.tobytes()
    b += _TEXTURE
    b += _cdr_string(m.text)
    b += _MESH[(len(b) - 4) % 4]


def marker_array_cdr_reference(markers: Iterable[scene_markers.Marker], t_ns: int,
                               frame_id: str = topics.INERTIAL_FRAME_ID) -> bytes:
    """``marker_array_cdr`` written field by field with the generic writer (the layout as the
    message definition reads; kept to check the packed version against)."""
    markers = list(markers)
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    w = _CdrWriter()
    w.pack('I', 4, len(markers))
    for m in markers:
        _encode_marker(w, m, sec, nanosec, frame_id)
    return bytes(w.buffer)


def marker_period_ticks(rate_hz: float, control_dt: float) -> int:
    """Control ticks between two marker publications (at least 1: never faster than the loop)."""
    return max(1, int(round(1.0 / (float(rate_hz) * float(control_dt)))))


class PlantMarkers:
    """The plant node's marker publisher (see the module docstring)."""

    def __init__(self, node: Node, plant: Any, values: dict[str, Any], control_dt: float, qos: Any,
                 applied: Callable[[], np.ndarray]) -> None:
        self.period = marker_period_ticks(values.get('marker_rate_hz', 20.0), control_dt)
        self.scene = scene_markers.PlantScene(plant, np.full(3, float(values.get('marker_torque_scale_nm', 50.0))),
                                              float(values.get('marker_deflection_scale', 10.0)))
        self.publisher = node.create_publisher(MarkerArray, values.get('markers_topic', MARKERS_TOPIC), qos)
        self.applied = applied
        self.references: dict[int, np.ndarray] = {}
        # [tick, stamp ns, torque held from that tick (None until known), geometry] of captured ticks
        self.pending: list[list] = []
        self.published = 0
        node.create_subscription(_reference_class(), values.get('reference_topic', topics.REFERENCE_TOPIC),
                                 self._on_reference, qos, raw=True)
        # one scene before tick 0 (it only reads the plant): the first call of the deformation kernel
        # loads its machine code from numba's cache, which must not stall a real-time tick
        marker_array_cdr(self.scene.markers(None, np.zeros(3)), 0)

    def _on_reference(self, data: bytes) -> None:
        try:
            ref = wire.decode_reference(data)
        except wire.WireFormatError:
            return
        self.references[int(ref.tick)] = ref.q_RN

    def _reference(self, k: int) -> np.ndarray | None:
        """q_RN of tick k, else of the latest earlier tick received (None before any)."""
        if k in self.references:
            return self.references[k]
        earlier = [j for j in self.references if j <= k]
        return self.references[max(earlier)] if earlier else None

    def tick(self, k: int, t_ns: int) -> None:
        """Called once per control tick k (after its loop inputs are out): ``send`` then ``capture``."""
        self.send(k)
        self.capture(k, t_ns)

    def capture(self, k: int, t_ns: int) -> None:
        """At tick k (the plant at t_k): keep tick k's geometry if it is a marker tick."""
        if k % self.period == 0:
            # torque and reference are added when they are known
            self.pending.append([k, t_ns, None, self._capture_geometry()])

    def send(self, k: int) -> None:
        """At tick k (or between ticks k and k + 1): send the captured markers that are complete."""
        for entry in self.pending:
            if entry[2] is None and entry[0] < k:
                # the first call after a marker tick: the torque held from that tick on
                entry[2] = np.array(self.applied(), dtype=float)
        while self.pending and self.pending[0][2] is not None and (
                self.pending[0][0] in self.references or k - self.pending[0][0] >= REFERENCE_WAIT_TICKS):
            self._send(self.pending.pop(0))

    def _capture_geometry(self) -> tuple:
        s = self.scene
        state = s.plant.hub_state()
        panels, scaled, half = {}, {}, 1.0
        if s.geometry is not None:
            panels, scaled = s.geometry.positions(s.deflection_scale)
            half = s.geometry.hub_half_size
        return state.t, s.hub_position(), state.q_BN.copy(), panels, scaled, s.plant.panel_tips(), half

    def _send(self, entry: list) -> None:
        k, t_ns, torque, (t, hub, q_BN, panels, scaled, tips, half) = entry
        markers = scene_markers.scene(t, hub, q_BN, self._reference(k), torque, self.scene.torque_limit,
                                      panels, scaled, tips, self.scene.deflection_scale, half)
        self.publisher.publish(marker_array_cdr(markers, t_ns))
        self.published += 1
        # keep tick k's reference and later ones (the fallback of a later tick takes the latest earlier)
        for j in [j for j in self.references if j < k]:
            del self.references[j]

    def finish(self, executor: Any = None, wait_s: float = 1.0) -> None:
        """Send the markers still held (the run's last tick has no next tick). With the node's
        ``executor``, first spin up to ``wait_s`` (wall) for their ticks' references, so the last
        arrays are the same in every run."""
        for entry in self.pending:
            if entry[2] is None:
                entry[2] = np.array(self.applied(), dtype=float)
        deadline = time.monotonic() + wait_s
        while (executor is not None and any(e[0] not in self.references for e in self.pending)
               and time.monotonic() < deadline):
            executor.spin_once(timeout_sec=0.01)
        for entry in self.pending:
            self._send(entry)
        self.pending = []


def _reference_class() -> type:
    from ffr_msgs.msg import Reference

    return Reference
