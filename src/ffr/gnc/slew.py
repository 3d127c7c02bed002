"""Slew from the start attitude to a commanded attitude with rate and acceleration limits (``slew``).

The rotation is an eigen-axis rotation (one fixed axis, the short way round) whose angle follows a
trapezoidal rate profile, or a triangular one when the angle is too small to reach the rate
limit; the target is then held. Nothing depends on the vehicle: any hub, any inertia.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffr.errors import GuidanceError
from ffr.geometry.attitude import quat_conjugate, quat_from_rotation_vector, quat_multiply, rotation_vector
from ffr.gnc.guidance import Reference
from ffr.gnc.latched_start import LatchedStart, _quaternion


@dataclass(frozen=True)
class SlewTiming:
    """The angle profile phi(tau) of one slew (tau = time since the start, s).

    Attributes:
        angle_rad: total rotation angle Phi in [0, pi].
        accel_limit_rad_s2, peak_rate_rad_s: alpha, and the largest rate reached (the rate limit
            for a trapezoid, sqrt(Phi alpha) < the limit for a triangle).
        accel_time_s: t_a, the length of the acceleration (and of the deceleration) phase.
        coast_time_s: t_c, the length of the constant-rate phase (0 for a triangle).
        duration_s: T = 2 t_a + t_c.
    """

    angle_rad: float
    accel_limit_rad_s2: float
    peak_rate_rad_s: float
    accel_time_s: float
    coast_time_s: float
    duration_s: float


def plan_slew(angle: float, rate_limit: float, accel_limit: float) -> SlewTiming:
    """The shortest-time angle profile of ``angle`` (rad) under |phi'| <= rate_limit, |phi''| <= accel_limit.

    Trapezoid when Phi >= omega_max^2 / alpha: t_a = omega_max / alpha,
    t_c = Phi / omega_max - omega_max / alpha, T = Phi / omega_max + omega_max / alpha.
    Triangle otherwise: t_a = sqrt(Phi / alpha), t_c = 0, T = 2 sqrt(Phi / alpha), peak rate
    sqrt(Phi alpha).

    Raises:
        GuidanceError: if the angle is not in [0, pi] or a limit is not a finite positive number.
    """
    if not (np.isfinite(angle) and 0.0 <= angle <= np.pi + 1e-12):
        raise GuidanceError(f"slew angle must lie in [0, pi] rad; got {angle!r}")
    for name, value in (("rate_limit", rate_limit), ("accel_limit", accel_limit)):
        if not (np.isfinite(value) and value > 0.0):
            raise GuidanceError(f"slew {name} must be a finite positive number; got {value!r}")
    angle, w, a = float(angle), float(rate_limit), float(accel_limit)
    if angle >= w * w / a:
        t_a = w / a
        t_c = angle / w - t_a
        peak = w
    else:
        t_a = float(np.sqrt(angle / a))
        t_c = 0.0
        peak = min(a * t_a, w)
    return SlewTiming(angle, a, peak, t_a, t_c, 2.0 * t_a + t_c)


def slew_angle(timing: SlewTiming, tau: float) -> tuple[float, float, float]:
    """(phi, phi', phi'') at ``tau`` s after the start (phi = 0 before it, Phi after the end).

    phi = alpha tau^2 / 2 while accelerating, phi_a + omega_p (tau - t_a) while coasting,
    Phi - alpha (T - tau)^2 / 2 while braking. The rate is clipped to the peak rate, so rounding
    never lifts it above the limit; phi'' takes the value of the phase that starts at a junction.
    """
    a, peak, t_a, t_end = timing.accel_limit_rad_s2, timing.peak_rate_rad_s, timing.accel_time_s, timing.duration_s
    if tau <= 0.0:
        return 0.0, 0.0, (a if t_end > 0.0 else 0.0)
    if tau >= t_end:
        return timing.angle_rad, 0.0, 0.0
    if tau < t_a:
        return 0.5 * a * tau * tau, min(a * tau, peak), a
    t_brake = t_a + timing.coast_time_s
    if tau < t_brake:
        return 0.5 * a * t_a * t_a + peak * (tau - t_a), peak, 0.0
    left = t_end - tau
    return timing.angle_rad - 0.5 * a * left * left, min(a * left, peak), -a


class SlewGuidance(LatchedStart):
    """Eigen-axis slew from the attitude observed at the first state to ``target_q``, then hold.

    Contract (start latching as in ``ffr.gnc.latched_start``; tau = t - t0):

    1. At the start q0 = q_BN(t0), theta0 = theta(t0). The rotation is
       q_err = conj(q0) ⊗ q_T with the sign of q_T chosen so that the rotation is the short
       way (angle Phi in [0, pi], ``rotation_vector``), about the unit axis e (R = B frame
       components; e is the same in the start frame and in every frame of the slew).
    2. phi(tau) follows ``plan_slew`` / ``slew_angle``: |phi'| <= ``rate_limit`` and
       |phi''| <= ``accel_limit`` at every tau; phi(T) = Phi with T the slew duration
       (``duration_s``).
    3. q_R(tau) = q0 ⊗ exp(e phi(tau)), omega_R = e phi'(tau) (R components; it is the rate of
       q_R: q_R' = q_R ⊗ (omega_R, 0) / 2, since e is fixed in R), omega_dot_R = e phi''(tau)
       (omega_R and its derivative are parallel, so R and N components of the derivative agree).
    4. Pseudo angles: theta_R = theta0 + e phi(tau), the integral of omega_R (Eq. 24), so a
       full-state law's angle error is theta - theta_R as for the other profiles; it ends at
       theta0 + e Phi, the same command ``reorientation`` would take for this rotation.
    5. For tau >= T: q_R = q_T exactly (the sign continuing the slew), omega_R = omega_dot_R = 0,
       theta_R = theta0 + e Phi; the phase is ``slew`` before T and ``attitude_hold`` from T on.
    6. ``state_independent`` is False (the start is latched).

    Args:
        target_q: commanded attitude q_T (x, y, z, w), normalised.
        rate_limit: largest slew rate |omega_R|, rad/s (> 0).
        accel_limit: largest angular acceleration |omega_dot_R|, rad/s^2 (> 0).
        q0_BN, theta0: the prior start (until a state is observed).
    """

    def __init__(
        self,
        target_q: np.ndarray,
        rate_limit: float,
        accel_limit: float,
        q0_BN: np.ndarray | None = None,
        theta0: np.ndarray | None = None,
    ) -> None:
        self.target_q = _quaternion(target_q, "target_q")
        plan_slew(0.0, rate_limit, accel_limit)  # checks the limits
        self.rate_limit = float(rate_limit)
        self.accel_limit = float(accel_limit)
        super().__init__(q0_BN, theta0)

    def _started(self) -> None:
        q_err = quat_multiply(quat_conjugate(self.start_q), self.target_q)
        phi = rotation_vector(q_err)  # short way round: angle in [0, pi]
        angle = float(np.linalg.norm(phi))
        self.axis = phi / angle if angle > 0.0 else np.zeros(3)
        self.timing = plan_slew(min(angle, np.pi), self.rate_limit, self.accel_limit)
        end = quat_multiply(self.start_q, quat_from_rotation_vector(self.axis * angle))
        self.end_q = self.target_q.copy() if float(end @ self.target_q) >= 0.0 else -self.target_q
        self.end_theta = self.start_theta + self.axis * angle

    @property
    def duration_s(self) -> float:
        """The slew's duration T (s) from the start (latched, or the prior before any state)."""
        return self.timing.duration_s

    @property
    def angle_rad(self) -> float:
        """The slew's rotation angle Phi (rad), the short way round."""
        return self.timing.angle_rad

    def reference(self, t: float) -> Reference:
        """The slew reference at ``t`` (see the class contract)."""
        tau = float(t) - self.start_time
        if tau >= self.timing.duration_s:
            return Reference(t=float(t), omega_RN_R=np.zeros(3), theta_R=self.end_theta.copy(),
                             q_RN=self.end_q.copy(), omega_dot_RN_R=np.zeros(3), phase="attitude_hold")
        phi, rate, acc = slew_angle(self.timing, tau)
        q = quat_multiply(self.start_q, quat_from_rotation_vector(self.axis * phi))
        return Reference(t=float(t), omega_RN_R=self.axis * rate, theta_R=self.start_theta + self.axis * phi,
                         q_RN=q, omega_dot_RN_R=self.axis * acc, phase="slew")
