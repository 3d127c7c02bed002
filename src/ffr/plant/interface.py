"""The contract between a plant (rigid or flexible) and the closed loop that drives it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass
class HubState:
    """Measured or true state of the controlled hub at time ``t``."""

    t: float                    # s
    q_BN: np.ndarray            # (4,) scalar-last, body->inertial
    omega_BN_B: np.ndarray      # (3,) rad/s, body frame
    omega_dot_BN_B: np.ndarray  # (3,) rad/s^2, body frame (from the plant's last step)
    theta_pseudo: np.ndarray    # (3,) rad, pseudo Euler angles: integral of omega_BN_B (paper Eq. 24)

    def copy(self) -> HubState:
        """An independent copy (arrays are copied, so later plant steps cannot alter it)."""
        return HubState(
            t=float(self.t),
            q_BN=np.array(self.q_BN, dtype=float),
            omega_BN_B=np.array(self.omega_BN_B, dtype=float),
            omega_dot_BN_B=np.array(self.omega_dot_BN_B, dtype=float),
            theta_pseudo=np.array(self.theta_pseudo, dtype=float),
        )


@runtime_checkable
class Plant(Protocol):
    """What the closed loop needs from a plant.

    Contract for implementers:

    1. ``hub_state()`` returns the state at the plant's current time; ``omega_dot_BN_B`` is the
       angular acceleration at that instant under the torque held during the last step (zero
       torque before the first ``advance``).
    2. ``advance(torque_B, duration)`` holds ``torque_B`` (N m, body frame) constant for
       ``duration`` seconds (zero-order hold), sub-stepping internally, and moves the plant's
       time forward by exactly ``duration``.
    3. ``theta_pseudo`` is integrated by the plant (trapezoidal rule over its internal steps).
    4. ``energy()`` returns the keys ``kinetic``, ``elastic``, ``external_work`` and ``total``
       (J), with ``total = kinetic + elastic - external_work`` constant for a conservative plant.
    5. ``panel_tips()`` maps each panel name to its elastic tip deflection in the hub frame (m);
       a rigid plant returns ``{}``.
    """

    def hub_state(self) -> HubState: ...

    def advance(self, torque_B: np.ndarray, duration: float) -> None:
        """Hold torque_B (N m, body frame) constant for `duration` s (zero-order hold), sub-stepping internally."""
        ...

    def energy(self) -> dict[str, float]: ...   # keys: kinetic, elastic, external_work, total (J)

    def panel_tips(self) -> dict[str, np.ndarray]: ...  # name -> (3,) elastic tip deflection in hub frame (m); rigid plant: {}
