"""PD attitude law on pseudo Euler angles, Eq. (27), with an optional reference feed-forward."""

from __future__ import annotations

import numpy as np

from ffr.geometry.attitude import cross3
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


def tracking_errors(state: HubState, ref: Reference) -> tuple[np.ndarray, np.ndarray]:
    """(e, e_dot) = (theta - theta_R, omega - omega_R) on pseudo Euler angles (Eqs. 24, 27).

    Raises:
        ControlLawError: if the reference carries no angle (NaN), since a full-state law needs one.
    """
    if not ref.has_attitude:
        raise ControlLawError(
            f"a full-state law needs an angle reference; reference phase {ref.phase!r} has "
            f"theta_R={ref.theta_R!r} (use rate control for a rate-only reference)"
        )
    return state.theta_pseudo - ref.theta_R, state.omega_BN_B - ref.omega_RN_R


class PDController:
    """M_c = -(K_p e + K_d e_dot) (Eq. 27), plus an optional feed-forward.

    Args:
        kp: proportional gains per axis, N m/rad.
        kd: derivative gains per axis, N m s/rad.
        feedforward: ``"none"`` (Eq. 27 exactly) or ``"reference"``: add the torque a rigid body
            with ``model_inertia`` needs to follow the reference, J omega_dot_R + omega_R x J omega_R.
            Eq. (27) alone leaves a periodic tracking error against a tumbling reference of about
            (required torque) / K_p; the feed-forward removes it without raising the bandwidth.
        model_inertia: inertia for the feed-forward, kg m^2 (required with ``"reference"``).
    """

    mode = "full_state"

    def __init__(
        self,
        kp: float | np.ndarray,
        kd: float | np.ndarray,
        feedforward: str = "none",
        model_inertia: np.ndarray | None = None,
    ) -> None:
        self.kp = gain_vector(kp, "kp")
        self.kd = gain_vector(kd, "kd")
        if feedforward not in ("none", "reference"):
            raise ControlLawError(f"feedforward must be 'none' or 'reference'; got {feedforward!r}")
        if feedforward == "reference" and model_inertia is None:
            raise ControlLawError("model_inertia must be given with feedforward='reference'; got None")
        self.feedforward = feedforward
        self.model_inertia = None if model_inertia is None else model_inertia_matrix(model_inertia)

    def reset(self) -> None:
        """PD has no memory."""

    def record_applied(self, torque_applied_B: np.ndarray) -> None:
        """PD does not use the applied torque."""

    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray:
        """Commanded body torque, N m."""
        e, e_dot = tracking_errors(state, ref)
        torque = -(self.kp * e + self.kd * e_dot)
        if self.feedforward == "reference":
            j = self.model_inertia
            torque = torque + j @ ref.omega_dot_RN_R + cross3(ref.omega_RN_R, j @ ref.omega_RN_R)
        return torque
