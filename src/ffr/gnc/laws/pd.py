"""PD attitude law, Eq. (27), on the pseudo Euler angles or on the true attitude (error quaternion),
with an optional reference feed-forward."""

from __future__ import annotations

import numpy as np

from dataclasses import dataclass

from ffr.geometry.attitude import cross3, quat_conjugate, quat_multiply, rotation_matrix
from ffr.gnc.guidance import Reference
from ffr.plant.interface import HubState
from ffr.errors import ControlLawError



def gain_vector(value: float | np.ndarray, name: str, allow_zero: bool = False) -> np.ndarray:
    """Per-axis gain (3,) from a scalar or a 3-sequence.

    Raises:
        ControlLawError: naming ``name`` if the value is not finite, not of length 1 or 3, or not
            positive (non-negative with ``allow_zero``).
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ControlLawError(f"{name} must be a finite scalar or 3-vector; got {value!r}")
    if np.any(arr < 0.0) or (not allow_zero and np.any(arr == 0.0)):
        allowed = "non-negative" if allow_zero else "positive"
        raise ControlLawError(f"{name} must be {allowed} on every axis; got {value!r}")
    return arr


def model_inertia_matrix(value: np.ndarray, name: str = "model_inertia") -> np.ndarray:
    """(3, 3) symmetric positive-definite model inertia from (3,) principal moments or (3, 3).

    Raises:
        ControlLawError: naming ``name`` if the value is not a valid inertia.
    """
    arr = np.asarray(value, dtype=float)
    if arr.shape == (3,):
        arr = np.diag(arr)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise ControlLawError(f"{name} must be 3 principal moments or a 3x3 matrix in kg m^2; got {value!r}")
    if np.max(np.abs(arr - arr.T)) > 1e-9 * np.max(np.abs(arr)) or np.min(np.linalg.eigvalsh(arr)) <= 0.0:
        raise ControlLawError(f"{name} must be symmetric positive definite; got {value!r}")
    return arr


#: The attitude error a full-state law acts on: the paper's pseudo Euler angles (Eq. 24), or the
#: true attitude through the error quaternion q_BR = q_RN^-1 q_BN (``tracking_error``).
ATTITUDE_ERRORS = ("quaternion", "pseudo_angles")


@dataclass(frozen=True)
class TrackingError:
    """What a law needs of the reference, in body axes, for one error form (``tracking_error``).

    Attributes:
        angle: e, rad (B components).
        rate: e_dot = omega_BN_B - omega_ref_B, rad/s.
        omega_ref_B: the reference rate the body must turn at, rad/s (B components).
        omega_dot_ref_B: the body acceleration that keeps ``rate`` at zero, rad/s^2 (B components).
    """

    angle: np.ndarray
    rate: np.ndarray
    omega_ref_B: np.ndarray
    omega_dot_ref_B: np.ndarray


def check_attitude_error(form: str) -> str:
    """`form` if it is one of ``ATTITUDE_ERRORS``; else ControlLawError naming it."""
    if form not in ATTITUDE_ERRORS:
        raise ControlLawError(f"attitude_error must be one of {', '.join(ATTITUDE_ERRORS)}; got {form!r}")
    return form


def reference_in_body(state: HubState, ref: Reference) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q_BR, C_BR omega_RN_R, C_BR omega_dot_RN_R): the error quaternion q_RN^-1 q_BN (scalar last,
    w >= 0: the short way round) and the reference rate and acceleration in body axes."""
    q_BR = quat_multiply(quat_conjugate(ref.q_RN), state.q_BN)
    if q_BR[3] < 0.0:
        q_BR = -q_BR
    c_BR = rotation_matrix(q_BR).T  # rotation_matrix(q_BR) maps B components to R components
    return q_BR, c_BR @ ref.omega_RN_R, c_BR @ ref.omega_dot_RN_R


def rate_error(state: HubState, ref: Reference, form: str = "pseudo_angles") -> np.ndarray:
    """omega - omega_R (rad/s): per component (``pseudo_angles``, the paper's) or with the reference
    rate in body axes, omega_BN_B - C_BR omega_RN_R (``quaternion``: the rate of B relative to R)."""
    if check_attitude_error(form) == "pseudo_angles":
        return state.omega_BN_B - ref.omega_RN_R
    return state.omega_BN_B - reference_in_body(state, ref)[1]


def tracking_error(state: HubState, ref: Reference, form: str = "pseudo_angles") -> TrackingError:
    """The errors a full-state law acts on.

    * ``pseudo_angles`` (Eqs. 24, 27): e = theta - theta_R, e_dot = omega - omega_R, reference rate
      and acceleration as published (their R components used as body components, as the paper does).
    * ``quaternion``: q_BR = q_RN^-1 q_BN with w >= 0 (the shortest rotation: q and -q give the same
      error), e = 2 vec(q_BR) (the rotation vector to second order; sin-like beyond, at most 2 rad
      at 180 deg, so the command stays bounded), omega_ref_B = C_BR omega_RN_R, e_dot = omega -
      omega_ref_B, and omega_dot_ref_B = C_BR omega_dot_RN_R - e_dot x omega_ref_B (the body-axis
      derivative of omega_ref_B, since dC_BR/dt = -[e_dot x] C_BR). Its kinematics are
      d(e)/dt = (w I + [vec x]) e_dot, which is e_dot near zero: the laws use N = I (Eq. 32).

    Raises:
        ControlLawError: if the reference carries no angle (NaN), since a full-state law needs one.
    """
    if not ref.has_attitude:
        raise ControlLawError(
            f"a full-state law needs an angle reference; reference phase {ref.phase!r} has "
            f"theta_R={ref.theta_R!r} (use rate control for a rate-only reference)"
        )
    if check_attitude_error(form) == "pseudo_angles":
        return TrackingError(state.theta_pseudo - ref.theta_R, state.omega_BN_B - ref.omega_RN_R,
                             np.asarray(ref.omega_RN_R, dtype=float), np.asarray(ref.omega_dot_RN_R, dtype=float))
    q_BR, omega_ref_B, omega_dot_R_B = reference_in_body(state, ref)
    e_dot = state.omega_BN_B - omega_ref_B
    return TrackingError(2.0 * q_BR[:3], e_dot, omega_ref_B, omega_dot_R_B - cross3(e_dot, omega_ref_B))


def status_errors(state: HubState, ref: Reference, form: str = "pseudo_angles") -> tuple[np.ndarray, np.ndarray]:
    """(rate error, attitude error) as a law of error form `form` acts on them (``tracking_error``).

    What controller/status reports: with ``quaternion`` the attitude error is 2 vec(q_R^-1 q) in B
    (the rotation angle of B from R to second order) and the rate error omega - C_BR omega_R; with
    ``pseudo_angles`` the paper's differences. The attitude error is NaN for a reference without an
    angle (rate-only guidance), which no full-state law may track.
    """
    if not ref.has_attitude:
        return rate_error(state, ref, form), np.full(3, np.nan)
    err = tracking_error(state, ref, form)
    return err.rate, err.angle


class PDController:
    """M_c = -(K_p e + K_d e_dot) (Eq. 27), plus an optional feed-forward.

    Args:
        kp: proportional gains per axis, N m/rad.
        kd: derivative gains per axis, N m s/rad.
        feedforward: ``"none"`` (Eq. 27 exactly) or ``"reference"``: add the torque a rigid body
            with ``model_inertia`` needs to follow the reference, J omega_dot_R + omega_R x J omega_R
            (in body axes, ``TrackingError``). Eq. (27) alone leaves a periodic tracking error against
            a tumbling reference of about (required torque) / K_p; the feed-forward removes it
            without raising the bandwidth.
        model_inertia: inertia for the feed-forward, kg m^2 (required with ``"reference"``).
        attitude_error: ``"pseudo_angles"`` (the paper's e = theta - theta_R) or ``"quaternion"``
            (the true attitude, e = 2 vec(q_R^-1 q) the short way; ``tracking_error``).
    """

    mode = "full_state"

    def __init__(
        self,
        kp: float | np.ndarray,
        kd: float | np.ndarray,
        feedforward: str = "none",
        model_inertia: np.ndarray | None = None,
        attitude_error: str = "pseudo_angles",
    ) -> None:
        self.kp = gain_vector(kp, "kp")
        self.kd = gain_vector(kd, "kd")
        if feedforward not in ("none", "reference"):
            raise ControlLawError(f"feedforward must be 'none' or 'reference'; got {feedforward!r}")
        if feedforward == "reference" and model_inertia is None:
            raise ControlLawError("model_inertia must be given with feedforward='reference'; got None")
        self.feedforward = feedforward
        self.model_inertia = None if model_inertia is None else model_inertia_matrix(model_inertia)
        self.attitude_error = check_attitude_error(attitude_error)

    def reset(self) -> None:
        """PD has no memory."""

    def record_applied(self, torque_applied_B: np.ndarray) -> None:
        """PD does not use the applied torque."""

    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray:
        """Commanded body torque, N m."""
        err = tracking_error(state, ref, self.attitude_error)
        torque = -(self.kp * err.angle + self.kd * err.rate)
        if self.feedforward == "reference":
            j = self.model_inertia
            torque = torque + j @ err.omega_dot_ref_B + cross3(err.omega_ref_B, j @ err.omega_ref_B)
        return torque
