"""Track a given body-rate profile (``rate_track``): piecewise-linear rates, attitude integrated.

The reference body R starts at the hub's attitude and turns with the given rates; any vehicle.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ffr.errors import GuidanceError
from ffr.geometry.attitude import identity_quaternion, quat_derivative, quat_from_rotation_vector, quat_multiply, quat_normalise
from ffr.gnc.guidance import Reference
from ffr.gnc.latched_start import LatchedStart


class RateProfile:
    """Body rates omega(tau), linear between breakpoints and held after the last one.

    Contract:

    1. Breakpoints (tau_k, omega_k), tau_0 = 0 < tau_1 < ... < tau_n (s after the start),
       omega_k in rad/s (R components).
    2. omega(tau) = omega_k + s_k (tau - tau_k) on [tau_k, tau_k+1), s_k = (omega_k+1 - omega_k) /
       (tau_k+1 - tau_k); omega(tau) = omega_n for tau >= tau_n (and omega_0 for tau < 0).
    3. omega_dot(tau) = s_k on [tau_k, tau_k+1) (the slope of the segment that starts there),
       0 after the last breakpoint and before the first.
    4. ``integral(tau)`` = int_0^tau omega, exact for piecewise-linear rates (quadratic within a
       segment).
    5. ``relative_attitude(tau)`` = p(tau), the solution of p' = p ⊗ (omega, 0) / 2, p(0) = 1:
       the rotation from the start frame to the reference frame at tau. It does not depend on the
       start attitude (q_R = q0 ⊗ p solves the same equation from q0), so it is computed once:
       DOP853 at rtol 1e-12 / atol 1e-14 over each segment (the rates are smooth inside one),
       restarted at every breakpoint, dense output kept; after the last breakpoint the rate is
       constant and p(tau) = p(tau_n) ⊗ exp(omega_n (tau - tau_n)) exactly.

    Args:
        times: breakpoint times (n + 1,), s.
        rates: breakpoint rates (n + 1, 3), rad/s.
    """

    def __init__(self, times: np.ndarray, rates: np.ndarray, rtol: float = 1e-12, atol: float = 1e-14) -> None:
        times = np.asarray(times, dtype=float)
        rates = np.asarray(rates, dtype=float)
        if times.ndim != 1 or times.size < 1 or rates.shape != (times.size, 3):
            raise GuidanceError(f"rate profile needs n times and n x 3 rates; got shapes {times.shape} and {rates.shape}")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(rates))):
            raise GuidanceError("rate profile breakpoints must be finite")
        if times[0] != 0.0 or np.any(np.diff(times) <= 0.0):
            raise GuidanceError(f"rate profile times must start at 0 s and increase strictly; got {times.tolist()!r}")
        self.times = times.copy()
        self.rates = rates.copy()
        widths = np.diff(times)
        self.slopes = np.diff(rates, axis=0) / widths[:, None] if times.size > 1 else np.zeros((0, 3))
        self._cumulative = np.vstack([np.zeros(3), np.cumsum(0.5 * (rates[:-1] + rates[1:]) * widths[:, None], axis=0)])
        self._segments = []
        p = identity_quaternion()
        self._p_at = [p]
        for k in range(times.size - 1):
            sol = solve_ivp(self._rhs(k), (times[k], times[k + 1]), p, method="DOP853", rtol=rtol, atol=atol,
                            dense_output=True)
            if not sol.success:
                raise GuidanceError(f"rate profile integration failed on [{times[k]:g}, {times[k + 1]:g}] s: {sol.message}")
            self._segments.append(sol.sol)
            p = quat_normalise(sol.y[:, -1])
            self._p_at.append(p)

    def _rhs(self, k: int):
        t_k, w_k, s_k = self.times[k], self.rates[k], self.slopes[k]
        return lambda t, p: quat_derivative(p, w_k + s_k * (t - t_k))

    def _segment(self, tau: float) -> int:
        """Index k of the segment [tau_k, tau_k+1) holding tau; n past the last breakpoint; -1 before 0."""
        if tau < 0.0:
            return -1
        return int(np.searchsorted(self.times, tau, side="right")) - 1

    def rate(self, tau: float) -> np.ndarray:
        """omega(tau), rad/s."""
        k = self._segment(tau)
        if k < 0:
            return self.rates[0].copy()
        if k >= self.times.size - 1:
            return self.rates[-1].copy()
        return self.rates[k] + self.slopes[k] * (tau - self.times[k])

    def acceleration(self, tau: float) -> np.ndarray:
        """omega_dot(tau), rad/s^2."""
        k = self._segment(tau)
        if k < 0 or k >= self.times.size - 1:
            return np.zeros(3)
        return self.slopes[k].copy()

    def integral(self, tau: float) -> np.ndarray:
        """int_0^tau omega, rad (0 for tau <= 0)."""
        if tau <= 0.0:
            return np.zeros(3)
        k = min(self._segment(tau), self.times.size - 1)
        dt = tau - self.times[k]
        slope = self.slopes[k] if k < self.times.size - 1 else np.zeros(3)
        return self._cumulative[k] + self.rates[k] * dt + 0.5 * slope * dt * dt

    def relative_attitude(self, tau: float) -> np.ndarray:
        """p(tau), the start frame to the reference frame (identity for tau <= 0)."""
        if tau <= 0.0:
            return identity_quaternion()
        k = self._segment(tau)
        if k >= self.times.size - 1:
            return quat_normalise(quat_multiply(self._p_at[-1], quat_from_rotation_vector(self.rates[-1] * (tau - self.times[-1]))))
        return quat_normalise(self._segments[k](tau))


class RateTrackGuidance(LatchedStart):
    """Reference body turning at a given body-rate profile from the attitude observed at the start.

    Contract (start latching as in ``ffr.gnc.latched_start``; tau = t - t0, the profile's times
    count from the first observed state):

    1. omega_R(t) = omega(tau) and omega_dot_R(t) = omega_dot(tau) of the ``RateProfile``
       (R components: the rates of the reference body in its own axes).
    2. q_R(t) = q0 ⊗ p(tau): the attitude integrated from q_BN(t0) with q_R' = q_R ⊗ (omega_R, 0) / 2.
    3. theta_R(t) = theta(t0) + int_0^tau omega (Eq. 24, exact for the piecewise-linear rates).
    4. The phase is ``rate_track``; ``state_independent`` is False (the start is latched).

    Args:
        profile: the body-rate profile.
        q0_BN, theta0: the prior start (until a state is observed).
    """

    def __init__(self, profile: RateProfile, q0_BN: np.ndarray | None = None, theta0: np.ndarray | None = None) -> None:
        self.profile = profile
        super().__init__(q0_BN, theta0)

    def reference(self, t: float) -> Reference:
        """The tracked rates, their slope, the integrated attitude and pseudo angles at ``t``."""
        tau = float(t) - self.start_time
        p = self.profile
        return Reference(
            t=float(t), omega_RN_R=p.rate(tau), theta_R=self.start_theta + p.integral(tau),
            q_RN=quat_normalise(quat_multiply(self.start_q, p.relative_attitude(tau))),
            omega_dot_RN_R=p.acceleration(tau), phase="rate_track",
        )
