"""What the plant does with a torque command it receives: check it, clip it, or refuse it."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Reasons a command is not applied. A command for the tick being waited for with a bad value is
# a fault of that tick; a command stamped for another tick is set aside (counted) and the wait
# goes on.
NON_FINITE = 'non_finite'
WRONG_FRAME = 'wrong_frame'
STALE = 'stale'
FUTURE = 'future'
# Bytes on the torque topic that do not decode as a Vector3Stamped, empty ones included (set
# aside like STALE).
MALFORMED = 'malformed'
# A header stamp with nanosec >= 1e9: no instant at all (set aside like STALE; it must not alias
# to the stamp of a tick).
BAD_STAMP = 'bad_stamp'
# Samples left unread because more arrived than the plant keeps between two looks at its queue
# (a flood on controller/torque): counted, never judged.
OVERFLOW = 'overflow'


@dataclass(frozen=True)
class TorqueVerdict:
    """The plant's decision on one torque command.

    Attributes:
        accepted: True when the command may be applied.
        reason: empty when accepted, else one of NON_FINITE, WRONG_FRAME, STALE, FUTURE, MALFORMED,
            BAD_STAMP.
        torque_B: the command clipped to the plant's safety limit (N m), when accepted.
        clipped: per axis, True where the safety limit clipped the command.
    """

    accepted: bool
    reason: str
    torque_B: np.ndarray
    clipped: np.ndarray


def check_torque(torque_B: np.ndarray, frame_id: str, stamp_ns: int, body_frame_id: str,
                 earliest_ns: int, latest_ns: int, safety_limit_nm: float) -> TorqueVerdict:
    """Check a torque command against the plant's rules and clip it to the safety limit.

    The command must be in the body frame ``body_frame_id``, finite on every axis, and stamped
    within [earliest_ns, latest_ns] (in lock-step both are the time of the tick being waited
    for; in real time, the oldest acceptable age and the present). An accepted command is
    clipped per axis to +/- ``safety_limit_nm``, the plant's own protection, independent of
    the controller's actuator model.
    """
    torque = np.asarray(torque_B, dtype=float)
    none = np.zeros(3, dtype=bool)
    if stamp_ns < earliest_ns:
        return TorqueVerdict(False, STALE, np.zeros(3), none)
    if stamp_ns > latest_ns:
        return TorqueVerdict(False, FUTURE, np.zeros(3), none)
    if frame_id != body_frame_id:
        return TorqueVerdict(False, WRONG_FRAME, np.zeros(3), none)
    if torque.shape != (3,) or not np.all(np.isfinite(torque)):
        return TorqueVerdict(False, NON_FINITE, np.zeros(3), none)
    clipped = np.abs(torque) > safety_limit_nm
    return TorqueVerdict(True, '', np.clip(torque, -safety_limit_nm, safety_limit_nm), clipped)
