"""Guidance (Eqs. 24-26) and the quaternion utilities it rests on."""

from __future__ import annotations

import numpy as np
import pytest

from ffr.geometry.attitude import (
    attitude_error_vector,
    quat_conjugate,
    quat_derivative,
    quat_from_rotation_matrix,
    quat_from_rotation_vector,
    quat_multiply,
    quat_normalise,
    rotation_matrix,
    rotation_vector,
)
from ffr.gnc.guidance import (
    J_TARGET_ENVISAT,
    DetumblingGuidance,
    DetumblingReorientationGuidance,
    GuidanceError,
    ReorientationGuidance,
    SynchronisationGuidance,
    TorqueFreeTarget,
)
from ffr.gnc.hold import HoldGuidance
from ffr.gnc.rate_track import RateProfile, RateTrackGuidance
from ffr.gnc.slew import SlewGuidance
from ffr.plant.interface import HubState

RNG = np.random.default_rng(20190107)
# Tolerances: at most ten times the error measured when they were set (noted beside each), or, where
# that error is round-off, a stated number of eps times the quantity's scale (unit quaternions and
# rotation matrices: scale 1).
EPS = float(np.finfo(float).eps)


def _random_unit_quaternion() -> np.ndarray:
    return quat_normalise(RNG.normal(size=4))


def _axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula, written independently of ffr.geometry.attitude."""
    k = axis / np.linalg.norm(axis)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * kx @ kx


# --- quaternion utilities -------------------------------------------------------------------

def test_rotation_matrix_matches_rodrigues_for_scalar_last_quaternion():
    """(sin(a/2) k, cos(a/2)) must give Rodrigues' matrix for angle a about k (round-off: measured 2 eps,
    bound 10 eps)."""
    for _ in range(20):
        axis = RNG.normal(size=3)
        angle = RNG.uniform(-np.pi, np.pi)
        k = axis / np.linalg.norm(axis)
        q = np.concatenate([np.sin(angle / 2) * k, [np.cos(angle / 2)]])
        np.testing.assert_allclose(rotation_matrix(q), _axis_angle_matrix(axis, angle), rtol=0, atol=10 * EPS)


def test_quaternion_matrix_round_trip_and_product_composition():
    """q -> C -> q returns +/-q; C(p ⊗ q) = C(p) C(q); conj is the inverse (round-off: measured 1.1,
    3.5 and 2 eps; bounds 10, 30 and 4.5 eps)."""
    for _ in range(50):
        p, q = _random_unit_quaternion(), _random_unit_quaternion()
        back = quat_from_rotation_matrix(rotation_matrix(q))
        assert min(np.linalg.norm(back - q), np.linalg.norm(back + q)) < 10 * EPS
        np.testing.assert_allclose(rotation_matrix(quat_multiply(p, q)), rotation_matrix(p) @ rotation_matrix(q), rtol=0,
                                   atol=30 * EPS)
        np.testing.assert_allclose(quat_multiply(q, quat_conjugate(q)), [0, 0, 0, 1], atol=1e-15)


def test_rotation_vector_inverts_exponential_map():
    """rotation_vector(exp(phi)) = phi for |phi| < pi, including near zero (round-off: measured < 1 eps,
    bound 10 eps)."""
    for scale in (1e-10, 1e-3, 1.0, 3.0):
        phi = RNG.normal(size=3)
        phi = scale * phi / np.linalg.norm(phi)
        np.testing.assert_allclose(rotation_vector(quat_from_rotation_vector(phi)), phi, rtol=0, atol=10 * EPS)


def test_attitude_error_vector_is_small_rotation_between_frames():
    """B = R rotated by a small delta (body axes): the error vector equals delta up to the higher-order
    terms of the error parametrisation (measured 1.7e-12 for |delta| = 3.7e-4, bound 1e-11)."""
    q_RN = _random_unit_quaternion()
    delta = np.array([1e-4, -2e-4, 3e-4])
    q_BN = quat_multiply(q_RN, quat_from_rotation_vector(delta))
    np.testing.assert_allclose(attitude_error_vector(q_BN, q_RN), delta, atol=1e-11)
    # q and -q are the same attitude: the error must not flip.
    np.testing.assert_allclose(attitude_error_vector(-q_BN, q_RN), delta, atol=1e-11)


def test_quaternion_derivative_matches_finite_difference_of_body_rotation():
    """q(t+h) = q ⊗ exp(omega h) for constant body rates: derivative agrees up to the central
    difference's round-off eps / h = 2.2e-11 (truncation h^2 |omega|^3 / 48 ~ 1e-13): measured
    1.0e-11, bound 4 eps / h."""
    q = _random_unit_quaternion()
    omega = np.array([0.3, -0.1, 0.2])
    h = 1e-5
    forward = quat_multiply(q, quat_from_rotation_vector(omega * h))
    backward = quat_multiply(q, quat_from_rotation_vector(-omega * h))
    np.testing.assert_allclose(quat_derivative(q, omega), (forward - backward) / (2 * h), rtol=0, atol=4 * EPS / h)


# --- torque-free target --------------------------------------------------------------------

@pytest.mark.parametrize("rates_deg_s", [(3.5, 3.5, 3.5), (1.5, 1.5, 1.5), (0.0, 0.0, 3.5), (3.5, -0.2, 1.0)])
def test_target_conserves_inertial_momentum_and_energy_over_600_s(rates_deg_s):
    """Torque-free body: H_N (magnitude and direction) and T constant over 600 s.

    DOP853 at rtol 1e-12 keeps the invariants to 8.3e-12 (H) and 4.2e-12 (T) at worst over the
    four cases (deterministic): bounds 5e-11 and 3e-11. |q| stays 1 to 1 eps (bound 10 eps).
    """
    target = TorqueFreeTarget(J_TARGET_ENVISAT, np.deg2rad(rates_deg_s))
    h0, t0 = target.angular_momentum_N(0.0), target.kinetic_energy(0.0)
    for t in np.linspace(0.0, 600.0, 241):
        h = target.angular_momentum_N(float(t))
        assert np.linalg.norm(h - h0) <= 5e-11 * np.linalg.norm(h0)
        assert abs(target.kinetic_energy(float(t)) - t0) <= 3e-11 * t0
        q, _, _ = target.state(float(t))
        assert abs(np.linalg.norm(q) - 1.0) < 10 * EPS


def test_axisymmetric_target_matches_analytic_precession():
    """J = diag(a, b, b): omega_1 constant, transverse rate rotating at lambda = (a-b) omega_1 / b.

    Closed-form solution of Euler's equations (Eq. 25 with M = 0); integrator tolerance 1e-12
    relative on rates of 0.06 rad/s: measured 6.5e-14 rad/s over 300 s, bound 5e-13.
    """
    a, b = 16969.0, 127000.0
    w1, wp = 0.06, 0.04
    target = TorqueFreeTarget([a, b, b], [w1, wp, 0.0])
    lam = (a - b) * w1 / b
    for t in np.linspace(0.0, 300.0, 61):
        _, omega, _ = target.state(float(t))
        np.testing.assert_allclose(omega, [w1, wp * np.cos(lam * t), wp * np.sin(lam * t)], rtol=0, atol=5e-13)


def test_reference_theta_dot_equals_omega():
    """Eq. (24): the central difference of theta_R equals omega_R.

    h = 1e-3 s: truncation h^2/6 |theta'''| and interpolant error ~1e-12/h; measured 5.1e-11
    rad/s, bound 4e-10 rad/s. Off-grid times exercise the interpolant, grid times the table.
    """
    guidance = SynchronisationGuidance(np.deg2rad([3.5, 3.5, 3.5]))
    h = 1e-3
    for t in list(RNG.uniform(1.0, 590.0, 30)) + [10.0, 250.0, 400.0]:
        ref = guidance.reference(float(t))
        diff = (guidance.reference(t + h).theta_R - guidance.reference(t - h).theta_R) / (2 * h)
        np.testing.assert_allclose(diff, ref.omega_RN_R, rtol=0, atol=4e-10)


def test_reference_omega_dot_is_euler_acceleration():
    """omega_dot_R = J^-1 (-omega x J omega) at the reference rates (same rates in, so only rounding
    separates the two: measured exact, bound 10 eps of its ~4e-3 rad/s^2 scale); and it matches the
    finite difference of omega_R (measured 4.7e-12, bound 4e-11)."""
    guidance = SynchronisationGuidance(np.deg2rad([3.5, 3.5, 3.5]))
    j = J_TARGET_ENVISAT
    h = 1e-3
    for t in RNG.uniform(1.0, 590.0, 30):
        ref = guidance.reference(float(t))
        w = ref.omega_RN_R
        expected = np.linalg.solve(np.diag(j), -np.cross(w, j * w))
        np.testing.assert_allclose(ref.omega_dot_RN_R, expected, rtol=0, atol=10 * EPS * np.abs(expected).max())
        diff = (guidance.reference(t + h).omega_RN_R - guidance.reference(t - h).omega_RN_R) / (2 * h)
        np.testing.assert_allclose(diff, ref.omega_dot_RN_R, rtol=0, atol=4e-11)


def test_grid_table_and_interpolant_agree():
    """Control-tick queries come from a table filled by the same interpolant: equal to round-off
    (measured 42 eps = 9.3e-15, bound 5e-14)."""
    with_table = TorqueFreeTarget(J_TARGET_ENVISAT, np.deg2rad([3.5, 3.5, 3.5]))
    without = TorqueFreeTarget(J_TARGET_ENVISAT, np.deg2rad([3.5, 3.5, 3.5]), grid_dt=None)
    for t in (0.01, 1.23, 199.99, 200.0, 200.01, 555.55):
        for a, b in zip(with_table.state(t), without.state(t)):
            np.testing.assert_allclose(a, b, rtol=0, atol=5e-14)


def test_synchronisation_reference_starts_at_initial_state():
    """At t = 0 the reference is exactly the given initial rates, angles and attitude."""
    q0 = quat_normalise(np.array([0.1, 0.2, 0.3, 0.9]))
    guidance = SynchronisationGuidance([0.01, 0.02, 0.03], q0_RN=q0, theta0=[0.1, 0.2, 0.3])
    ref = guidance.reference(0.0)
    np.testing.assert_array_equal(ref.omega_RN_R, [0.01, 0.02, 0.03])
    np.testing.assert_array_equal(ref.theta_R, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(ref.q_RN, q0, atol=1e-15)
    assert ref.phase == "synchronisation"


def test_target_inertia_and_time_are_checked():
    """Unphysical inertia or a negative time is refused with the parameter named."""
    with pytest.raises(GuidanceError, match="target_inertia"):
        TorqueFreeTarget([1.0, 1.0, 5.0])
    with pytest.raises(GuidanceError, match="target_inertia"):
        TorqueFreeTarget([1.0, -1.0, 1.0])
    with pytest.raises(GuidanceError, match="t must be"):
        TorqueFreeTarget().state(-1.0)


# --- detumbling and reorientation profiles ---------------------------------------------------

def _hub(t: float, omega, theta) -> HubState:
    return HubState(t=t, q_BN=np.array([0.0, 0.0, 0.0, 1.0]), omega_BN_B=np.asarray(omega, float),
                    omega_dot_BN_B=np.zeros(3), theta_pseudo=np.asarray(theta, float))


def test_detumbling_hold_follows_then_latches_attitude():
    """Angle reference follows the hub while fast, then latches at the first slow observation."""
    guidance = DetumblingGuidance("hold", hold_rate_threshold=np.deg2rad(0.5))
    guidance.observe(_hub(0.0, np.deg2rad([1.0, 0.0, 0.0]), [0.1, 0.2, 0.3]))
    ref = guidance.reference(0.0)
    np.testing.assert_array_equal(ref.theta_R, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(ref.omega_RN_R, np.zeros(3))
    assert ref.phase == "detumbling"
    guidance.observe(_hub(5.0, np.deg2rad([0.4, -0.4, 0.1]), [0.4, 0.5, 0.6]))
    guidance.observe(_hub(6.0, np.deg2rad([0.1, 0.0, 0.0]), [0.7, 0.8, 0.9]))
    ref = guidance.reference(6.0)
    np.testing.assert_array_equal(ref.theta_R, [0.4, 0.5, 0.6])
    assert ref.phase == "attitude_hold" and guidance.latch_time == 5.0
    guidance.reset()
    assert guidance.latch_time is None


def test_detumbling_without_angle_reference_has_nan_angles():
    """angle_reference='none' gives no angle reference, whatever the hub does."""
    guidance = DetumblingGuidance("none")
    guidance.observe(_hub(0.0, np.zeros(3), [0.1, 0.2, 0.3]))
    ref = guidance.reference(0.0)
    assert np.all(np.isnan(ref.theta_R)) and not ref.has_attitude
    np.testing.assert_array_equal(ref.omega_dot_RN_R, np.zeros(3))


def test_reorientation_reference_is_constant_command_with_eigenaxis_quaternion():
    """theta_R = command, zero rates; q_RN = eigenaxis rotation by (command - theta0) (1e-15)."""
    command = np.deg2rad([10.0, -20.0, 30.0])
    guidance = ReorientationGuidance(command)
    for t in (0.0, 50.0):
        ref = guidance.reference(t)
        np.testing.assert_array_equal(ref.theta_R, command)
        np.testing.assert_array_equal(ref.omega_RN_R, np.zeros(3))
    np.testing.assert_allclose(rotation_vector(guidance.reference(0.0).q_RN), command, atol=1e-15)


def test_detumbling_reorientation_phase_changes_once_slow():
    """Phase label 'detumbling' until the rates first fall below the threshold, then 'reorientation'."""
    guidance = DetumblingReorientationGuidance(np.zeros(3), phase_rate_threshold=np.deg2rad(0.5))
    guidance.observe(_hub(0.0, np.deg2rad([2.0, 0.0, 0.0]), np.zeros(3)))
    assert guidance.reference(0.0).phase == "detumbling"
    guidance.observe(_hub(1.0, np.deg2rad([0.2, 0.0, 0.0]), np.zeros(3)))
    assert guidance.reference(1.0).phase == "reorientation"
    guidance.observe(_hub(2.0, np.deg2rad([2.0, 0.0, 0.0]), np.zeros(3)))
    assert guidance.reference(2.0).phase == "reorientation"


def _observed(rates: np.ndarray, theta: np.ndarray, t: float) -> HubState:
    return HubState(t=t, q_BN=quat_from_rotation_vector(theta), omega_BN_B=rates, omega_dot_BN_B=np.zeros(3),
                    theta_pseudo=theta)


def _profiles() -> list:
    theta_cmd = np.deg2rad([10.0, -5.0, 20.0])
    return [
        SynchronisationGuidance(np.deg2rad([3.5, 3.5, 3.5])),
        ReorientationGuidance(theta_cmd),
        DetumblingGuidance('hold'),
        DetumblingGuidance('none'),
        DetumblingReorientationGuidance(theta_cmd),
        # the vehicle-independent profiles latch their start from the first observed state
        HoldGuidance(),
        SlewGuidance(quat_from_rotation_vector(theta_cmd), np.deg2rad(1.0), np.deg2rad(0.1)),
        RateTrackGuidance(RateProfile([0.0, 10.0], np.deg2rad([[0.0, 0.0, 0.0], [1.0, -0.5, 0.2]]))),
    ]


@pytest.mark.parametrize('profile', _profiles(), ids=lambda p: type(p).__name__)
def test_state_independent_flag_says_whether_observations_change_the_reference(profile):
    """A profile flagged state_independent gives the same reference(t) whatever it observed
    (the guidance node computes it a tick ahead); the others are changed by some observation
    (a slow hub latches the held attitude or ends the detumbling phase; hold, slew and rate_track
    start from the first state they observe)."""
    twin = type(profile).__new__(type(profile))
    twin.__dict__ = {k: (v.copy() if hasattr(v, 'copy') else v) for k, v in profile.__dict__.items()}
    slow = _observed(np.deg2rad([0.001, -0.002, 0.001]), np.deg2rad([7.0, 3.0, -4.0]), 1.0)
    fast = _observed(np.deg2rad([5.0, -4.0, 3.0]), np.deg2rad([-20.0, 1.0, 9.0]), 0.5)
    for state in (fast, slow):
        profile.observe(state)
    changed = False
    for t in (1.0, 2.5, 30.0):
        seen, unseen = profile.reference(t), twin.reference(t)
        same = all(np.array_equal(getattr(seen, name), getattr(unseen, name), equal_nan=True)
                   for name in ('omega_RN_R', 'theta_R', 'q_RN', 'omega_dot_RN_R')) and seen.phase == unseen.phase
        changed = changed or not same
    assert changed is not profile.state_independent


def test_prepare_propagates_ahead_without_changing_the_reference():
    """prepare(T) propagates the target's whole segments up to T before the loop starts; the
    references are then bit for bit those of a profile whose span grew on demand, and asking for
    any t <= T propagates nothing more."""
    ahead, on_demand = (SynchronisationGuidance(np.deg2rad([3.5, -2.0, 1.0])) for _ in range(2))
    ahead.prepare(450.0)
    segments = len(ahead.target._segments)
    assert ahead.target._t_end >= 450.0 and segments == 3  # 200 s segments
    for t in (0.01, 123.45, 200.0, 399.99, 450.0):
        a, b = ahead.reference(t), on_demand.reference(t)
        np.testing.assert_array_equal(a.q_RN, b.q_RN)
        np.testing.assert_array_equal(a.omega_RN_R, b.omega_RN_R)
        np.testing.assert_array_equal(a.theta_R, b.theta_R)
    assert len(ahead.target._segments) == segments
