"""Rigid-body plant: Euler's equations (Eqs. 25-26) and quaternion kinematics, fixed-step RK4."""

from __future__ import annotations

import numba
import numpy as np

from ffr.geometry.attitude import cross3, identity_quaternion, quat_normalise, rotation_matrix
from ffr.plant.interface import HubState
from ffr.errors import RigidPlantError



@numba.njit(cache=True)
def _rates(q, w, inertia, inertia_inv, torque):
    """Right-hand side: quaternion rate, Euler's equations, and the torque power M . omega."""
    jw0 = inertia[0, 0] * w[0] + inertia[0, 1] * w[1] + inertia[0, 2] * w[2]
    jw1 = inertia[1, 0] * w[0] + inertia[1, 1] * w[1] + inertia[1, 2] * w[2]
    jw2 = inertia[2, 0] * w[0] + inertia[2, 1] * w[1] + inertia[2, 2] * w[2]
    # J omega_dot = M - omega x J omega  (Eq. 25, the cross product is Eq. 26's Omega J omega)
    r0 = torque[0] - (w[1] * jw2 - w[2] * jw1)
    r1 = torque[1] - (w[2] * jw0 - w[0] * jw2)
    r2 = torque[2] - (w[0] * jw1 - w[1] * jw0)
    wd = np.empty(3)
    wd[0] = inertia_inv[0, 0] * r0 + inertia_inv[0, 1] * r1 + inertia_inv[0, 2] * r2
    wd[1] = inertia_inv[1, 0] * r0 + inertia_inv[1, 1] * r1 + inertia_inv[1, 2] * r2
    wd[2] = inertia_inv[2, 0] * r0 + inertia_inv[2, 1] * r1 + inertia_inv[2, 2] * r2
    x, y, z, s = q[0], q[1], q[2], q[3]
    qd = np.empty(4)
    qd[0] = 0.5 * (s * w[0] + y * w[2] - z * w[1])
    qd[1] = 0.5 * (s * w[1] - x * w[2] + z * w[0])
    qd[2] = 0.5 * (s * w[2] + x * w[1] - y * w[0])
    qd[3] = -0.5 * (x * w[0] + y * w[1] + z * w[2])
    power = torque[0] * w[0] + torque[1] * w[1] + torque[2] * w[2]
    return qd, wd, power


@numba.njit(cache=True)
def _advance_held_torque(q, w, theta, work, inertia, inertia_inv, torque, h, n_steps):
    """``n_steps`` RK4 steps of size ``h`` under a constant torque.

    The quaternion, rates and external work are RK4 states; the pseudo angles follow the
    trapezoidal rule on the step-end rates (the plant contract shared with the flexible plant).
    The quaternion is renormalised after every step.
    """
    q = q.copy()
    w = w.copy()
    theta = theta.copy()
    for _ in range(n_steps):
        qd1, wd1, p1 = _rates(q, w, inertia, inertia_inv, torque)
        qd2, wd2, p2 = _rates(q + 0.5 * h * qd1, w + 0.5 * h * wd1, inertia, inertia_inv, torque)
        qd3, wd3, p3 = _rates(q + 0.5 * h * qd2, w + 0.5 * h * wd2, inertia, inertia_inv, torque)
        qd4, wd4, p4 = _rates(q + h * qd3, w + h * wd3, inertia, inertia_inv, torque)
        w_new = w + (h / 6.0) * (wd1 + 2.0 * wd2 + 2.0 * wd3 + wd4)
        q = q + (h / 6.0) * (qd1 + 2.0 * qd2 + 2.0 * qd3 + qd4)
        q = q / np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        work += (h / 6.0) * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
        theta = theta + 0.5 * h * (w + w_new)
        w = w_new
    _, wd_end, _ = _rates(q, w, inertia, inertia_inv, torque)
    return q, w, theta, work, wd_end


class RigidPlant:
    """A single rigid body under a body-frame torque (implements ``ffr.plant.interface.Plant``).

    Integrates J omega_dot + omega x J omega = M (Eqs. 25-26) and q_dot = 0.5 q ⊗ (omega, 0)
    with fixed-step classical RK4; theta_pseudo (Eq. 24) by the trapezoidal rule.

    Args:
        inertia: (3,) principal moments or (3, 3) symmetric positive-definite inertia, kg m^2.
        step: internal fixed step, s.
        omega0_BN_B: initial body rates, rad/s.
        q0_BN: initial attitude (scalar-last, body->inertial).
        theta0: initial pseudo Euler angles, rad.
        t0: initial time, s.
    """

    def __init__(
        self,
        inertia: np.ndarray,
        step: float = 1e-3,
        omega0_BN_B: np.ndarray | None = None,
        q0_BN: np.ndarray | None = None,
        theta0: np.ndarray | None = None,
        t0: float = 0.0,
    ) -> None:
        self.inertia = inertia_matrix(inertia, "inertia")
        self.inertia_inv = np.linalg.inv(self.inertia)
        if not (np.isfinite(step) and step > 0.0):
            raise RigidPlantError(f"step must be a finite positive time in s; got {step!r}")
        self.step = float(step)
        self._omega = _vector3(omega0_BN_B, "omega0_BN_B")
        self._q = quat_normalise(identity_quaternion() if q0_BN is None else q0_BN)
        self._theta = _vector3(theta0, "theta0")
        self._t0 = float(t0)
        self._n_steps_done = 0
        self._work = 0.0
        self._torque = np.zeros(3)
        self._omega_dot = self.inertia_inv @ (-cross3(self._omega, self.inertia @ self._omega))
        self._kinetic0 = self._kinetic()

    @property
    def t(self) -> float:
        """Current time, s (counted in whole steps so it never drifts)."""
        return self._t0 + self._n_steps_done * self.step

    def hub_state(self) -> HubState:
        """The body state now; omega_dot is evaluated under the torque of the last step."""
        return HubState(
            t=self.t,
            q_BN=self._q.copy(),
            omega_BN_B=self._omega.copy(),
            omega_dot_BN_B=self._omega_dot.copy(),
            theta_pseudo=self._theta.copy(),
        )

    def advance(self, torque_B: np.ndarray, duration: float) -> None:
        """Hold torque_B (N m, body frame) constant for ``duration`` s in whole internal steps.

        Raises:
            RigidPlantError: if ``duration`` is not a positive whole multiple of ``step``
                (to 1e-9 relative) or ``torque_B`` is not a finite 3-vector.
        """
        torque = np.asarray(torque_B, dtype=float)
        if torque.shape != (3,) or not np.all(np.isfinite(torque)):
            raise RigidPlantError(f"torque_B must be a finite (3,) vector in N m; got {torque_B!r}")
        ratio = duration / self.step
        n_steps = int(round(ratio))
        if n_steps < 1 or abs(ratio - n_steps) > 1e-9 * max(1.0, ratio):
            raise RigidPlantError(
                f"duration must be a positive whole multiple of the plant step {self.step:g} s; "
                f"got {duration!r} s"
            )
        self._q, self._omega, self._theta, self._work, self._omega_dot = _advance_held_torque(
            self._q, self._omega, self._theta, self._work, self.inertia, self.inertia_inv,
            torque, self.step, n_steps,
        )
        self._torque = torque.copy()
        self._n_steps_done += n_steps

    def _kinetic(self) -> float:
        return 0.5 * float(self._omega @ self.inertia @ self._omega)

    def energy(self) -> dict[str, float]:
        """Energies (J): total = kinetic + elastic - external_work stays at its initial value."""
        kinetic = self._kinetic()
        return {
            "kinetic": kinetic,
            "elastic": 0.0,
            "external_work": self._work,
            "total": kinetic - self._work,
        }

    def angular_momentum_N(self) -> np.ndarray:
        """Angular momentum about the centre of mass in inertial components, N m s."""
        return rotation_matrix(self._q) @ (self.inertia @ self._omega)

    def panel_tips(self) -> dict[str, np.ndarray]:
        """A rigid body has no panels."""
        return {}


def inertia_matrix(value: np.ndarray, name: str) -> np.ndarray:
    """A (3, 3) symmetric positive-definite inertia from principal moments (3,) or a (3, 3) array.

    Raises:
        RigidPlantError: naming ``name`` if the value has another shape, is not symmetric to
            1e-9 relative, or is not positive definite.
    """
    arr = np.asarray(value, dtype=float)
    if arr.shape == (3,):
        arr = np.diag(arr)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise RigidPlantError(
            f"{name} must be 3 principal moments or a 3x3 matrix in kg m^2; got {value!r}"
        )
    scale = float(np.max(np.abs(arr)))
    if scale == 0.0 or np.max(np.abs(arr - arr.T)) > 1e-9 * scale:
        raise RigidPlantError(f"{name} must be a non-zero symmetric matrix; got {value!r}")
    if np.min(np.linalg.eigvalsh(arr)) <= 0.0:
        raise RigidPlantError(f"{name} must be positive definite; got {value!r}")
    return arr


def _vector3(value: np.ndarray | None, name: str) -> np.ndarray:
    if value is None:
        return np.zeros(3)
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise RigidPlantError(f"{name} must be a finite (3,) vector; got {value!r}")
    return arr.copy()
