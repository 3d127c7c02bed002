"""Incremental nonlinear dynamic inversion with two time-scale-separated loops, Eqs. (29)-(36)."""

from __future__ import annotations

import numpy as np

from ffr.gnc.guidance import Reference
from ffr.gnc.laws.pd import ControlLawError, check_attitude_error, gain_vector, model_inertia_matrix, tracking_error
from ffr.plant.interface import HubState


class INDIController:
    """Incremental law M_c = M_c0 + J (v - omega_dot_0) (Eqs. 31, 36).

    Outer (attitude) loop, N = I for pseudo Euler angles (Eqs. 24, 32-34):

        v2 = -K_p e,    u2 = N^-1 v2 + omega_R

    Inner (rate) loop (Eq. 35, with the reference acceleration as feed-forward):

        v = -K_d (omega - u2) + omega_dot_R

    The reference terms omega_R and omega_dot_R are not written in Eqs. (34)-(35), which the
    paper states for a zero commanded rate; without them the inner loop would drive the rate
    towards -K_p e instead of the tumbling reference. With an exact model and ideal sensors the
    error dynamics are e'' + K_d e' + K_d K_p e = 0 (omega_n^2 = K_d K_p, 2 zeta omega_n = K_d);
    time-scale separation means K_d well above K_p.

    M_c0 is the torque actually applied over the previous control period (after saturation,
    reported through ``record_applied``) and omega_dot_0 the measured angular acceleration.

    Args:
        kp: outer-loop gains, 1/s.
        kd: inner-loop gains, 1/s.
        model_inertia: the controller's J (the control effectiveness J^-1 of Eq. 30), kg m^2.
        reference_feedforward: include omega_R in u2 and omega_dot_R in v (default True).
        attitude_error: ``"pseudo_angles"`` (the paper's, N = I) or ``"quaternion"`` (e = 2 vec(q_R^-1 q)
            the short way, omega_R and omega_dot_R in body axes; ``ffr.gnc.laws.pd.tracking_error``).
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
        self.reset()

    def reset(self) -> None:
        """Forget the previously applied torque (M_c0 = 0)."""
        self.torque_previous_B = np.zeros(3)

    def record_applied(self, torque_applied_B: np.ndarray) -> None:
        """Store the saturated torque that the plant will hold: next tick's M_c0."""
        torque = np.asarray(torque_applied_B, dtype=float)
        if torque.shape != (3,) or not np.all(np.isfinite(torque)):
            raise ControlLawError(f"torque_applied_B must be a finite 3-vector in N m; got {torque_applied_B!r}")
        self.torque_previous_B = torque.copy()

    def rate_command(self, state: HubState, ref: Reference) -> np.ndarray:
        """u2 = N^-1 (-K_p e) + omega_R, rad/s (Eqs. 33-34; N = I, omega_R in body axes)."""
        return self._rate_command(tracking_error(state, ref, self.attitude_error))

    def _rate_command(self, err) -> np.ndarray:
        u2 = -self.kp * err.angle
        if self.reference_feedforward:
            u2 = u2 + err.omega_ref_B
        return u2

    def virtual_control(self, state: HubState, ref: Reference) -> np.ndarray:
        """v = -K_d (omega - u2) + omega_dot_R, rad/s^2 (Eq. 35)."""
        err = tracking_error(state, ref, self.attitude_error)
        v = -self.kd * (state.omega_BN_B - self._rate_command(err))
        if self.reference_feedforward:
            v = v + err.omega_dot_ref_B
        return v

    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray:
        """Commanded body torque M_c0 + J (v - omega_dot_0), N m."""
        delta = self.model_inertia @ (self.virtual_control(state, ref) - state.omega_dot_BN_B)
        return self.torque_previous_B + delta
