"""Quaternion and rotation utilities (scalar-last quaternions, as in ROS geometry_msgs).

Conventions used everywhere in ``ffr``:

* A quaternion is an array ``(x, y, z, w)`` with the scalar part last.
* ``q_BN`` is the attitude of body frame B relative to inertial frame N and maps body
  components to inertial components: ``v_N = rotation_matrix(q_BN) @ v_B``. This is the
  convention of a ROS ``sensor_msgs/Imu`` orientation (body pose expressed in the world frame).
* Products are Hamilton products, so ``q_CN = quat_multiply(q_BN, q_CB)`` composes the
  rotation C->B with B->N.
* Kinematics with the body rate ``omega_BN_B`` (rad/s, body components):
  ``q_dot = 0.5 * q ⊗ (omega_BN_B, 0)``.
"""

from __future__ import annotations

import numpy as np
from ffr.errors import QuaternionError



def _as_quat(q: np.ndarray, name: str = "q") -> np.ndarray:
    arr = np.asarray(q, dtype=float)
    if arr.shape != (4,):
        raise QuaternionError(f"{name} must have shape (4,) (x, y, z, w); got shape {arr.shape}")
    return arr


def identity_quaternion() -> np.ndarray:
    """The identity rotation ``(0, 0, 0, 1)``."""
    return np.array([0.0, 0.0, 0.0, 1.0])


def quat_normalise(q: np.ndarray) -> np.ndarray:
    """Unit quaternion along ``q``.

    Raises:
        QuaternionError: if the norm of ``q`` is below 1e-12.
    """
    arr = _as_quat(q)
    norm = float(np.linalg.norm(arr))
    if norm < 1e-12:
        raise QuaternionError(f"q must have a non-zero norm to be normalised; got norm {norm:g}")
    return arr / norm


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate ``(-x, -y, -z, w)``: the inverse rotation of a unit quaternion."""
    arr = _as_quat(q)
    return np.array([-arr[0], -arr[1], -arr[2], arr[3]])


def quat_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p ⊗ q`` of two scalar-last quaternions."""
    px, py, pz, pw = _as_quat(p, "p")
    qx, qy, qz, qw = _as_quat(q, "q")
    return np.array(
        [
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
            pw * qw - px * qx - py * qy - pz * qz,
        ]
    )


def rotation_matrix(q_BN: np.ndarray) -> np.ndarray:
    """Rotation matrix C_NB of a unit quaternion: ``v_N = C_NB @ v_B``.

    The quaternion is normalised first, so a slightly drifted quaternion still yields an
    orthonormal matrix.
    """
    x, y, z, w = quat_normalise(q_BN)
    return np.array(
        [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
            [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
            [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
        ]
    )


def quat_from_rotation_matrix(c_NB: np.ndarray) -> np.ndarray:
    """Unit quaternion (scalar-last, w >= 0) of a rotation matrix ``C_NB``.

    Uses Shepperd's method: the largest of the four squared components is taken from the
    trace combination that is best conditioned, so the result is accurate for every rotation.
    """
    c = np.asarray(c_NB, dtype=float)
    if c.shape != (3, 3):
        raise QuaternionError(f"c_NB must have shape (3, 3); got shape {c.shape}")
    trace = c[0, 0] + c[1, 1] + c[2, 2]
    candidates = np.array([c[0, 0], c[1, 1], c[2, 2], trace])
    k = int(np.argmax(candidates))
    if k == 3:
        w = 0.5 * np.sqrt(1.0 + trace)
        s = 0.25 / w
        q = np.array([(c[2, 1] - c[1, 2]) * s, (c[0, 2] - c[2, 0]) * s, (c[1, 0] - c[0, 1]) * s, w])
    elif k == 0:
        x = 0.5 * np.sqrt(1.0 + 2.0 * c[0, 0] - trace)
        s = 0.25 / x
        q = np.array([x, (c[0, 1] + c[1, 0]) * s, (c[0, 2] + c[2, 0]) * s, (c[2, 1] - c[1, 2]) * s])
    elif k == 1:
        y = 0.5 * np.sqrt(1.0 + 2.0 * c[1, 1] - trace)
        s = 0.25 / y
        q = np.array([(c[0, 1] + c[1, 0]) * s, y, (c[1, 2] + c[2, 1]) * s, (c[0, 2] - c[2, 0]) * s])
    else:
        z = 0.5 * np.sqrt(1.0 + 2.0 * c[2, 2] - trace)
        s = 0.25 / z
        q = np.array([(c[0, 2] + c[2, 0]) * s, (c[1, 2] + c[2, 1]) * s, z, (c[1, 0] - c[0, 1]) * s])
    q = q / np.linalg.norm(q)
    return q if q[3] >= 0.0 else -q


def quat_from_rotation_vector(phi: np.ndarray) -> np.ndarray:
    """Unit quaternion of the rotation by angle ``|phi|`` (rad) about axis ``phi/|phi|``."""
    phi = np.asarray(phi, dtype=float)
    angle = float(np.linalg.norm(phi))
    half = 0.5 * angle
    # sin(a/2)/a tends to 1/2 - a^2/48 as a -> 0; the series avoids 0/0 at rest.
    scale = np.sin(half) / angle if angle > 1e-8 else 0.5 - angle * angle / 48.0
    return np.array([phi[0] * scale, phi[1] * scale, phi[2] * scale, np.cos(half)])


def rotation_vector(q: np.ndarray) -> np.ndarray:
    """Rotation vector (axis times angle in [0, pi], rad) of a unit quaternion.

    The quaternion's sign is chosen so that the angle is the short way round.
    """
    x, y, z, w = quat_normalise(q)
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    vec_norm = float(np.sqrt(x * x + y * y + z * z))
    angle = 2.0 * np.arctan2(vec_norm, w)
    scale = angle / vec_norm if vec_norm > 1e-12 else 2.0 / w
    return np.array([x * scale, y * scale, z * scale])


def attitude_error_vector(q_BN: np.ndarray, q_RN: np.ndarray) -> np.ndarray:
    """Small-angle attitude error of body B relative to reference R (rad, B components).

    Computes ``q_BR = conj(q_RN) ⊗ q_BN`` (the rotation from B to R) and returns twice its
    vector part with the sign fixed so that w >= 0. For small errors this is the rotation
    vector that takes R onto B; it equals ``rotation_vector(q_BR)`` to second order.
    """
    q_BR = quat_multiply(quat_conjugate(q_RN), q_BN)
    sign = 1.0 if q_BR[3] >= 0.0 else -1.0
    return 2.0 * sign * q_BR[:3]


def quat_derivative(q_BN: np.ndarray, omega_BN_B: np.ndarray) -> np.ndarray:
    """Quaternion rate ``0.5 * q_BN ⊗ (omega_BN_B, 0)`` for body rates in body components."""
    wx, wy, wz = np.asarray(omega_BN_B, dtype=float)
    x, y, z, w = _as_quat(q_BN, "q_BN")
    return 0.5 * np.array(
        [
            w * wx + y * wz - z * wy,
            w * wy - x * wz + z * wx,
            w * wz + x * wy - y * wx,
            -x * wx - y * wy - z * wz,
        ]
    )


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (``numpy.cross`` costs tens of microseconds per call)."""
    a1, a2, a3 = float(a[0]), float(a[1]), float(a[2])
    b1, b2, b3 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1])


def skew(v: np.ndarray) -> np.ndarray:
    """Skew-symmetric cross-product matrix of a 3-vector, Eq. (26): ``skew(a) @ b = a x b``."""
    a1, a2, a3 = np.asarray(v, dtype=float)
    return np.array([[0.0, -a3, a2], [a3, 0.0, -a1], [-a2, a1, 0.0]])
