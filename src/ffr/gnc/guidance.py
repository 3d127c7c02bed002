"""Rigid-body guidance: reference rates, pseudo Euler angles, attitude and acceleration (Eqs. 24-26).

Every profile answers ``reference(t) -> Reference``. Profiles whose reference depends on what
the hub does (the attitude latched when detumbling ends, the phase label) are told the
measured hub state through ``observe(state)`` before each ``reference`` call; in the ROS graph
the guidance node subscribes to the plant state for the same purpose.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.integrate import solve_ivp

from ffr.geometry.attitude import (
    cross3,
    identity_quaternion,
    quat_derivative,
    quat_from_rotation_vector,
    quat_multiply,
    quat_normalise,
    rotation_matrix,
)
from ffr.plant.interface import HubState
from ffr.errors import GuidanceError

J_TARGET_ENVISAT = np.array([16969.0, 124700.0, 129077.0])  # kg m^2, principal, Eq. (17)

#: Every profile name; the vehicle-independent ones (hold, slew, rate_track) are in their own
#: modules (``ffr.gnc.hold``, ``ffr.gnc.slew``, ``ffr.gnc.rate_track``).
PROFILES = ("synchronisation", "detumbling", "detumbling_reorientation", "reorientation", "hold", "slew", "rate_track")



@dataclass
class Reference:
    """The reference state at time ``t`` (frame R relative to inertial N)."""

    t: float                     # s
    omega_RN_R: np.ndarray       # (3,) rad/s, reference rates in R components
    theta_R: np.ndarray          # (3,) rad, reference pseudo Euler angles (NaN: no angle reference)
    q_RN: np.ndarray             # (4,) scalar-last, reference frame -> inertial
    omega_dot_RN_R: np.ndarray   # (3,) rad/s^2, reference angular acceleration in R components
    phase: str                   # profile phase label

    @property
    def has_attitude(self) -> bool:
        """True when every axis carries an angle reference."""
        return bool(np.all(np.isfinite(self.theta_R)))


class Guidance(Protocol):
    """What the closed loop needs from a guidance profile.

    ``state_independent`` is True when ``reference(t)`` is a function of ``t`` alone, whatever
    states ``observe`` has seen: such a reference may be computed ahead of the state it will be
    paired with (the guidance node does so in lock-step, see docs/ros_nodes.md).
    """

    state_independent: bool

    def prepare(self, until_s: float) -> None: ...

    def observe(self, state: HubState) -> None: ...

    def reference(self, t: float) -> Reference: ...

    def reset(self) -> None: ...


def _vector3(value: np.ndarray | None, name: str, default: float = 0.0) -> np.ndarray:
    if value is None:
        return np.full(3, default)
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise GuidanceError(f"{name} must be a finite 3-vector; got {value!r}")
    return arr.copy()


def _principal_inertia(value: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape == (3, 3):
        if np.max(np.abs(arr - np.diag(np.diag(arr)))) > 1e-12 * np.max(np.abs(arr)):
            raise GuidanceError(f"{name} must be diagonal (principal axes) for the target; got {value!r}")
        arr = np.diag(arr).copy()
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise GuidanceError(f"{name} must be 3 positive principal moments in kg m^2; got {value!r}")
    j1, j2, j3 = arr
    if j1 > j2 + j3 or j2 > j1 + j3 or j3 > j1 + j2:
        raise GuidanceError(
            f"{name} must satisfy the triangle inequality of a physical body "
            f"(each moment <= sum of the other two); got {value!r}"
        )
    return arr


def euler_acceleration(inertia: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Torque-free angular acceleration J^-1 (-omega x J omega) for principal inertia, Eq. (25)."""
    jw = inertia * omega
    return -cross3(omega, jw) / inertia


class TorqueFreeTarget:
    """A torque-free rigid body (the tumbling target) propagated to any requested time.

    Integrates quaternion kinematics, Euler's equations (Eqs. 25-26 with M_c = 0) and the
    pseudo Euler angles theta_dot = omega (Eq. 24) with scipy's DOP853 at tight tolerances in
    segments of ``segment_s`` seconds, keeping each segment's dense output. Any time inside the
    propagated span is evaluated from the interpolant (7th order, error of the order of the
    tolerance); the span grows on demand.

    Args:
        inertia: principal moments of inertia, kg m^2 (default Envisat, Eq. 17).
        omega0_RN_R: initial body rates, rad/s.
        q0_RN: initial attitude, scalar-last.
        theta0: initial pseudo Euler angles, rad.
        rtol, atol: DOP853 tolerances.
        segment_s: length of one propagation segment, s.
        grid_dt: spacing (s) of a table of states filled from each segment's interpolant in
            one vectorised call; queries on that grid (the control ticks) are answered from the
            table, other times from the interpolant. None disables the table.
    """

    def __init__(
        self,
        inertia: np.ndarray = J_TARGET_ENVISAT,
        omega0_RN_R: np.ndarray | None = None,
        q0_RN: np.ndarray | None = None,
        theta0: np.ndarray | None = None,
        rtol: float = 1e-12,
        atol: float = 1e-14,
        segment_s: float = 200.0,
        grid_dt: float | None = 0.01,
    ) -> None:
        self.inertia = _principal_inertia(inertia, "target_inertia")
        omega0 = _vector3(omega0_RN_R, "omega0_RN_R")
        q0 = quat_normalise(identity_quaternion() if q0_RN is None else np.asarray(q0_RN, float))
        theta = _vector3(theta0, "theta0")
        if not (0.0 < rtol < 1e-3) or not (0.0 < atol < 1e-3):
            raise GuidanceError(f"rtol and atol must lie in (0, 1e-3); got rtol={rtol!r}, atol={atol!r}")
        if not (segment_s > 0.0):
            raise GuidanceError(f"segment_s must be positive; got {segment_s!r}")
        self.rtol, self.atol, self.segment_s = float(rtol), float(atol), float(segment_s)
        self._y0 = np.concatenate([q0, omega0, theta])
        self._segments: list = []   # dense-output objects, contiguous from t = 0
        self._t_end = 0.0
        self._y_end = self._y0.copy()
        if grid_dt is not None and not (np.isfinite(grid_dt) and grid_dt > 0.0):
            raise GuidanceError(f"grid_dt must be a positive time in s or None; got {grid_dt!r}")
        self.grid_dt = None if grid_dt is None else float(grid_dt)
        self._grid = self._y0[None, :].copy()   # row k: state at t = k grid_dt

    def _rhs(self, _t: float, y: np.ndarray) -> np.ndarray:
        q, omega = y[0:4], y[4:7]
        return np.concatenate([quat_derivative(q, omega), euler_acceleration(self.inertia, omega), omega])

    def extend_to(self, t: float) -> None:
        """Propagate whole segments until the span reaches ``t`` (nothing when it does already)."""
        while self._t_end < t:
            t_next = self._t_end + self.segment_s
            sol = solve_ivp(
                self._rhs, (self._t_end, t_next), self._y_end, method="DOP853",
                rtol=self.rtol, atol=self.atol, dense_output=True,
            )
            if not sol.success:
                raise GuidanceError(f"target propagation failed at t={self._t_end:g} s: {sol.message}")
            self._segments.append(sol.sol)
            if self.grid_dt is not None:
                k_last = int(np.floor(t_next / self.grid_dt + 1e-9))
                k_new = np.arange(self._grid.shape[0], k_last + 1)
                if k_new.size:
                    t_new = np.minimum(k_new * self.grid_dt, t_next)
                    self._grid = np.vstack([self._grid, sol.sol(t_new).T])
            self._t_end = t_next
            self._y_end = sol.y[:, -1].copy()

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_RN, omega_RN_R, theta) at time ``t`` >= 0 s."""
        if not (np.isfinite(t) and t >= 0.0):
            raise GuidanceError(f"t must be a finite time >= 0 s; got {t!r}")
        if t == 0.0:
            y = self._y0
        else:
            self.extend_to(t)
            k = round(t / self.grid_dt) if self.grid_dt is not None else -1
            if 0 <= k < self._grid.shape[0] and abs(k * self.grid_dt - t) <= 1e-9 * max(1.0, t):
                y = self._grid[k]
            else:
                index = min(int(t // self.segment_s), len(self._segments) - 1)
                y = self._segments[index](t)
        return quat_normalise(y[0:4]), y[4:7].copy(), y[7:10].copy()

    def angular_momentum_N(self, t: float) -> np.ndarray:
        """Inertial angular momentum at ``t`` (N m s): constant for a torque-free body."""
        q, omega, _ = self.state(t)
        return rotation_matrix(q) @ (self.inertia * omega)

    def kinetic_energy(self, t: float) -> float:
        """Rotational kinetic energy at ``t`` (J): constant for a torque-free body."""
        _, omega, _ = self.state(t)
        return 0.5 * float(omega @ (self.inertia * omega))


class SynchronisationGuidance:
    """Reference = the tumbling target itself: its rates, pseudo angles, attitude, acceleration.

    Args:
        initial_rates_RN_R: the target's body rates at t = 0, rad/s.
        target_inertia: principal moments, kg m^2 (Eq. 17 by default).
        q0_RN, theta0: the target's attitude and pseudo Euler angles at t = 0.
        rtol, atol: propagation tolerances (see ``TorqueFreeTarget``).
    """

    state_independent = True  # the target's motion is fixed by its initial state

    def __init__(
        self,
        initial_rates_RN_R: np.ndarray,
        target_inertia: np.ndarray = J_TARGET_ENVISAT,
        q0_RN: np.ndarray | None = None,
        theta0: np.ndarray | None = None,
        rtol: float = 1e-12,
        atol: float = 1e-14,
    ) -> None:
        self.target = TorqueFreeTarget(target_inertia, initial_rates_RN_R, q0_RN, theta0, rtol, atol)

    def prepare(self, until_s: float) -> None:
        """Propagate the target up to ``until_s`` now (whole segments; the numbers are the same as
        when the span grows on demand): a real-time loop must not wait for a segment mid-run."""
        self.target.extend_to(until_s)

    def observe(self, state: HubState) -> None:
        """The target's motion does not depend on the chaser."""

    def reset(self) -> None:
        """Nothing to forget: the target's trajectory is fixed by its initial state."""

    def reference(self, t: float) -> Reference:
        """Target state at ``t``; omega_dot from Euler's equations at the interpolated rates."""
        q, omega, theta = self.target.state(t)
        return Reference(
            t=float(t), omega_RN_R=omega, theta_R=theta, q_RN=q,
            omega_dot_RN_R=euler_acceleration(self.target.inertia, omega), phase="synchronisation",
        )


def _max_abs(v: np.ndarray) -> float:
    return float(np.max(np.abs(v)))


class DetumblingGuidance:
    """Reference rates and acceleration zero; the angle reference is latched or absent.

    ``angle_reference="hold"``: until the measured rates fall below ``hold_rate_threshold``
    (per-axis maximum of |omega|, rad/s) the angle reference follows the measured pseudo angles
    (so any angle error is zero and a full-state law only brakes); at the first observation below
    the threshold the pseudo angles and attitude are latched and held from then on (phase
    ``attitude_hold``). ``angle_reference="none"``: theta_R is NaN on every axis (rate control only).

    Any vehicle: nothing here depends on the target (Envisat) or on an inertia; the profile reads
    only the measured hub state and the rate threshold.
    """

    state_independent = False  # the held attitude is latched from an observed state

    def __init__(self, angle_reference: str = "hold", hold_rate_threshold: float = np.deg2rad(0.5)) -> None:
        if angle_reference not in ("hold", "none"):
            raise GuidanceError(f"angle_reference must be 'hold' or 'none'; got {angle_reference!r}")
        if not (np.isfinite(hold_rate_threshold) and hold_rate_threshold > 0.0):
            raise GuidanceError(f"hold_rate_threshold must be a positive rate in rad/s; got {hold_rate_threshold!r}")
        self.angle_reference = angle_reference
        self.hold_rate_threshold = float(hold_rate_threshold)
        self.reset()

    def prepare(self, until_s: float) -> None:
        """Nothing to compute ahead: the reference is what the hub was last seen doing."""

    def reset(self) -> None:
        """Forget the latched attitude and the last observation."""
        self._latched_theta: np.ndarray | None = None
        self._latched_q: np.ndarray | None = None
        self._latch_time: float | None = None
        self._last_theta = np.full(3, np.nan)
        self._last_q = identity_quaternion()

    @property
    def latch_time(self) -> float | None:
        """Time (s) at which the attitude was latched, or None."""
        return self._latch_time

    def observe(self, state: HubState) -> None:
        """Track the measured pseudo angles and latch them once the hub has slowed down."""
        self._last_theta = np.array(state.theta_pseudo, dtype=float)
        self._last_q = np.array(state.q_BN, dtype=float)
        if (
            self.angle_reference == "hold"
            and self._latched_theta is None
            and _max_abs(state.omega_BN_B) < self.hold_rate_threshold
        ):
            self._latched_theta = self._last_theta.copy()
            self._latched_q = self._last_q.copy()
            self._latch_time = float(state.t)

    def reference(self, t: float) -> Reference:
        """Zero rates and acceleration; theta_R latched, following, or NaN (see class doc)."""
        if self.angle_reference == "none":
            theta, q, phase = np.full(3, np.nan), self._last_q.copy(), "detumbling"
        elif self._latched_theta is None:
            theta, q, phase = self._last_theta.copy(), self._last_q.copy(), "detumbling"
        else:
            theta, q, phase = self._latched_theta.copy(), self._latched_q.copy(), "attitude_hold"
        return Reference(
            t=float(t), omega_RN_R=np.zeros(3), theta_R=theta, q_RN=q,
            omega_dot_RN_R=np.zeros(3), phase=phase,
        )


class ReorientationGuidance:
    """Constant commanded pseudo Euler angles with zero reference rate and acceleration.

    The reference quaternion is ``q0_BN ⊗ exp(theta_cmd - theta0)``: the attitude reached by an
    eigenaxis rotation from the initial attitude. It is the true attitude that the pseudo-angle
    command stands for only when the hub rotates about a fixed body axis (pseudo angles are an
    integral of rates, not an attitude parameterisation); controllers act on the pseudo angles.

    Args:
        commanded_theta: commanded pseudo Euler angles, rad.
        q0_BN, theta0: the hub's attitude and pseudo angles at the start.
    """

    state_independent = True  # a constant command

    phase_label = "reorientation"

    def __init__(
        self,
        commanded_theta: np.ndarray,
        q0_BN: np.ndarray | None = None,
        theta0: np.ndarray | None = None,
    ) -> None:
        self.commanded_theta = _vector3(commanded_theta, "commanded_theta")
        q0 = quat_normalise(identity_quaternion() if q0_BN is None else np.asarray(q0_BN, float))
        delta = self.commanded_theta - _vector3(theta0, "theta0")
        self.q_RN = quat_multiply(q0, quat_from_rotation_vector(delta))

    def prepare(self, until_s: float) -> None:
        """Nothing to compute ahead: the command is constant."""

    def observe(self, state: HubState) -> None:
        """The commanded attitude does not depend on the hub."""

    def reset(self) -> None:
        """Nothing to forget: the command is constant."""

    def _phase(self) -> str:
        return self.phase_label

    def reference(self, t: float) -> Reference:
        """The constant command."""
        return Reference(
            t=float(t), omega_RN_R=np.zeros(3), theta_R=self.commanded_theta.copy(),
            q_RN=self.q_RN.copy(), omega_dot_RN_R=np.zeros(3), phase=self._phase(),
        )


#: Where the commanded rotation of a detumbling_reorientation starts: where braking ended, or the
#: absolute command from t = 0 (the angles integrated while braking unwound).
REORIENTATION_ORIGINS = ("braked", "initial")


class DetumblingReorientationGuidance(ReorientationGuidance):
    """Rates to zero, then the commanded rotation.

    The phase reads ``detumbling`` until the measured rates first fall below
    ``phase_rate_threshold`` (per-axis maximum, rad/s), then ``reorientation``. Braking first is the
    controller's job (rate mode of the mode switch, or a full-state law from the start). The
    reference rates and acceleration are zero throughout.

    ``origin="braked"`` (the default): until the rates are small, the angle and attitude reference
    follow the measured ones (any angle error is zero, so a full-state law only brakes); at that
    first slow observation the hub's pseudo angles theta_L and attitude q_L are latched and the
    command is the rotation delta = theta_cmd - theta0 from there: theta_R = theta_L + delta,
    q_R = q_L ⊗ exp(delta). With theta_cmd = theta0 the hub holds where it stopped. After minutes of
    tumbling the pseudo angles have grown by radians; they are not unwound.

    ``origin="initial"``: the paper's reading, the constant command theta_R = theta_cmd and
    q_R = q0 ⊗ exp(theta_cmd - theta0) from the start; a full-state law then turns the hub back
    through every angle it integrated while braking (docs/control.md: the cycling it causes).
    """

    state_independent = False  # the phase (and, from the braked attitude, the command) follow the observed state

    def __init__(
        self,
        commanded_theta: np.ndarray,
        q0_BN: np.ndarray | None = None,
        theta0: np.ndarray | None = None,
        phase_rate_threshold: float = np.deg2rad(0.5),
        origin: str = "braked",
    ) -> None:
        super().__init__(commanded_theta, q0_BN, theta0)
        if not (np.isfinite(phase_rate_threshold) and phase_rate_threshold > 0.0):
            raise GuidanceError(f"phase_rate_threshold must be a positive rate in rad/s; got {phase_rate_threshold!r}")
        if origin not in REORIENTATION_ORIGINS:
            raise GuidanceError(f"origin must be one of {', '.join(REORIENTATION_ORIGINS)}; got {origin!r}")
        self.phase_rate_threshold = float(phase_rate_threshold)
        self.origin = origin
        self.rotation = self.commanded_theta - _vector3(theta0, "theta0")
        self.reset()

    def reset(self) -> None:
        """Back to the detumbling phase; the latched attitude forgotten."""
        self._detumbled = False
        self._last_theta = self.commanded_theta - self.rotation  # theta0 until a state is observed
        self._last_q = quat_multiply(self.q_RN, quat_from_rotation_vector(-self.rotation))  # q0
        self._theta_R = self.commanded_theta.copy()
        self._q_R = self.q_RN.copy()
        self.latch_time: float | None = None

    def observe(self, state: HubState) -> None:
        """Follow the measured state until it is slow; then switch the phase (and latch the start)."""
        if self._detumbled:
            return
        self._last_theta = np.array(state.theta_pseudo, dtype=float)
        self._last_q = np.array(state.q_BN, dtype=float)
        if _max_abs(state.omega_BN_B) < self.phase_rate_threshold:
            self._detumbled = True
            self.latch_time = float(state.t)
            if self.origin == "braked":
                self._theta_R = self._last_theta + self.rotation
                self._q_R = quat_multiply(quat_normalise(self._last_q), quat_from_rotation_vector(self.rotation))

    def _phase(self) -> str:
        return "reorientation" if self._detumbled else "detumbling"

    def reference(self, t: float) -> Reference:
        """Zero rates; the angle reference as the class doc says for ``origin``."""
        if self.origin == "braked" and not self._detumbled:
            theta, q = self._last_theta.copy(), self._last_q.copy()
        elif self.origin == "braked":
            theta, q = self._theta_R.copy(), self._q_R.copy()
        else:
            theta, q = self.commanded_theta.copy(), self.q_RN.copy()
        return Reference(t=float(t), omega_RN_R=np.zeros(3), theta_R=theta, q_RN=q,
                         omega_dot_RN_R=np.zeros(3), phase=self._phase())
