"""The bytes of one torque sample the plant refuses by themselves (without ROS processes).

- an empty or truncated payload is no Vector3Stamped (``WireFormatError``: the plant counts it
  as ``malformed`` and goes on with the next sample of the same writer);
- a stamp with nanosec >= 1e9 is no instant (``StampError``, counted as ``bad_stamp``), even
  when sec * 1e9 + nanosec would equal the stamp of the tick being waited for: read naively,
  sec = -1, nanosec = 1e9 is t = 0, tick 0's stamp;
- the largest normalised nanosec (999 999 999) is read as it is.
"""
from __future__ import annotations

import struct
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from external_rate_damper import stamped_bytes  # noqa: E402

from ffr_ros import wire  # noqa: E402


@pytest.mark.parametrize('data', [b'', b'\x00', b'\x00\x01\x00\x00', b'\x00\x01\x00\x00\x01\x00'])
def test_empty_or_truncated_payload_is_malformed(data):
    with pytest.raises(wire.WireFormatError):
        wire.decode_vector3_stamped(data)


@pytest.mark.parametrize('sec, nanosec', [(-1, 1_000_000_000), (0, 1_010_000_000), (3, 4_294_967_295)])
def test_non_normalised_stamp_is_refused(sec, nanosec):
    with pytest.raises(wire.StampError):
        wire.decode_vector3_stamped(stamped_bytes(sec, nanosec, 'base_link', 7.0, 7.0, 7.0))


def test_normalised_stamp_and_vector_read_back():
    decoded = wire.decode_vector3_stamped(stamped_bytes(2, 999_999_999, 'base_link', 1.0, -2.0, 3.0))
    assert decoded.stamp_ns == 2_999_999_999
    assert decoded.frame_id == 'base_link'
    assert decoded.vector.tolist() == [1.0, -2.0, 3.0]
    # the helper's bytes are the plant's own encoding of the same message
    assert stamped_bytes(2, 999_999_999, 'base_link', 1.0, -2.0, 3.0) == wire.vector3_stamped(
        [1.0, -2.0, 3.0], 2_999_999_999, 'base_link')
    assert struct.unpack_from('<I', stamped_bytes(0, 5, 'b', 0, 0, 0), 8)[0] == 5
