"""Hold the attitude the hub has when the run starts (profile ``hold``), for any vehicle."""

from __future__ import annotations

import numpy as np

from ffr.gnc.guidance import Reference
from ffr.gnc.latched_start import LatchedStart


class HoldGuidance(LatchedStart):
    """Reference = the attitude observed at the first state, held at rest.

    Contract (start latching as in ``ffr.gnc.latched_start``):

    1. At every t: q_R = q_BN(t0), omega_R = 0, omega_dot_R = 0, with t0 the time of the first
       observed state (before it: the prior ``q0_BN`` at t0 = 0).
    2. theta_R = theta(t0), the observed pseudo angles: theta_R is the integral of omega_R = 0
       from the start (Eq. 24), so it is constant, and the angle error of a full-state law is
       theta - theta(t0), the rotation the hub has made since the start.
    3. The phase is ``attitude_hold``.
    4. ``state_independent`` is False (the held attitude is latched).

    Args:
        q0_BN, theta0: the prior start (the scenario's initial attitude and pseudo angles).
    """

    def reference(self, t: float) -> Reference:
        """The latched attitude and pseudo angles, zero rate and acceleration."""
        return Reference(
            t=float(t), omega_RN_R=np.zeros(3), theta_R=self.start_theta.copy(), q_RN=self.start_q.copy(),
            omega_dot_RN_R=np.zeros(3), phase="attitude_hold",
        )
