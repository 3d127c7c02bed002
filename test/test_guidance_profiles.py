"""The vehicle-independent guidance profiles: hold, slew (rate and acceleration limited), rate_track.

Tolerances: round-off bounds are a stated number of eps times the quantity's scale (unit
quaternions: 1); a finite-difference bound is ten times its truncation plus round-off estimate;
an integration bound is at most ten times the error measured when it was set (each noted beside
the test). The 1e-12 on the slew's end state is the requirement, met with four orders to spare.
"""

from __future__ import annotations

import numpy as np
import pytest

from ffr.errors import GuidanceError, ParameterError
from ffr.geometry.attitude import (
    quat_conjugate,
    quat_derivative,
    quat_from_rotation_vector,
    quat_multiply,
    quat_normalise,
    rotation_vector,
)
from ffr.gnc.hold import HoldGuidance
from ffr.gnc.rate_track import RateProfile, RateTrackGuidance
from ffr.gnc.slew import SlewGuidance, plan_slew, slew_angle
from ffr.plant.interface import HubState
from ffr.scenario.factory import build_guidance

RNG = np.random.default_rng(20240611)
EPS = float(np.finfo(float).eps)


def _state(t: float, q, theta, omega=(0.0, 0.0, 0.0)) -> HubState:
    return HubState(t=float(t), q_BN=np.asarray(q, float), omega_BN_B=np.asarray(omega, float),
                    omega_dot_BN_B=np.zeros(3), theta_pseudo=np.asarray(theta, float))


def _same_attitude(p: np.ndarray, q: np.ndarray) -> float:
    """Distance of two quaternions up to sign (q and -q are one attitude)."""
    return float(min(np.linalg.norm(p - q), np.linalg.norm(p + q)))


def _angle_between(p: np.ndarray, q: np.ndarray) -> float:
    return float(np.linalg.norm(rotation_vector(quat_multiply(quat_conjugate(p), q))))


# --- hold ------------------------------------------------------------------------------------------

def test_hold_keeps_the_attitude_latched_at_the_first_state():
    """q_R = q_BN(t0), theta_R = theta(t0), zero rate and acceleration at every later time, whatever
    the hub does afterwards; reset goes back to the prior (the scenario's initial attitude)."""
    prior_q = quat_from_rotation_vector([0.0, 0.0, 0.1])
    guidance = HoldGuidance(prior_q, [0.01, 0.02, 0.03])
    np.testing.assert_array_equal(guidance.reference(0.0).q_RN, prior_q)
    q_first = quat_normalise(RNG.normal(size=4))
    guidance.observe(_state(2.0, q_first, [0.3, -0.2, 0.1], omega=[0.05, 0.0, 0.0]))
    guidance.observe(_state(2.01, quat_normalise(RNG.normal(size=4)), [0.4, -0.1, 0.0], omega=[0.1, 0.1, 0.1]))
    for t in (2.0, 2.01, 100.0, 5000.0):
        ref = guidance.reference(t)
        np.testing.assert_array_equal(ref.q_RN, q_first)
        np.testing.assert_array_equal(ref.theta_R, [0.3, -0.2, 0.1])
        np.testing.assert_array_equal(ref.omega_RN_R, np.zeros(3))
        np.testing.assert_array_equal(ref.omega_dot_RN_R, np.zeros(3))
        assert ref.phase == "attitude_hold"
    assert guidance.start_time == 2.0 and not guidance.state_independent
    guidance.reset()
    np.testing.assert_array_equal(guidance.reference(0.0).q_RN, prior_q)
    np.testing.assert_array_equal(guidance.reference(0.0).theta_R, [0.01, 0.02, 0.03])


# --- slew --------------------------------------------------------------------------------------------

def _random_slews(n: int, seed: int = 7):
    """n random slews from a random start at t0 = 1.5 s; every other one is a triangle (alpha below
    omega^2 / (4 pi): the rate limit is out of reach for any angle <= pi)."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        q0 = quat_normalise(rng.normal(size=4))
        target = quat_normalise(rng.normal(size=4))
        rate = np.deg2rad(rng.uniform(20.0, 60.0) if i % 2 else rng.uniform(1.0, 5.0))
        accel = rate**2 / (4 * np.pi) * rng.uniform(0.3, 1.0) if i % 2 else np.deg2rad(rng.uniform(0.1, 2.0))
        theta0 = rng.normal(size=3)
        guidance = SlewGuidance(target, rate, accel)
        guidance.observe(_state(1.5, q0, theta0))
        yield guidance, q0, target, theta0, rate, accel


def test_slew_respects_rate_and_acceleration_limits_at_every_sample():
    """|omega_R| <= rate limit and |omega_dot_R| <= acceleration limit at every 0.02 s sample of 12
    random slews (trapezoids and triangles), also as measured from the finite differences of
    omega_R (h = 1e-4 s). The angle rate phi' is clipped to the limit and phi'' is +/-alpha or 0
    exactly; |e phi'| and |e phi''| exceed them by the rounding of the unit axis only (bound 4 eps
    relative); the difference quotient of the piecewise-linear
    rate is exact up to round-off eps |omega| / h (measured 9.0e-13 rad/s^2 above alpha at worst,
    bound 1e-11)."""
    h = 1e-4
    shapes = set()
    for guidance, *_, rate, accel in _random_slews(12):
        timing = guidance.timing
        shapes.add(timing.coast_time_s > 0.0)
        for t in np.arange(1.5, 1.5 + guidance.duration_s + 1.0, 0.02):
            ref = guidance.reference(float(t))
            assert np.linalg.norm(ref.omega_RN_R) <= rate * (1 + 4 * EPS)
            assert slew_angle(timing, float(t) - 1.5)[1] <= rate
            assert np.linalg.norm(ref.omega_dot_RN_R) <= accel * (1 + 4 * EPS)
            d_omega = (guidance.reference(t + h).omega_RN_R - guidance.reference(t - h).omega_RN_R) / (2 * h)
            assert np.linalg.norm(d_omega) <= accel + 1e-11
    assert shapes == {True, False}  # both profile shapes were exercised


def test_slew_ends_at_the_target_and_holds_it():
    """At T and after, q_R is the commanded attitude (up to sign) to 1e-12; after T the rate is zero
    and the phase attitude_hold; the exponential form q0 ⊗ exp(e Phi) reaches the target too
    (round-off: measured 4.2e-16, bound 1e-12); the pseudo angles end at theta0 + e Phi. At
    t = t0 + T itself, tau = t - t0 rounds to within a few eps of T, so the rate there is
    alpha * 4 eps T at most (measured 4.4e-17, bound 1e-13 rad/s)."""
    for guidance, q0, target, theta0, *_ in _random_slews(30):
        end = 1.5 + guidance.duration_s
        at_end = guidance.reference(end)
        assert _same_attitude(at_end.q_RN, target) <= 1e-12
        assert np.linalg.norm(at_end.omega_RN_R) <= 1e-13
        np.testing.assert_allclose(at_end.theta_R, theta0 + guidance.axis * guidance.angle_rad,
                                   rtol=0, atol=1e-13)
        for t in (end + 0.01, end + 1000.0):
            ref = guidance.reference(t)
            assert _same_attitude(ref.q_RN, target) <= 1e-12
            np.testing.assert_array_equal(ref.omega_RN_R, np.zeros(3))
            np.testing.assert_array_equal(ref.omega_dot_RN_R, np.zeros(3))
            np.testing.assert_array_equal(ref.theta_R, theta0 + guidance.axis * guidance.angle_rad)
            assert ref.phase == "attitude_hold"
        reached = quat_multiply(q0, quat_from_rotation_vector(guidance.axis * guidance.angle_rad))
        assert _same_attitude(reached, target) <= 1e-12
        # 1 ms before the end the profile is still slewing, alpha (1 ms)^2 / 2 from the target
        before = guidance.reference(end - 1e-3)
        assert before.phase == "slew" and _angle_between(before.q_RN, target) <= guidance.accel_limit * 1e-6


def test_slew_rate_is_the_derivative_of_the_reference_attitude():
    """q_R' = q_R ⊗ (omega_R, 0) / 2 and theta_R' = omega_R by central differences (h = 1e-4 s) at
    random times more than 2h from the phase junctions (where omega_dot jumps). The bound is ten
    times truncation plus round-off, 10 (h^2 |q'''| / 6 + eps / h), with |q'''| <= omega^3 / 8 +
    3 omega alpha / 4 for rate omega and acceleration alpha; the theta bound is 10 eps / h times
    the angles' size (theta_R is quadratic in t, so only round-off remains). Measured: 8 % of
    either bound at worst."""
    h = 1e-4
    rng = np.random.default_rng(11)
    for guidance, *_, rate, accel in _random_slews(20):
        timing = guidance.timing
        junctions = 1.5 + np.array([0.0, timing.accel_time_s, timing.accel_time_s + timing.coast_time_s,
                                    timing.duration_s])
        bound = 10 * (h**2 * (rate**3 / 8 + 0.75 * rate * accel) / 6 + EPS / h)
        times = [t for t in rng.uniform(1.5, 1.5 + timing.duration_s, 40) if np.min(np.abs(junctions - t)) > 2 * h]
        for t in times:
            ref = guidance.reference(t)
            plus, minus = guidance.reference(t + h), guidance.reference(t - h)
            q_plus = plus.q_RN if plus.q_RN @ ref.q_RN > 0 else -plus.q_RN
            q_minus = minus.q_RN if minus.q_RN @ ref.q_RN > 0 else -minus.q_RN
            np.testing.assert_allclose((q_plus - q_minus) / (2 * h), quat_derivative(ref.q_RN, ref.omega_RN_R),
                                       rtol=0, atol=bound)
            np.testing.assert_allclose((plus.theta_R - minus.theta_R) / (2 * h), ref.omega_RN_R, rtol=0,
                                       atol=10 * EPS / h * max(1.0, np.abs(ref.theta_R).max()))


def test_slew_beyond_180_degrees_takes_the_short_way():
    """A request of 200 deg about +z is a 160 deg slew about -z: the angle, the axis, the duration of
    the 160 deg profile, and no attitude on the way is more than 160 deg from the start."""
    q0 = quat_normalise(np.array([0.1, -0.3, 0.2, 0.9]))
    target = quat_multiply(q0, quat_from_rotation_vector(np.deg2rad(200.0) * np.array([0.0, 0.0, 1.0])))
    rate, accel = np.deg2rad(2.0), np.deg2rad(0.5)
    guidance = SlewGuidance(target, rate, accel)
    guidance.observe(_state(0.0, q0, np.zeros(3)))
    assert guidance.angle_rad == pytest.approx(np.deg2rad(160.0), abs=1e-12)
    np.testing.assert_allclose(guidance.axis, [0.0, 0.0, -1.0], atol=1e-12)
    assert guidance.duration_s == pytest.approx(np.deg2rad(160.0) / rate + rate / accel, rel=1e-12)
    farthest = max(_angle_between(q0, guidance.reference(t).q_RN) for t in np.linspace(0.0, guidance.duration_s, 501))
    assert farthest <= np.deg2rad(160.0) + 1e-9


def test_slew_profile_shapes_and_duration():
    """Trapezoid (T = Phi/omega + omega/alpha, peak = omega) when Phi >= omega^2/alpha, triangle
    (T = 2 sqrt(Phi/alpha), peak sqrt(Phi alpha)) otherwise; phi is continuous at the junctions
    (round-off, bound 10 eps) and equal to Phi at T."""
    trap = plan_slew(np.deg2rad(30.0), np.deg2rad(1.0), np.deg2rad(0.2))
    assert trap.duration_s == pytest.approx(35.0, rel=1e-14) and trap.coast_time_s == pytest.approx(25.0, rel=1e-14)
    tri = plan_slew(np.deg2rad(2.0), np.deg2rad(1.0), np.deg2rad(0.2))
    assert tri.coast_time_s == 0.0
    assert tri.duration_s == pytest.approx(2 * np.sqrt(2.0 / 0.2), rel=1e-14)
    assert tri.peak_rate_rad_s == pytest.approx(np.deg2rad(np.sqrt(2.0 * 0.2)), rel=1e-14)
    assert tri.peak_rate_rad_s < np.deg2rad(1.0)
    for timing in (trap, tri):
        for junction in (timing.accel_time_s, timing.accel_time_s + timing.coast_time_s):
            left, right = slew_angle(timing, junction * (1 - 1e-15)), slew_angle(timing, junction)
            assert abs(left[0] - right[0]) <= 10 * EPS * timing.angle_rad
        assert slew_angle(timing, timing.duration_s)[0] == timing.angle_rad
    zero = plan_slew(0.0, 1.0, 1.0)
    assert zero.duration_s == 0.0


def test_slew_refuses_bad_limits():
    """A limit that is zero, negative or not finite is refused naming it."""
    with pytest.raises(GuidanceError, match="rate_limit"):
        SlewGuidance([0.0, 0.0, 0.0, 1.0], 0.0, 1.0)
    with pytest.raises(GuidanceError, match="accel_limit"):
        SlewGuidance([0.0, 0.0, 0.0, 1.0], 1.0, float("nan"))
    with pytest.raises(GuidanceError, match="target_q"):
        SlewGuidance([0.0, 0.0, 0.0, 0.0], 1.0, 1.0)


# --- rate_track ----------------------------------------------------------------------------------------

BREAKPOINTS = np.array([
    [0.0, 0.0, 0.0, 0.0],
    [10.0, 2.0, -1.0, 0.5],
    [25.0, 2.0, -1.0, 0.5],
    [40.0, -1.0, 3.0, -2.0],
    [55.0, 0.5, 0.0, 1.0],
])


def _rk4_attitude(q0: np.ndarray, profile: RateProfile, t_end: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Classical RK4 of q' = q ⊗ (omega, 0) / 2 at a fixed step whose grid contains every breakpoint."""
    n = int(round(t_end / h))
    qs = np.empty((n + 1, 4))
    qs[0] = q0
    q = q0.copy()
    for k in range(n):
        t = k * h
        k1 = quat_derivative(q, profile.rate(t))
        k2 = quat_derivative(q + 0.5 * h * k1, profile.rate(t + 0.5 * h))
        k3 = quat_derivative(q + 0.5 * h * k2, profile.rate(t + 0.5 * h))
        k4 = quat_derivative(q + h * k3, profile.rate(t + h))
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        qs[k + 1] = q
    return np.arange(n + 1) * h, qs


def test_rate_track_attitude_agrees_with_a_fine_rk4_integration():
    """q_R(t) = q0 ⊗ p(t - t0) against RK4 at h = 0.01 s from q0 over 80 s (breakpoints on the grid,
    so RK4 sees smooth rates on each step; its error h^4 |omega|^5 T / 2880 ~ 1e-15). DOP853 at
    rtol 1e-12 and its dense output: measured 1.9e-13 at worst on the
    grid, the same with h = 0.005 s (so it is DOP853's error, not RK4's), bound 2e-12."""
    profile = RateProfile(BREAKPOINTS[:, 0], np.deg2rad(BREAKPOINTS[:, 1:]))
    q0 = quat_normalise(np.array([0.3, -0.1, 0.5, 0.8]))
    guidance = RateTrackGuidance(profile)
    guidance.observe(_state(3.0, q0, [0.1, 0.2, 0.3]))
    times, qs = _rk4_attitude(q0, profile, 80.0, 0.01)
    worst = max(_same_attitude(guidance.reference(3.0 + t).q_RN, q) for t, q in zip(times[::7], qs[::7]))
    assert worst <= 2e-12


def test_rate_track_rates_slopes_and_pseudo_angles():
    """omega_R is linear between breakpoints and held after the last; omega_dot_R is the segment's
    slope (0 after the last); theta_R - theta0 is the exact integral of the rates (trapezoid sums of
    the linear pieces, round-off bound 1e-13 rad) and its central difference is omega_R (exact for a
    quadratic up to round-off eps |theta| / h: bound 1e-9 rad/s with h = 1e-4 s)."""
    rates = np.deg2rad(BREAKPOINTS[:, 1:])
    profile = RateProfile(BREAKPOINTS[:, 0], rates)
    guidance = RateTrackGuidance(profile)
    guidance.observe(_state(3.0, [0.0, 0.0, 0.0, 1.0], [0.1, 0.2, 0.3]))
    ref = guidance.reference(3.0 + 32.5)  # half way between 25 s and 40 s
    np.testing.assert_allclose(ref.omega_RN_R, 0.5 * (rates[2] + rates[3]), rtol=0, atol=10 * EPS)
    np.testing.assert_allclose(ref.omega_dot_RN_R, (rates[3] - rates[2]) / 15.0, rtol=0, atol=10 * EPS)
    late = guidance.reference(3.0 + 500.0)
    np.testing.assert_array_equal(late.omega_RN_R, rates[-1])
    np.testing.assert_array_equal(late.omega_dot_RN_R, np.zeros(3))
    assert late.phase == "rate_track" and not guidance.state_independent
    # exact integral at the last breakpoint and 445 s after it
    widths = np.diff(BREAKPOINTS[:, 0])
    at_last = np.sum(0.5 * (rates[:-1] + rates[1:]) * widths[:, None], axis=0)
    np.testing.assert_allclose(guidance.reference(58.0).theta_R, [0.1, 0.2, 0.3] + at_last, rtol=0, atol=1e-13)
    np.testing.assert_allclose(late.theta_R, [0.1, 0.2, 0.3] + at_last + rates[-1] * 445.0, rtol=0, atol=1e-12)
    h = 1e-4
    for t in RNG.uniform(3.0, 70.0, 30):
        if np.min(np.abs(BREAKPOINTS[:, 0] + 3.0 - t)) < 2 * h:
            continue
        d = (guidance.reference(t + h).theta_R - guidance.reference(t - h).theta_R) / (2 * h)
        np.testing.assert_allclose(d, guidance.reference(t).omega_RN_R, rtol=0, atol=1e-9)


def test_rate_profile_refuses_bad_breakpoints():
    """Times must start at 0 and increase strictly; the shapes must match."""
    with pytest.raises(GuidanceError, match="start at 0"):
        RateProfile([1.0, 2.0], np.zeros((2, 3)))
    with pytest.raises(GuidanceError, match="increase strictly"):
        RateProfile([0.0, 2.0, 2.0], np.zeros((3, 3)))
    with pytest.raises(GuidanceError, match="shapes"):
        RateProfile([0.0, 2.0], np.zeros((3, 3)))


# --- factory -------------------------------------------------------------------------------------------

def test_factory_builds_the_new_profiles_from_their_keys():
    """hold, slew and rate_track from the guidance_node keys, with the units of the key names."""
    hold = build_guidance({"profile": "hold", "initial_attitude_q": [0.0, 0.0, 1.0, 1.0]})
    assert isinstance(hold, HoldGuidance)
    np.testing.assert_allclose(hold.reference(0.0).q_RN, [0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-15)
    slew = build_guidance({"profile": "slew", "slew_target_q": [0.0, 0.0, 0.2588190451, 0.9659258263],
                           "slew_rate_limit_deg_s": 1.0, "slew_accel_limit_deg_s2": 0.2})
    assert isinstance(slew, SlewGuidance)
    assert slew.angle_rad == pytest.approx(np.deg2rad(30.0), abs=1e-9)
    assert slew.duration_s == pytest.approx(35.0, abs=1e-6)
    track = build_guidance({"profile": "rate_track", "rate_profile_deg_s": [0.0, 1.0, 0.0, 0.0, 10.0, 1.0, 2.0, 0.0]})
    assert isinstance(track, RateTrackGuidance)
    np.testing.assert_allclose(track.reference(5.0).omega_RN_R, np.deg2rad([1.0, 1.0, 0.0]), atol=1e-15)


@pytest.mark.parametrize("params, fragment", [
    ({"profile": "slew", "slew_rate_limit_deg_s": 1.0, "slew_accel_limit_deg_s2": 0.1},
     "guidance_node.slew_target_q is required for profile 'slew'"),
    ({"profile": "slew", "slew_target_q": [0.0, 0.0, 0.0, 1.0], "slew_accel_limit_deg_s2": 0.1},
     "guidance_node.slew_rate_limit_deg_s is required for profile 'slew'"),
    ({"profile": "slew", "slew_target_q": [0.0, 0.0, 0.0, 1.0], "slew_rate_limit_deg_s": 1.0},
     "guidance_node.slew_accel_limit_deg_s2 is required for profile 'slew'"),
    ({"profile": "slew", "slew_target_q": [0.0, 0.0, 0.0, 0.0], "slew_rate_limit_deg_s": 1.0,
      "slew_accel_limit_deg_s2": 0.1}, "guidance_node.slew_target_q = [0.0, 0.0, 0.0, 0.0] is not allowed"),
    ({"profile": "slew", "slew_target_q": [0.0, 0.0, 0.0, 1.0], "slew_rate_limit_deg_s": 0.0,
      "slew_accel_limit_deg_s2": 0.1}, "guidance_node.slew_rate_limit_deg_s = 0.0 is not allowed"),
    ({"profile": "rate_track"}, "guidance_node.rate_profile_deg_s is required for profile 'rate_track'"),
    ({"profile": "rate_track", "rate_profile_deg_s": [0.0, 1.0, 0.0]}, "guidance_node.rate_profile_deg_s = [0.0, 1.0, 0.0]"),
    ({"profile": "rate_track", "rate_profile_deg_s": [1.0, 0.0, 0.0, 0.0]}, "starting at 0 and increasing strictly"),
    ({"profile": "rate_track", "rate_profile_deg_s": [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]}, "increasing strictly"),
    ({"profile": "rate_track", "rate_profile_deg_s": [0.0, 200.0, 0.0, 0.0]}, "rates within +/-180 deg/s"),
])
def test_factory_refuses_missing_or_bad_profile_keys(params, fragment):
    """Each missing or bad key is refused naming the key, its value and what is allowed."""
    with pytest.raises(ParameterError) as info:
        build_guidance(params)
    assert fragment in str(info.value) and "allowed" in str(info.value)
