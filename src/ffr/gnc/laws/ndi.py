"""Nonlinear dynamic inversion of the rigid-body model, Eq. (28), with a PD outer loop."""

from __future__ import annotations

import numpy as np

from ffr.geometry.attitude import cross3
from ffr.gnc.guidance import Reference
from ffr.gnc.laws.pd import check_attitude_error, gain_vector, model_inertia_matrix, tracking_error
from ffr.plant.interface import HubState


class NDIController:
    """M_c = J v + omega x J omega (Eq. 28 for Euler's equations, Eq. 25), v from a PD loop.

    For Eq. (25) the inverse dynamics of Eq. (28) are M(x) = J^-1 and l(x) = -J^-1 omega x J omega,
    so M_c = J v + omega x J omega. The outer loop is a PD law on the pseudo-angle errors in
    acceleration units, with the reference acceleration as feed-forward:

        v = omega_dot_R - (K_p e + K_d e_dot)

    which, with an exact model, gives the linear error dynamics e'' + K_d e' + K_p e = 0 on
    every axis.

    Args:
        kp: outer-loop proportional gains, 1/s^2 (= omega_n^2).
        kd: outer-loop derivative gains, 1/s (= 2 zeta omega_n).
        model_inertia: the controller's model J, kg m^2.
        reference_feedforward: include omega_dot_R in v (default True).
        attitude_error: ``"pseudo_angles"`` or ``"quaternion"`` (``ffr.gnc.laws.pd.tracking_error``).
    """

    mode = "full_state"

    def __init__(
        self,
        kp: float | np.ndarray,
        kd: float | np.ndarray,
        model_inertia: np.ndarray,
        reference_feedforward: bool = True,
        attitude_error: str = "pseudo_angles",
    ) -> None:
        self.kp = gain_vector(kp, "kp")
        self.kd = gain_vector(kd, "kd")
        self.model_inertia = model_inertia_matrix(model_inertia)
        self.reference_feedforward = bool(reference_feedforward)
        self.attitude_error = check_attitude_error(attitude_error)

    def reset(self) -> None:
        """NDI has no memory."""

    def record_applied(self, torque_applied_B: np.ndarray) -> None:
        """NDI does not use the applied torque."""

    def virtual_control(self, state: HubState, ref: Reference) -> np.ndarray:
        """Commanded angular acceleration v, rad/s^2."""
        err = tracking_error(state, ref, self.attitude_error)
        v = -(self.kp * err.angle + self.kd * err.rate)
        if self.reference_feedforward:
            v = v + err.omega_dot_ref_B
        return v

    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray:
        """Commanded body torque, N m."""
        j = self.model_inertia
        omega = state.omega_BN_B
        return j @ self.virtual_control(state, ref) + cross3(omega, j @ omega)
