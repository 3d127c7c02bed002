"""The start of a profile that begins where the hub is: time, attitude and pseudo angles latched.

The hold, slew and rate-tracking profiles (``ffr.gnc.hold``, ``ffr.gnc.slew``,
``ffr.gnc.rate_track``) are defined relative to the hub's state when the run starts, whatever
the vehicle. They share this base class.

Contract:

1. Until a state is observed, the start is the *prior* given at construction (the scenario's
   ``initial_attitude_q`` and ``initial_pseudo_angles_deg``) at t0 = 0 s.
2. The first ``observe(state)`` latches t0 = state.t, q0 = state.q_BN (normalised) and
   theta0 = state.theta_pseudo, and calls the subclass hook ``_started()``; later observations
   change nothing.
3. ``reset()`` forgets the latch (back to the prior) and calls ``_started()`` again.
4. ``state_independent`` is False: the reference depends on the first state observed.
5. The latched values are rebound, never changed in place, so a shallow copy of the profile
   taken before ``observe`` keeps its own start.
"""

from __future__ import annotations

import numpy as np

from ffr.errors import GuidanceError
from ffr.geometry.attitude import identity_quaternion, quat_normalise
from ffr.plant.interface import HubState


def _quaternion(value: np.ndarray | None, name: str) -> np.ndarray:
    q = identity_quaternion() if value is None else np.asarray(value, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)) or np.linalg.norm(q) < 1e-6:
        raise GuidanceError(f"{name} must be a finite non-zero quaternion (x, y, z, w); got {value!r}")
    return quat_normalise(q)


def _angles(value: np.ndarray | None, name: str) -> np.ndarray:
    theta = np.zeros(3) if value is None else np.asarray(value, dtype=float)
    if theta.shape != (3,) or not np.all(np.isfinite(theta)):
        raise GuidanceError(f"{name} must be a finite 3-vector in rad; got {value!r}")
    return theta.copy()


class LatchedStart:
    """Base class of the profiles that start at the first observed state (see the module doc).

    Args:
        q0_BN: prior start attitude (x, y, z, w), used until a state is observed.
        theta0: prior start pseudo Euler angles, rad.
    """

    state_independent = False  # the start is latched from the first observed state

    def __init__(self, q0_BN: np.ndarray | None = None, theta0: np.ndarray | None = None) -> None:
        self._prior_q = _quaternion(q0_BN, "q0_BN")
        self._prior_theta = _angles(theta0, "theta0")
        self.reset()

    def prepare(self, until_s: float) -> None:
        """Nothing to compute ahead: what depends on the start is computed when it is latched."""

    def reset(self) -> None:
        """Forget the latched start: back to the prior at t0 = 0."""
        self._latched = False
        self.start_time = 0.0
        self.start_q = self._prior_q.copy()
        self.start_theta = self._prior_theta.copy()
        self._started()

    @property
    def latched(self) -> bool:
        """True once a state has been observed (since the last reset)."""
        return self._latched

    def observe(self, state: HubState) -> None:
        """Latch the first observed state as the start; ignore the later ones."""
        if self._latched:
            return
        self._latched = True
        self.start_time = float(state.t)
        self.start_q = _quaternion(state.q_BN, "observed q_BN")
        self.start_theta = _angles(state.theta_pseudo, "observed theta_pseudo")
        self._started()

    def _started(self) -> None:
        """Hook: the start changed (construction, reset, latch)."""
