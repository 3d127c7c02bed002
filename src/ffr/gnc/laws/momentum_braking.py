"""Detumbling of a vehicle with flexible panels: shaped, momentum-steered braking into a rate loop
placed for panel damping (strategy ``momentum_braking``; design in docs/control.md).

The law works on the angular momentum estimate H = J (omega - omega_R) of the rigid vehicle
(J the model inertia tensor, the panels included) and has three parts:

1. **Braking, shaped.** On each body axis i the demand is

       m_i = -sign(H_i) min(T'_i, sqrt(2 a_i |H_i|), omega_r |H_i|),   a_i = T_i / T_r,

   T_i the actuator limit (T'_i: less the damping reserve of part 3), T_r the shaping time (one
   period of the first panel mode). Far from rest the axis brakes at its limit, the corner of
   the torque box that maximises -H . M (d|H|/dt = H_hat . M, so no torque brakes faster at that
   instant). The square-root branch is the switching curve of a torque that falls at the
   constant rate a_i to zero exactly when H_i does (a ramp of T_r: a ramp that lasts one period of
   a mode leaves that mode no residual vibration, its spectrum's first zero being at 1/T_r), and
   the linear branch near rest is the rate loop M = -K_r omega, K_r = J omega_r. The braking
   command falls at most a_i per second, rises at most ``rise_factor`` a_i (16: in T_r / 16) and,
   reversing, falls to zero at 2 a_i (in T_r / 2) and then rises. **The end** of the braking
   on the two braking axes (``zero_vibration_ending``, once the time to go is below T_r) is not
   the one-period ramp but two steps down, T -> u_d -> 0, half a ring period apart (the
   zero-vibration shaper): it costs about T_r / 4 + T_r / 32 of braking at the limit instead of
   T_r / 2 and leaves the panel as still. Where the gyroscopic turn carries H_i
   through zero (H crossing an axis in the body), the braking axes take the sign of H_i predicted
   3 T_r / 8 ahead by that turn, so the reversal's torque passes zero T_r / 8 after the crossing:
   with H_hat_i growing linearly through the crossing, a fall over A = T_r / 2 and a fast rise,
   the braking lost is (A - d)^2 / 2 + d^2 / 2 + d A / 2 - A^2 / 3 (times T |d H_hat_i / dt|) for
   a zero d after the crossing, least at d = A / 4 (on the stack 0.15 s sooner than d = 0).
   T_r starts at the design period 1 / f_p and becomes the period at which the panel is measured
   to ring on the hub (``RingPeriodEstimator``, the residual of part 3; kept through the ending),
   so the ending leaves the panel still even when its frequency is off the design (sinc(0.8) =
   23 % of the braking's deflection is left by a design-period ramp on a panel 20 % softer).
2. **Momentum steering through the axis of least inertia** (s; y on the stack). With the two
   other axes (a, b) at their limits, each one's time to go |H_i| / T_i falls at 1 s/s, and the
   axis that finishes first leaves the other to brake alone. A small H_s makes H precess about s
   in the body (the gyroscopic term G(H) = -(J^-1 H) x H is affine in H_s for a diagonal J): the
   angle psi = atan2(H_b / T_b, H_a / T_a) obeys d psi/dt = c0 + c1 H_s, and the law commands the
   H_s that turns psi onto a diagonal of the (a, b) face, where both axes need the same time
   (``steering_momentum``). Axis s brakes H_s - H_s* with the law of part 1. The bound
   |H| / ||T||_2 (``ffr.loop.momentum_bound``) needs H on a diagonal of the box; the face
   diagonal gives |H_ab| / sqrt(T_a^2 + T_b^2), and that is the bound there: the torque about s
   cannot change the invariant Q = H^T (I / J_s - J^-1) H, the (a, b) momentum, so no law does
   better (``invariant_time_bound``). The steering therefore only has to get H onto the diagonal
   quickly: the initial H_s (1667 N m s on the stack) turns psi by about 60 deg whatever the
   torque, so the law lets it carry H on to the next diagonal at up to ``steer_rate_limit``
   (0.06 rad/s) rather than holding it back, on the stopping curve of the whole y authority with
   the angle to go counted half a shaping time ahead (the shaped y torque reverses that late):
   the faster H passes the braking axis (psi = 90 deg, braked at 1/sqrt(2) of the diagonal's
   rate), the less braking the turn costs. Near its target the steering closes on the angle with
   a time constant of ``steer_time_s`` (15 s, two panel periods): the angle is read off the hub
   rates, which carry the panel's ring, and a faster loop answers it (at 5 s, with the panel 20 %
   softer, the y torque hunted at +/-35 N m for 100 s and kept the panel ringing at 30 mm).
3. **Panel damping through the hub rate.** The linear branch's omega_r is the gain of direct rate
   feedback that damps the first panel mode most: for a hub with one flexible mode, pole omega_p
   (the panel on the free vehicle) and zero omega_z (the panel clamped at its root), the loop
   s^3 + g s^2 + omega_p^2 s + g omega_z^2 = 0 (g = K_r / J) damps it most, by about
   (omega_p - omega_z) / (2 omega_z), at g = omega_p sqrt(omega_p / omega_z)
   (``panel_damping_bandwidth``). While braking saturates that loop, the same gain acts on the
   hub rate that a rigid-body model of the vehicle (driven by the applied torque, pulled to the
   measurement at ``observer_bandwidth``, below the panel) does not explain (``panel_rate``; the
   model includes the panel's quasi-static lag under a braking ramp, ``panel_lag``, so that a
   ramp is not taken for ringing). The braking leaves it no room by default (``reserve_factor``
   0): the half of the damping torque that would add to a braking at the limit is clipped, which
   costs the braking nothing, while a reserve is braking given up whether the damping uses it
   or not (on the stack: a reserve of a quarter of the damping envelope settled 0.9 s later).
   **Where the damping is cheap** (``damping_scale``): a damping torque d on a braking axis i
   costs the braking d H_hat_i (d|H|/dt = H_hat . M), and what it does to the panel does not
   depend on H. Where H crosses axis i in the body, that axis brakes little, so its gain rises as
   1 / share_i, share_i = sqrt(2) |H_i| / |H_ab| (1 on a diagonal of the braking face), up to
   1 + ``free_axis_boost`` (3) times: on the stack the x axis takes out most of the ring the
   start leaves while H crosses it, and the nominal detumble settles 1.9 s sooner.

Parts 1 and 3 act per body axis; part 2 assumes principal body axes (the stack's Eq. 20 tensor is
diagonal) and is skipped when the steering sensitivity vanishes.
"""

from __future__ import annotations

import math

import numpy as np

from ffr.errors import ControlLawError
from ffr.geometry.attitude import cross3
from ffr.gnc.guidance import Reference
from ffr.gnc.laws.pd import gain_vector, model_inertia_matrix
from ffr.plant.interface import HubState


def panel_damping_bandwidth(panel_hz: float, clamped_hz: float) -> float:
    """Rate-loop bandwidth g = K_r / J (rad/s) that damps a panel mode most, and only that.

    For direct rate feedback M = -K_r omega on a hub carrying one flexible mode, with omega_p
    the mode's frequency on the free vehicle (the pole of torque -> hub rate) and omega_z the
    panel's frequency with its root clamped (the zero), the characteristic polynomial is
    s (s^3 + g s^2 + omega_p^2 s + g omega_z^2); the flexible pair's damping is largest,
    about (omega_p - omega_z) / (2 omega_z), at g = omega_p sqrt(omega_p / omega_z)
    (Preumont, Vibration Control of Active Structures, the collocated root locus).

    Raises:
        ControlLawError: unless 0 < clamped_hz < panel_hz (a hub-attached panel rings faster
            than the same panel clamped).
    """
    if not (math.isfinite(panel_hz) and math.isfinite(clamped_hz) and 0.0 < clamped_hz < panel_hz):
        raise ControlLawError(
            f"panel frequencies must satisfy 0 < clamped ({clamped_hz!r} Hz) < free ({panel_hz!r} Hz)")
    wp, wz = 2.0 * math.pi * panel_hz, 2.0 * math.pi * clamped_hz
    return wp * math.sqrt(wp / wz)


def panel_mode_damping(bandwidth: float, panel_hz: float, clamped_hz: float) -> float:
    """Damping ratio of the panel pair under rate feedback of bandwidth g (roots of the cubic above)."""
    wp, wz = 2.0 * math.pi * panel_hz, 2.0 * math.pi * clamped_hz
    roots = np.roots([1.0, bandwidth, wp**2, bandwidth * wz**2])
    pair = roots[np.argmax(np.abs(roots.imag))]
    return float(-pair.real / abs(pair))


def _wrap(angle: float) -> float:
    """The angle in (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


def _at_least(name: str, value: float, low: float, unit: str = "") -> float:
    """`value` as a float; ControlLawError naming `name` unless it is finite and >= `low`."""
    if not (math.isfinite(value) and value >= low):
        raise ControlLawError(f"{name} must be a finite number >= {low:g}{unit}; got {value!r}")
    return float(value)


def _signed_ramp_law(value: np.ndarray, limit: np.ndarray, slew: np.ndarray, bandwidth: float) -> np.ndarray:
    """-sign(x) min(T, sqrt(2 a |x|), omega_r |x|) per axis (x a momentum in N m s)."""
    mag = np.abs(value)
    demand = np.minimum(np.minimum(limit, np.sqrt(2.0 * slew * mag)), bandwidth * mag)
    return -np.sign(value) * demand


class RingPeriodEstimator:
    """The period at which the panel rings on the hub, measured from the hub-rate residual (s).

    The residual of the rigid-body observer (``MomentumBrakingController.panel_rate``) on each
    braking axis is low-passed at 1.5 rad/s (above the panel; it takes out the sensor noise) and
    its zero crossings are timed in both directions, an upward crossing counting only after the
    signal has been below -arm_level and a downward one only after it has been above +arm_level
    (hysteresis: noise and bias make no crossings). A period is the time from a counted crossing
    back to the last one of the same direction (an offset moves upward and downward crossings
    apart, not two of one kind), so each ring period gives two on each axis: a ring that the
    damping takes out within a few periods is still measured. A period is kept when it lies within
    [0.6, 1.6] times the design period; the estimate is the median of the last five kept periods
    of both axes, once three are kept (None before). It is what the panel does in the closed loop
    (the damping pulls it from the free towards the clamped frequency), so the shaping matches the
    ringing the braking has to leave still, whatever the panel's stiffness (a one-period ramp
    leaves sinc(f T_r) of the step's vibration: 23 % with the panel 20 % softer than the design and
    T_r the design period, 0 with T_r its period).
    """

    def __init__(self, design_period_s: float, control_dt: float, axes: tuple[int, ...],
                 lowpass_rad_s: float = 1.5, arm_level_rad_s: float = 6e-5) -> None:
        self.design_period_s = float(design_period_s)
        self.control_dt = float(control_dt)
        self.axes = tuple(axes)
        self.gain = min(1.0, self.control_dt * float(lowpass_rad_s))
        self.arm_level = float(arm_level_rad_s)
        self.t = 0.0
        n = len(self.axes)
        self.filtered = np.zeros(n)
        # per axis and direction (column 0 upward, 1 downward)
        self.armed = np.zeros((n, 2), dtype=bool)
        self.last_crossing = np.full((n, 2), np.nan)
        self.periods: list[float] = []

    def update(self, residual: np.ndarray) -> float | None:
        """Feed one tick of the residual (rad/s, body axes); the estimate in s, or None."""
        self.t += self.control_dt
        value = np.asarray(residual, dtype=float)[list(self.axes)]
        self.filtered += self.gain * (value - self.filtered)
        self.armed[:, 0] |= self.filtered < -self.arm_level
        self.armed[:, 1] |= self.filtered > self.arm_level
        crossing = self.armed & np.stack([self.filtered > 0.0, self.filtered < 0.0], axis=1)
        for k, d in zip(*np.nonzero(crossing)):
            if math.isfinite(self.last_crossing[k, d]):
                period = self.t - self.last_crossing[k, d]
                if 0.6 * self.design_period_s <= period <= 1.6 * self.design_period_s:
                    self.periods.append(period)
                    del self.periods[:-5]
            self.last_crossing[k, d] = self.t
            self.armed[k, d] = False
        if len(self.periods) < 3:
            return None
        return float(np.median(self.periods))


class MomentumBrakingController:
    """Shaped, momentum-steered braking with a panel-damping rate loop (module docstring).

    Args:
        model_inertia: the vehicle's inertia tensor J (3 or 3x3), kg m^2.
        torque_limit: per-axis actuator limit T (scalar or 3), N m, finite.
        shaping_time_s: T_r, one period of the first panel mode, s.
        rate_bandwidth: omega_r of the terminal rate loop, rad/s.
        control_dt: the control period, s (the slew limit per tick is a dt).
        steering: steer the momentum through the axis of least inertia (default True).
        steer_time_s: time constant of the steering near its target, s (default 15: module
            docstring, part 2).
        steer_rate_limit: largest precession rate the steering commands, rad/s.
        shape_steering_axis: slew-limit the steering axis's torque too (default True; on the stack
            that torque twists the panel and hardly bends it, the option leaves it unshaped).
        damping_reserve: largest share of the limit the braking leaves to the panel damping.
        observer_bandwidth: rad/s (default omega_r / 4).
        rise_factor: the braking torque rises at most this many times a_i (>= 1; default 16: 0 to T
            in T_r / 16, 0.93 s on the stack). The rise leaves sinc(1 / rise_factor) of the step's
            deflection ringing, 0.99 at 16, 0.97 at 8 and 0.90 at 4, so a slower rise buys the first
            mode little and costs T_r / (2 rise_factor) of braking; the damping takes out what it
            leaves (on the stack 8 settled 0.7-0.9 s later nominally, 12 0.3 s later, 14 to 20 within 0.1 s).
        corner_target: while steering, brake towards the corner of the target diagonal rather than
            with the present sign of H (default False: measured slower on the stack).
        prediction_horizon: the braking axes take the sign of H predicted this many shaping times
            ahead by the gyroscopic term alone (default 0.375: the reversal's torque passes zero
            T_r / 8 after the crossing, module docstring part 1; 0.5 at the crossing; 0 brakes with
            the present sign).
        reversal_factor: a braking torque that changes sign falls to zero at this many times a_i
            (default 2: in half a shaping time), and then rises at ``rise_factor`` a_i.
        reserve_factor: the braking leaves this many times the damping envelope to the damping
            (default 0: none, module docstring part 3; at most damping_reserve of the limit).
        adapt_shaping: measure the panel's ringing period on the hub rate (``RingPeriodEstimator``)
            and shape with it once three periods are measured (default True).
        panel_lag_s2: kappa / omega_c^2 (s^2), the panel's quasi-static share of the hub rate
            (``panel_lag``): a braking torque changing at dM/dt moves the hub rate of a braking axis
            by panel_lag dM/dt / J_i beside the rigid body's (0: a rigid vehicle).
        steer_margin: share of the steering authority the stopping curve of the turn uses (0, 1]
            (default 1; ``steering_momentum``).
        steer_lag: the steering counts the angle to go from this many shaping times ahead (default
            0.5: the shaped steering torque reverses in one shaping time).
        ending: "zero_vibration" (default: two half steps half a ring period apart) or "ramp"
            (the square-root branch to rest, one ramp of T_r).
        ending_damping: the ring's damping ratio in the closed loop, which sets the zero-vibration
            step sizes (``design_momentum_braking`` passes ``panel_mode_damping``; default 0).
        free_axis_boost: the damping gain on a braking axis rises as 1 / share up to 1 + this many
            times (``damping_scale``; default 2; 0: the same gain everywhere).
    """

    mode = "rate"

    def __init__(self, model_inertia: np.ndarray, torque_limit: float | np.ndarray, shaping_time_s: float,
                 rate_bandwidth: float, control_dt: float, steering: bool = True, steer_time_s: float = 15.0,
                 steer_rate_limit: float = 0.06, shape_steering_axis: bool = True, damping_reserve: float = 0.3,
                 observer_bandwidth: float | None = None, rise_factor: float = 16.0,
                 corner_target: bool = False, prediction_horizon: float = 0.375, reversal_factor: float = 2.0,
                 reserve_factor: float = 0.0, adapt_shaping: bool = True, panel_lag_s2: float = 0.0,
                 steer_margin: float = 1.0, steer_lag: float = 0.5, ending: str = "zero_vibration", ending_damping: float = 0.0,
                 free_axis_boost: float = 2.0) -> None:
        self.model_inertia = model_inertia_matrix(model_inertia)
        self.inverse_inertia = np.linalg.inv(self.model_inertia)
        self.torque_limit = gain_vector(torque_limit, "torque_limit")
        for name, value in (("shaping_time_s", shaping_time_s), ("rate_bandwidth", rate_bandwidth),
                            ("control_dt", control_dt), ("steer_time_s", steer_time_s),
                            ("steer_rate_limit", steer_rate_limit)):
            if not (math.isfinite(value) and value > 0.0):
                raise ControlLawError(f"{name} must be a finite positive number; got {value!r}")
        self.shaping_time_s = float(shaping_time_s)
        self.rate_bandwidth = float(rate_bandwidth)
        self.control_dt = float(control_dt)
        self.slew = self.torque_limit / self.shaping_time_s          # a_i, N m/s
        self.steering = bool(steering)
        if not (0.0 <= damping_reserve < 1.0):
            raise ControlLawError(f"damping_reserve must be in [0, 1); got {damping_reserve!r}")
        self.damping_reserve = float(damping_reserve)
        # the rigid-body observer follows the measurement well below the panel mode (a quarter of
        # the rate-loop bandwidth, which sits near the panel frequency), so its residual is the panel's
        self.observer_bandwidth = float(observer_bandwidth) if observer_bandwidth else 0.25 * self.rate_bandwidth
        self.damping_gain = np.diag(self.model_inertia) * self.rate_bandwidth
        self.free_axis_boost = _at_least("free_axis_boost", free_axis_boost, 0.0)
        self.rise_factor = _at_least("rise_factor", rise_factor, 1.0)
        self.corner_target = bool(corner_target)
        self.shape_steering_axis = bool(shape_steering_axis)
        self.steer_time_s = float(steer_time_s)
        self.steer_rate_limit = float(steer_rate_limit)
        if not (0.0 < steer_margin <= 1.0):
            raise ControlLawError(f"steer_margin must be in (0, 1]; got {steer_margin!r}")
        self.steer_margin = float(steer_margin)
        self.steer_lag = _at_least("steer_lag", steer_lag, 0.0)
        if ending not in ENDINGS:
            raise ControlLawError(f"ending must be one of {', '.join(ENDINGS)}; got {ending!r}")
        self.ending = ending
        if not (0.0 <= ending_damping < 1.0):
            raise ControlLawError(f"ending_damping must be in [0, 1); got {ending_damping!r}")
        self.ending_damping = float(ending_damping)
        # the zero-vibration shaper's K (its second step is K / (1 + K) of the limit)
        self.ending_k = math.exp(-self.ending_damping * math.pi / math.sqrt(1.0 - self.ending_damping * self.ending_damping))
        self.prediction_horizon = _at_least("prediction_horizon", prediction_horizon, 0.0)
        self.reversal_factor = _at_least("reversal_factor", reversal_factor, 1.0)
        self.reserve_factor = _at_least("reserve_factor", reserve_factor, 0.0)
        self.design_shaping_time_s = float(shaping_time_s)
        self.adapt_shaping = bool(adapt_shaping)
        self.panel_lag_s2 = _at_least("panel_lag_s2", panel_lag_s2, 0.0, " (s^2)")
        diag = np.diag(self.model_inertia)
        self.steer_axis = int(np.argmin(diag))
        self.brake_axes = tuple(int(i) for i in np.argsort(diag)[1:])
        self.reset()

    def reset(self) -> None:
        """Start from zero applied torque (the first ramp starts at the first tick)."""
        self.torque_previous_B = np.zeros(3)
        self.brake_previous_B = np.zeros(3)
        self.damping_envelope = np.zeros(3)
        self.omega_model: np.ndarray | None = None
        self.steer_momentum = 0.0
        self.target_angle: float | None = None
        self.steer_fade = 0.0
        self.shaping_time_s = self.design_shaping_time_s
        self.slew = self.torque_limit / self.shaping_time_s
        self.ring = RingPeriodEstimator(self.design_shaping_time_s, self.control_dt, self.brake_axes)
        self.brake_rate_B = np.zeros(3)
        self.time_to_go = math.inf

    def record_applied(self, torque_applied_B: np.ndarray) -> None:
        """The torque the plant holds over the next period: the start of the next slew step."""
        torque = np.asarray(torque_applied_B, dtype=float)
        if torque.shape != (3,) or not np.all(np.isfinite(torque)):
            raise ControlLawError(f"torque_applied_B must be a finite 3-vector in N m; got {torque_applied_B!r}")
        self.torque_previous_B = torque.copy()

    def momentum(self, state: HubState, ref: Reference) -> np.ndarray:
        """H = J (omega - omega_R), N m s, body axes (the rigid vehicle's momentum relative to the reference)."""
        return self.model_inertia @ (state.omega_BN_B - ref.omega_RN_R)

    def precession(self, h: np.ndarray) -> tuple[float, float, float]:
        """(psi, c0, c1): the angle of H in the braking face and d psi/dt = c0 + c1 H_s.

        psi = atan2(H_b / T_b, H_a / T_a), so the face diagonals, where both braking axes need
        the same time, are at pi/4 + k pi/2. c1 is the precession per unit H_s from the
        gyroscopic term G(H) = -(J^-1 H) x H (affine in H_s for a diagonal J), c0 the turn that
        the last applied torque gives (the corner torque turns H away from a diagonal).
        """
        a, b = self.brake_axes
        s = self.steer_axis
        ta, tb = self.torque_limit[a], self.torque_limit[b]
        ua, ub = h[a] / ta, h[b] / tb
        norm2 = ua * ua + ub * ub
        if norm2 <= 0.0:
            return 0.0, 0.0, 0.0
        e_s = np.zeros(3)
        e_s[s] = 1.0
        h_perp = h.copy()
        h_perp[s] = 0.0
        d_gyro = -(cross3(self.inverse_inertia @ e_s, h_perp) + cross3(self.inverse_inertia @ h_perp, e_s))
        c1 = (ua * d_gyro[b] / tb - ub * d_gyro[a] / ta) / norm2
        m = self.torque_previous_B
        c0 = (ua * m[b] / tb - ub * m[a] / ta) / norm2
        return math.atan2(ub, ua), float(c0), float(c1)

    def steering_momentum(self, h: np.ndarray) -> float:
        """H_s* (N m s) that turns H onto a diagonal of the braking face (module docstring, part 2).

        The target diagonal is the one nearest to where the precession would stop if H_s were
        braked at the full torque now (psi + p |p| / (2 |c1| T_s), p = c1 H_s the precession
        rate), kept until that stopping angle is more than 50 deg from it (hysteresis). The
        precession rate commanded is the stopping curve towards it, sqrt(2 m |c1| T_s |e|)
        (m = ``steer_margin`` of the authority, 1 by default), at most |e| / steer_time_s and
        steer_rate_limit, with e the angle to go counted from where H will be ``steer_lag``
        shaping times ahead at the present rate (the steering torque is shaped: a reversal at
        reversal_factor a takes 2 T_r / reversal_factor, 0.5 T_r late on average with the defaults).
        Before (half the authority, no lag) the turn was decelerated from the start: on the stack
        H crossed the x-y plane (psi = 90 deg, where the face is braked at 1/sqrt(2) of the rate on
        the diagonal) at 2.0 deg/s 17.2 s in, now at 2.55 deg/s 14.5 s in.
        """
        a, b = self.brake_axes
        s = self.steer_axis
        t_a, t_b = abs(h[a]) / self.torque_limit[a], abs(h[b]) / self.torque_limit[b]
        # time to go with H on the face diagonal; steering fades out over the last two ramps
        t_diag = math.hypot(t_a, t_b) / math.sqrt(2.0)
        self.time_to_go = t_diag
        fade = min(1.0, max(0.0, t_diag / self.shaping_time_s - 1.0))
        self.steer_fade = fade if self.steering else 0.0
        if not self.steering or fade == 0.0:
            self.target_angle = None
            return 0.0
        psi, c0, c1 = self.precession(h)
        authority = abs(c1) * self.torque_limit[s]            # rad/s^2 of precession at full H_s torque
        if authority < 1e-9:
            return 0.0
        rate = c1 * h[s]
        stop = psi + rate * abs(rate) / (2.0 * authority)
        nearest = math.pi / 4.0 + (math.pi / 2.0) * math.floor((stop - math.pi / 4.0) / (math.pi / 2.0) + 0.5)
        if self.target_angle is None or abs(_wrap(stop - self.target_angle)) > math.radians(50.0):
            self.target_angle = nearest
        # the angle to go counted from where H will be when the steering torque has reversed: a
        # reversal at reversal_factor a takes 2 T_r / reversal_factor, on average half of it late
        error = _wrap(self.target_angle - psi) - (rate + c0) * self.steer_lag * self.shaping_time_s
        wanted = math.copysign(min(math.sqrt(2.0 * self.steer_margin * authority * abs(error)), abs(error) / self.steer_time_s,
                                   self.steer_rate_limit), error)
        limit = self.model_inertia[s, s] * self.steer_rate_limit * 2.0
        return fade * float(np.clip((wanted - c0) / c1, -limit, limit))

    def damping_scale(self, h: np.ndarray) -> np.ndarray:
        """Factor on the damping gain per axis: 1 / share_i on a braking axis, within [1, 1 + free_axis_boost].

        share_i = sqrt(2) |H_i| / |H_ab| is 1 with H on a diagonal of the braking face and 0 where H
        crosses axis i. A damping torque d on axis i changes d|H|/dt = H_hat . M by d H_hat_i,
        while what it does to the panel does not depend on H, so near a crossing the same braking
        given up buys 1 / share_i times the damping it buys on the diagonal (module docstring,
        part 3). The steering axis keeps factor 1.
        """
        scale = np.ones(3)
        axes = list(self.brake_axes)
        norm = float(np.linalg.norm(h[axes]))
        if self.free_axis_boost > 0.0 and norm > 0.0:
            share = math.sqrt(2.0) * np.abs(h[axes]) / norm
            scale[axes] = np.clip(1.0 / np.maximum(share, 1e-12), 1.0, 1.0 + self.free_axis_boost)
        return scale

    def panel_rate(self, state: HubState) -> np.ndarray:
        """The hub rate not explained by the rigid vehicle (rad/s): the panel's share.

        A rigid-body model of the vehicle, driven by the applied torque and pulled towards the
        measured rate at ``observer_bandwidth`` (well below the panel mode), follows the slow
        braking; the measured rate minus its prediction is the oscillation the panels put on the hub.
        The prediction includes the panel's quasi-static lag on the braking axes (``panel_lag``),
        so that a braking ramp is not taken for a ringing panel.
        """
        omega = state.omega_BN_B
        if self.omega_model is None:
            self.omega_model = omega.copy()
        j = self.model_inertia
        w = self.omega_model
        predicted = w + self.control_dt * (self.inverse_inertia @ (self.torque_previous_B - cross3(w, j @ w)))
        residual = omega - (predicted + self.panel_lag())
        self.omega_model = predicted + self.control_dt * self.observer_bandwidth * residual
        return residual

    def panel_lag(self) -> np.ndarray:
        """The hub rate (rad/s) that the panel's quasi-static deflection adds while the braking ramps.

        For a hub of inertia J carrying one panel mode (modal coupling L, clamped frequency omega_c,
        kappa = L^2 / J = 1 - omega_c^2 / omega_p^2), a slowly varying torque holds the mode at
        q = -L omega_dot / omega_c^2, so the hub carries J omega = H + kappa (dM/dt) / omega_c^2:
        a ramp of the braking torque shifts the hub rate by panel_lag_s2 (dM/dt) / J_i, here
        scaled to the measured ringing period (omega_c^2 goes as its inverse square). On the stack
        (kappa = 0.166, omega_c = 0.384 rad/s) a 50 N m ramp over one period shifts the x rate by
        2.9e-5 rad/s, which the damping would otherwise answer with 1.7 N m against the ramp.
        """
        scale = (self.shaping_time_s / self.design_shaping_time_s) ** 2
        lag = np.zeros(3)
        axes = list(self.brake_axes)
        lag[axes] = self.panel_lag_s2 * scale * self.brake_rate_B[axes] / np.diag(self.model_inertia)[axes]
        return lag

    def zero_vibration_ending(self, value: np.ndarray, limit: np.ndarray,
                              previous: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(signed demand, fall slope in N m/s) on the braking axes at the end of the braking.

        The braking ends in two steps down, T -> u_d and u_d -> 0, whose starts are half a ring
        period T_r / 2 apart, each a ramp of tau = T_r / rise_factor (the fastest change the law
        makes anywhere, its rise). Two steps half a period apart cancel each other's vibration of
        the mode (the zero-vibration shaper, Singer and Seering 1990: its spectrum is zero at 1/T_r
        for any common step shape), with u_d = T K / (1 + K), K = exp(-zeta pi / sqrt(1 - zeta^2)),
        zeta = ``ending_damping`` the ring's closed-loop damping. Against one ramp of T_r to zero
        (the square-root branch of part 1, which costs T_r / 2 of braking at the limit) the two
        steps cost about T_r / 4 + tau / 2. The switching is on the momentum to go: the last ramp
        starts at x_B = u_d tau / 2, the first at x_A = x_B + u_d (T_r / 2 - tau) + (T + u_d) tau / 2,
        so that with H braked at these levels the second step starts T_r / 2 after the first.
        Below x_B the demand is min(sqrt(2 (u_d / tau) |x|), omega_r |x|): the last ramp, then the
        rate loop.
        """
        t_r = self.shaping_time_s
        tau = t_r / self.rise_factor
        dwell = limit * self.ending_k / (1.0 + self.ending_k)
        x_b = dwell * tau / 2.0
        x_a = x_b + dwell * (t_r / 2.0 - tau) + (limit + dwell) * tau / 2.0
        mag = np.abs(value)
        last = np.minimum(np.sqrt(2.0 * dwell / tau * mag), self.rate_bandwidth * mag)
        level = np.where(mag > x_a, limit, np.where(mag > x_b, dwell, np.minimum(last, dwell)))
        slope = np.where(previous > dwell * (1.0 + 1e-9), (limit - dwell) / tau, dwell / tau)
        return -np.sign(value) * level, slope

    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray:
        """Commanded body torque, N m: the slew-limited braking demand plus the panel damping, within T."""
        h = self.momentum(state, ref)
        self.steer_momentum = self.steering_momentum(h)
        # the braking axes brake the momentum they will have 3/8 of a shaping time from now (the
        # gyroscopic turn alone): where H crosses an axis the reversal's torque then passes zero
        # an eighth of a shaping time after the crossing, where it loses the least braking
        error = h + self.prediction_horizon * self.shaping_time_s * (-cross3(self.inverse_inertia @ h, h))
        error[self.steer_axis] = h[self.steer_axis] - self.steer_momentum
        residual = self.panel_rate(state)
        damping = -self.damping_gain * self.damping_scale(h) * residual
        if self.adapt_shaping:
            period = self.ring.update(residual)
            # measured while braking, kept through the ending (what rings after it is the rate loop's)
            if period is not None and self.time_to_go > self.shaping_time_s:
                self.shaping_time_s = period
                self.slew = self.torque_limit / period
        # the braking leaves room for the damping torque: reserve_factor times its envelope (peak
        # hold decaying over one shaping time), at most damping_reserve of the limit, so a ringing
        # panel is damped at once and a quiet one costs the braking nothing
        decay = math.exp(-self.control_dt / self.shaping_time_s)
        self.damping_envelope = np.maximum(np.abs(damping), self.damping_envelope * decay)
        brake_limit = self.torque_limit - np.minimum(self.damping_reserve * self.torque_limit,
                                                     self.reserve_factor * self.damping_envelope)
        demand = _signed_ramp_law(error, brake_limit, self.slew, self.rate_bandwidth)
        fall_slope = self.slew.copy()
        if self.ending == "zero_vibration" and self.time_to_go <= self.shaping_time_s:
            # the end of the braking (the steering has faded): two half steps half a ring period apart
            axes = list(self.brake_axes)
            level, slope = self.zero_vibration_ending(error[axes], brake_limit[axes], np.abs(self.brake_previous_B[axes]))
            demand[axes] = level
            fall_slope[axes] = slope
        if self.corner_target and self.target_angle is not None and self.steer_fade > 0.0:
            # while steering, brake towards the corner of the target diagonal: the precession
            # carries H there, and a braking axis that followed the present sign of its H would
            # have to reverse (a 2 T ramp) after the turn
            a, b = self.brake_axes
            corner = {a: math.cos(self.target_angle), b: math.sin(self.target_angle)}
            for i, c in corner.items():
                demand[i] = ((1.0 - self.steer_fade) * demand[i]
                             - self.steer_fade * brake_limit[i] * math.copysign(1.0, c))
        # slew limits: a torque falls at a = T / T_r (the ramp that leaves the panel still, which the
        # square-root branch follows to rest) and rises rise_factor times faster (the damping takes
        # care of what a faster rise excites, with the whole braking left to do it)
        prev = self.brake_previous_B
        fall = fall_slope * self.control_dt
        rise = self.slew * self.control_dt * self.rise_factor
        rising = np.abs(demand) > np.abs(prev)
        same_sign = np.sign(demand) * np.sign(prev) >= 0.0
        # a reversal (-T to +T) slews at reversal_factor a: with 2, a one-period ramp as well
        up = np.where(same_sign, np.where(rising, rise, fall), self.slew * self.control_dt * self.reversal_factor)
        if not self.shape_steering_axis:
            # the steering axis is the panel's long axis on the stack: its torque twists the panel
            # (torsion at 25.6 Hz) and does not bend it directly
            up[self.steer_axis] = np.inf
        brake = prev + np.clip(demand - prev, -up, up)
        self.brake_rate_B = (brake - prev) / self.control_dt
        self.brake_previous_B = brake
        return np.clip(brake + damping, -self.torque_limit, self.torque_limit)

#: How the braking ends (``MomentumBrakingController.zero_vibration_ending``; "ramp": the square-root branch).
ENDINGS = ("zero_vibration", "ramp")

#: Panel frequencies of the built-in vehicles (Hz): (free, clamped). The stack's first bending modes
#: are at 0.06685 and 0.06704 Hz (`ffr-sim modes stack`, x- and z-bending of Envisat's panel on the
#: free stack); its 14.2 m panel clamped at the root bends at 0.0611 Hz (Euler-Bernoulli,
#: (1.8751^2 / 2 pi) sqrt(E I / (rho A L^4)) with E I = 11 543 N m^2, rho A = 23.8 kg/m).
PANEL_PRESETS: dict[str, tuple[float, float]] = {"stack": (0.0669, 0.0611)}


def design_momentum_braking(inertia: np.ndarray, preset: str, torque_limit: np.ndarray, control_dt: float,
                            panel_hz: float | None, clamped_hz: float | None, rate_bandwidth: float | None,
                            steering: bool) -> tuple[MomentumBrakingController, dict[str, list[float]]]:
    """The law of strategy ``momentum_braking`` and the design it uses (for the run summaries).

    The shaping time is one period of the panel, 1 / panel_hz; the rate-loop bandwidth is
    ``panel_damping_bandwidth(panel_hz, clamped_hz)`` unless ``rate_bandwidth`` is given. The
    frequencies default to ``PANEL_PRESETS[preset]``.

    Raises:
        ParameterError: naming ``controller_node.<key>`` when a frequency is missing (a preset
            without panel data) or the pair is not 0 < clamped < free, or a torque limit is infinite.
    """
    from ffr.errors import ParameterError

    defaults = PANEL_PRESETS.get(preset)
    if panel_hz is None or clamped_hz is None:
        if defaults is None:
            missing = "panel_frequency_hz" if panel_hz is None else "panel_clamped_frequency_hz"
            raise ParameterError(
                f"controller_node.{missing} is required with strategy 'momentum_braking' and gain_preset {preset!r}; "
                f"allowed: the panel's first bending frequency in Hz (free vehicle: `ffr-sim modes`; clamped root: "
                f"the cantilever's), or gain_preset {', '.join(PANEL_PRESETS)}")
        panel_hz = defaults[0] if panel_hz is None else panel_hz
        clamped_hz = defaults[1] if clamped_hz is None else clamped_hz
    if not clamped_hz < panel_hz:
        raise ParameterError(
            f"controller_node.panel_clamped_frequency_hz = {clamped_hz!r} is not allowed; allowed: a frequency below "
            f"panel_frequency_hz = {panel_hz!r} (a panel on a free hub rings faster than the same panel clamped)")
    limits = np.asarray(torque_limit, dtype=float)
    limits = np.full(3, float(limits)) if limits.ndim == 0 else limits
    if not np.all(np.isfinite(limits)):
        raise ParameterError(
            f"controller_node.torque_limit_nm = {limits.tolist()!r} is not allowed with strategy 'momentum_braking'; "
            "allowed: finite limits (the braking law commands the limit and ramps at limit / panel period)")
    bandwidth = panel_damping_bandwidth(panel_hz, clamped_hz) if rate_bandwidth is None else float(rate_bandwidth)
    shaping = 1.0 / panel_hz
    # the panel's quasi-static share of the hub rate: kappa = 1 - (omega_z / omega_p)^2 over omega_z^2
    lag = (1.0 - (clamped_hz / panel_hz) ** 2) / (2.0 * math.pi * clamped_hz) ** 2
    damping = panel_mode_damping(bandwidth, panel_hz, clamped_hz)
    law = MomentumBrakingController(inertia, limits, shaping, bandwidth, control_dt, steering=steering, panel_lag_s2=lag,
                                    ending_damping=damping)
    j = model_inertia_matrix(inertia)
    record = {
        "rate_kr": (np.diag(j) * bandwidth).tolist(),
        "model_inertia_kg_m2": j.reshape(9).tolist(),
        "design_inertia_kg_m2": np.diag(j).tolist(),
        "rate_bandwidth_rad_s": [bandwidth],
        "panel_frequency_hz": [float(panel_hz)],
        "panel_clamped_frequency_hz": [float(clamped_hz)],
        "shaping_time_s": [shaping],
        "panel_damping_ratio": [damping],
        "momentum_steering": [1.0 if steering else 0.0],
    }
    return law, record
