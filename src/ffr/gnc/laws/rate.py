"""Proportional rate control (the paper's rate / detumbling controller)."""

from __future__ import annotations

import numpy as np

from ffr.gnc.guidance import Reference
from ffr.gnc.laws.pd import check_attitude_error, gain_vector, rate_error
from ffr.plant.interface import HubState


class RateController:
    """M_c = -K_r (omega - omega_R): drives the body rates to the reference rates, ignores angles.

    Args:
        kr: rate gains per axis, N m s/rad (K_r = J omega_r gives a first-order rate loop with
            time constant 1/omega_r on each principal axis).
        attitude_error: the error form of the full-state law it hands over to: ``pseudo_angles``
            compares omega and omega_R per component (the paper), ``quaternion`` with omega_R in
            body axes (C_BR omega_RN_R: the body then turns with the reference frame;
            ``ffr.gnc.laws.pd.rate_error``). The same when the attitudes agree.
    """

    mode = "rate"

    def __init__(self, kr: float | np.ndarray, attitude_error: str = "pseudo_angles") -> None:
        self.kr = gain_vector(kr, "kr")
        self.attitude_error = check_attitude_error(attitude_error)

    def reset(self) -> None:
        """Rate control has no memory."""

    def record_applied(self, torque_applied_B: np.ndarray) -> None:
        """Rate control does not use the applied torque."""

    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray:
        """Commanded body torque, N m."""
        return -self.kr * rate_error(state, ref, self.attitude_error)
