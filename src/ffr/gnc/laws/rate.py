"""Proportional rate control (the paper's rate / detumbling controller)."""

from __future__ import annotations

import numpy as np

from ffr.gnc.guidance import Reference
from ffr.gnc.laws.pd import gain_vector
from ffr.plant.interface import HubState


class RateController:
    """M_c = -K_r (omega - omega_R): drives the body rates to the reference rates, ignores angles.

    Args:
        kr: rate gains per axis, N m s/rad (K_r = J omega_r gives a first-order rate loop with
            time constant 1/omega_r on each principal axis).
    """

    mode = "rate"

    def __init__(self, kr: float | np.ndarray) -> None:
        self.kr = gain_vector(kr, "kr")

    def reset(self) -> None:
        """Rate control has no memory."""

    def record_applied(self, torque_applied_B: np.ndarray) -> None:
        """Rate control does not use the applied torque."""

    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray:
        """Commanded body torque, N m."""
        return -self.kr * (state.omega_BN_B - ref.omega_RN_R)
