"""CDR bytes of the loop's messages, packed and unpacked with ``struct`` instead of message objects.

Every tick the plant, guidance and controller exchange a handful of small fixed-layout
messages. Building an rclpy message object costs 10 to 50 us in Python (one ``__init__`` per
nested field, a check per assignment), converting it for the middleware costs as much again;
packing the same bytes with one precompiled ``struct.Struct`` costs about 1 us. The nodes publish
these bytes (``Publisher.publish`` takes serialized bytes) and take them from raw subscriptions,
so what travels on the wire is exactly the standard CDR of the message types and any DDS peer
(``ros2 topic echo``, a flight computer, the recorder) reads it as usual.

Layout rules (OMG CDR, XCDR version 1, what Fast DDS writes for ROS 2 types): a 4-byte
encapsulation header (0x0001 little endian, 0x0000 big endian), then the fields in order, each
primitive aligned to its own size (at most 8) counted from the end of that header; a string is
a uint32 length that includes the terminating NUL, the bytes, and the NUL; fixed arrays have no
length, sequences a uint32 count. Padding is written as zeros. The decoders here accept plain CDR
in either byte order and hand anything else (XCDR2 from another middleware) to
``rclpy.serialization.deserialize_message``, so a peer's encoding never breaks the loop.
"""
from __future__ import annotations

import struct
from functools import lru_cache
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Iterable, Mapping

_CDR_LE = b'\x00\x01\x00\x00'
_PLAIN_CDR_IDS = {b'\x00\x00': '>', b'\x00\x01': '<'}
_ENCAPSULATION_BYTES = 4

# Imu.linear_acceleration_covariance[0] = -1: "not provided" (REP-145); see convert.imu_msg.
_NO_LINEAR_ACCELERATION = (0.0, 0.0, 0.0, -1.0) + (0.0,) * 8


class WireFormatError(ValueError):
    """Bytes that are not the CDR of the expected message type (too short, wrong lengths, empty)."""


class StampError(WireFormatError):
    """A header stamp that is not normalised (``nanosec`` >= 1e9): no instant, so no tick.

    ``sec = 0, nanosec = 1.01e9`` would otherwise read as 1.01 s and pass for the stamp of a tick.
    """


_NS_PER_S = 1_000_000_000


def _checked_stamp_ns(sec: int, nanosec: int) -> int:
    if nanosec >= _NS_PER_S:
        raise StampError(f'stamp nanosec = {nanosec} is not allowed; allowed: 0 <= nanosec < 1e9 (a normalised stamp)')
    return sec * _NS_PER_S + nanosec


class _Layout:
    """A ``struct`` format for one CDR body, built field by field with CDR alignment."""

    def __init__(self, order: str = '<') -> None:
        self.parts = [order, f'{_ENCAPSULATION_BYTES}s']
        self.offset = 0

    def align(self, size: int) -> _Layout:
        pad = -self.offset % size
        if pad:
            self.parts.append(f'{pad}x')
            self.offset += pad
        return self

    def fields(self, code: str, count: int = 1) -> _Layout:
        size = struct.calcsize(code)
        self.align(size)
        self.parts.append(f'{count}{code}')
        self.offset += size * count
        return self

    def string(self, text: str) -> _Layout:
        """A string field; its value is packed as two arguments: len(bytes) + 1, the bytes."""
        self.fields('I')
        length = len(text.encode()) + 1
        self.parts.append(f'{length}s')
        self.offset += length
        return self

    def header(self, frame_id: str) -> _Layout:
        """std_msgs/Header: builtin_interfaces/Time (int32 sec, uint32 nanosec) + frame_id."""
        return self.fields('i').fields('I').string(frame_id)

    def build(self) -> struct.Struct:
        return struct.Struct(''.join(self.parts))


def _string_args(text: str) -> tuple[int, bytes]:
    data = text.encode()
    return len(data) + 1, data


def _floats(values) -> list[float]:
    return np.asarray(values, dtype=float).tolist()


def _stamp_args(t_ns: int) -> tuple[int, int]:
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return sec, nanosec


# -- encoders -------------------------------------------------------------------------------------
@lru_cache(maxsize=None)
def _clock_struct() -> struct.Struct:
    return _Layout().fields('i').fields('I').build()


def clock(t_ns: int) -> bytes:
    """rosgraph_msgs/Clock at time t_ns."""
    return _clock_struct().pack(_CDR_LE, *_stamp_args(t_ns))


@lru_cache(maxsize=None)
def _header_doubles_struct(frame_id: str, doubles: int, tail: str = '') -> struct.Struct:
    layout = _Layout().header(frame_id).fields('d', doubles)
    for code in tail:
        layout.fields(code)
    return layout.build()


def plant_state(q_BN: np.ndarray, omega_BN_B: np.ndarray, omega_dot_BN_B: np.ndarray,
                theta_pseudo: np.ndarray, tick: int, t_ns: int, frame_id: str) -> bytes:
    """ffr_msgs/PlantState (same fields as convert.plant_state_msg)."""
    return _header_doubles_struct(frame_id, 13, 'Q').pack(
        _CDR_LE, *_stamp_args(t_ns), *_string_args(frame_id),
        *_floats(omega_BN_B), *_floats(omega_dot_BN_B), *_floats(theta_pseudo), *_floats(q_BN), int(tick))


def imu(q_BN: np.ndarray, omega_BN_B: np.ndarray, t_ns: int, frame_id: str,
        angle_variance: float = 0.0, rate_variance: float = 0.0) -> bytes:
    """sensor_msgs/Imu of the hub (same fields as convert.imu_msg)."""
    return _header_doubles_struct(frame_id, 37).pack(
        _CDR_LE, *_stamp_args(t_ns), *_string_args(frame_id),
        *_floats(q_BN), *_diagonal3(angle_variance), *_floats(omega_BN_B), *_diagonal3(rate_variance),
        *_NO_LINEAR_ACCELERATION)


def _diagonal3(variance: float) -> tuple[float, ...]:
    v = float(variance)
    return (v, 0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0, v)


def vector3_stamped(vector: np.ndarray, t_ns: int, frame_id: str) -> bytes:
    """geometry_msgs/Vector3Stamped (a torque, N m)."""
    x, y, z = (float(v) for v in vector)
    return _header_doubles_struct(frame_id, 3).pack(_CDR_LE, *_stamp_args(t_ns), *_string_args(frame_id), x, y, z)


def energy(values: Mapping[str, float], t_ns: int, frame_id: str) -> bytes:
    """ffr_msgs/Energy (J)."""
    return _header_doubles_struct(frame_id, 4).pack(
        _CDR_LE, *_stamp_args(t_ns), *_string_args(frame_id), float(values['kinetic']), float(values['elastic']),
        float(values['external_work']), float(values['total']))


@lru_cache(maxsize=64)
def _reference_struct(frame_id: str, phase: str) -> struct.Struct:
    return _Layout().header(frame_id).fields('d', 13).string(phase).fields('Q').build()


def reference(omega_RN_R: np.ndarray, theta_R: np.ndarray, q_RN: np.ndarray, omega_dot_RN_R: np.ndarray,
              phase: str, tick: int, t_ns: int, frame_id: str) -> bytes:
    """ffr_msgs/Reference (same fields as convert.reference_msg)."""
    phase = str(phase)
    return _reference_struct(frame_id, phase).pack(
        _CDR_LE, *_stamp_args(t_ns), *_string_args(frame_id), *_floats(omega_RN_R),
        *_floats(theta_R), *_floats(q_RN), *_floats(omega_dot_RN_R), *_string_args(phase), int(tick))


@lru_cache(maxsize=64)
def _status_struct(frame_id: str, mode: str) -> struct.Struct:
    return _Layout().header(frame_id).string(mode).fields('?', 3).fields('d', 9).fields('Q').build()


def controller_status(mode: str, saturated: Iterable[bool], rate_error: np.ndarray, angle_error: np.ndarray,
                      torque_unsaturated_B: np.ndarray, tick: int, t_ns: int, frame_id: str) -> bytes:
    """ffr_msgs/ControllerStatus (same fields as convert.status_msg)."""
    mode = str(mode)
    return _status_struct(frame_id, mode).pack(
        _CDR_LE, *_stamp_args(t_ns), *_string_args(frame_id), *_string_args(mode), *(bool(s) for s in saturated),
        *_floats(rate_error), *_floats(angle_error), *_floats(torque_unsaturated_B), int(tick))


@lru_cache(maxsize=16)
def _panels_struct(frame_id: str, names: tuple[str, ...]) -> struct.Struct:
    layout = _Layout().header(frame_id).fields('I')
    for name in names:
        layout.string(name).fields('d', 9)
    return layout.build()


def panel_states(deflections_B: Mapping[str, np.ndarray], positions_N: Mapping[str, np.ndarray],
                 velocities_N: Mapping[str, np.ndarray], t_ns: int, frame_id: str) -> bytes:
    """ffr_msgs/PanelStates (same fields as convert.panels_msg)."""
    names = tuple(str(name) for name in deflections_B)
    values: list = [_CDR_LE, *_stamp_args(t_ns), *_string_args(frame_id), len(names)]
    zero = (0.0, 0.0, 0.0)
    for name in names:
        position = positions_N.get(name)
        velocity = velocities_N.get(name)
        values += _string_args(name)
        values += zero if position is None else _floats(position)
        values += _floats(deflections_B[name])
        values += zero if velocity is None else _floats(velocity)
    return _panels_struct(frame_id, names).pack(*values)


# -- decoders -------------------------------------------------------------------------------------
class StampedVector(NamedTuple):
    """A decoded geometry_msgs/Vector3Stamped."""

    stamp_ns: int
    frame_id: str
    vector: np.ndarray


class DecodedPlantState(NamedTuple):
    """A decoded ffr_msgs/PlantState."""

    stamp_ns: int
    frame_id: str
    omega_BN_B: np.ndarray
    omega_dot_BN_B: np.ndarray
    theta_pseudo: np.ndarray
    q_BN: np.ndarray
    tick: int


class DecodedReference(NamedTuple):
    """A decoded ffr_msgs/Reference."""

    stamp_ns: int
    frame_id: str
    omega_RN_R: np.ndarray
    theta_R: np.ndarray
    q_RN: np.ndarray
    omega_dot_RN_R: np.ndarray
    phase: str
    tick: int


class _Reader:
    """Sequential CDR reader over one serialized message (plain CDR, either byte order)."""

    __slots__ = ('data', 'order', 'offset')

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.order = _PLAIN_CDR_IDS[bytes(data[:2])]
        self.offset = 0  # relative to the end of the encapsulation header

    def take(self, code: str, count: int = 1) -> tuple:
        size = struct.calcsize(code)
        self.offset += -self.offset % size
        fmt = f'{self.order}{count}{code}'
        try:
            values = struct.unpack_from(fmt, self.data, _ENCAPSULATION_BYTES + self.offset)
        except struct.error as error:
            raise WireFormatError(f'message ends before its fields ({len(self.data)} bytes)') from error
        self.offset += size * count
        return values

    def string(self) -> str:
        (length,) = self.take('I')
        start = _ENCAPSULATION_BYTES + self.offset
        if length < 1 or start + length > len(self.data):
            raise WireFormatError(f'string of length {length} does not fit a message of {len(self.data)} bytes')
        text = bytes(self.data[start:start + length - 1]).decode(errors='replace')
        self.offset += length
        return text

    def header(self) -> tuple[int, str]:
        sec, nanosec = self.take('i'), self.take('I')
        return _checked_stamp_ns(sec[0], nanosec[0]), self.string()


def _is_plain_cdr(data: bytes) -> bool:
    return len(data) >= _ENCAPSULATION_BYTES and bytes(data[:2]) in _PLAIN_CDR_IDS


_STAMP_STRUCTS = {cdr_id: struct.Struct(f'{order}iI') for cdr_id, order in _PLAIN_CDR_IDS.items()}


def decode_stamp_ns(data: bytes) -> int:
    """The header stamp (ns) of any stamped message's CDR bytes, without decoding the rest.

    For a reader that drops most of what it receives by stamp (the plant's torque reader under a
    flood): two integers instead of the whole message. Raises StampError for a stamp that is not
    normalised and WireFormatError for bytes too short to hold one; whatever passes still gets
    its full decode (`decode_vector3_stamped`) before use.
    """
    stamp = _STAMP_STRUCTS.get(bytes(data[:2])) if len(data) >= _ENCAPSULATION_BYTES else None
    if stamp is None:
        return decode_vector3_stamped(data).stamp_ns
    try:
        sec, nanosec = stamp.unpack_from(data, _ENCAPSULATION_BYTES)
    except struct.error as error:
        raise WireFormatError(f'message ends before its fields ({len(data)} bytes)') from error
    return _checked_stamp_ns(sec, nanosec)


def decode_vector3_stamped(data: bytes) -> StampedVector:
    """geometry_msgs/Vector3Stamped of its CDR bytes."""
    if not _is_plain_cdr(data):
        from geometry_msgs.msg import Vector3Stamped
        msg = _fallback(data, Vector3Stamped)
        return StampedVector(_stamp_ns(msg), msg.header.frame_id, _xyz(msg.vector))
    reader = _Reader(data)
    stamp_ns, frame_id = reader.header()
    return StampedVector(stamp_ns, frame_id, np.array(reader.take('d', 3), dtype=float))


def decode_plant_state(data: bytes) -> DecodedPlantState:
    """ffr_msgs/PlantState of its CDR bytes."""
    if not _is_plain_cdr(data):
        from ffr_msgs.msg import PlantState
        msg = _fallback(data, PlantState)
        return DecodedPlantState(_stamp_ns(msg), msg.header.frame_id, _xyz(msg.omega_bn_b), _xyz(msg.omega_dot_bn_b),
                                 _xyz(msg.theta_pseudo), _xyzw(msg.q_bn), int(msg.tick))
    reader = _Reader(data)
    stamp_ns, frame_id = reader.header()
    values = np.array(reader.take('d', 13), dtype=float)
    (tick,) = reader.take('Q')
    return DecodedPlantState(stamp_ns, frame_id, values[0:3], values[3:6], values[6:9], values[9:13], int(tick))


def decode_reference(data: bytes) -> DecodedReference:
    """ffr_msgs/Reference of its CDR bytes."""
    if not _is_plain_cdr(data):
        from ffr_msgs.msg import Reference
        msg = _fallback(data, Reference)
        return DecodedReference(_stamp_ns(msg), msg.header.frame_id, _xyz(msg.omega_rn_r), _xyz(msg.theta_pseudo_r),
                                _xyzw(msg.q_rn), _xyz(msg.omega_dot_rn_r), str(msg.phase), int(msg.tick))
    reader = _Reader(data)
    stamp_ns, frame_id = reader.header()
    values = np.array(reader.take('d', 13), dtype=float)
    phase = reader.string()
    (tick,) = reader.take('Q')
    return DecodedReference(stamp_ns, frame_id, values[0:3], values[3:6], values[6:10], values[10:13], phase,
                            int(tick))


def _stamp_ns(msg) -> int:
    return _checked_stamp_ns(int(msg.header.stamp.sec), int(msg.header.stamp.nanosec))


def _xyz(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z], dtype=float)


def _xyzw(q) -> np.ndarray:
    return np.array([q.x, q.y, q.z, q.w], dtype=float)


def _fallback(data: bytes, msg_type: type):
    from rclpy.serialization import deserialize_message
    if len(data) < _ENCAPSULATION_BYTES:
        raise WireFormatError(f'not a {msg_type.__name__} message: {len(data)} bytes, shorter than the CDR header')
    try:
        return deserialize_message(bytes(data), msg_type)
    except Exception as error:  # noqa: BLE001 - the middleware's own decoder failed: the bytes are bad
        raise WireFormatError(f'not a {msg_type.__name__} message: {error}') from error
