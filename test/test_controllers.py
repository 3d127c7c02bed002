"""Control laws (Eqs. 27-36), mode switch, saturation, sensor model and parameter factory."""

from __future__ import annotations

import numpy as np
import pytest

from ffr.geometry.attitude import quat_conjugate, quat_multiply, rotation_vector
from ffr.scenario.factory import (
    GAIN_PRESETS,
    J_CHASER,
    J_STACK,
    ParameterError,
    build_control_system,
    build_controller,
    build_guidance,
    design_gains,
)
from ffr.gnc.guidance import Reference, SynchronisationGuidance
from ffr.gnc.laws.indi import INDIController
from ffr.gnc.mode_switch import ModeSwitchController
from ffr.gnc.laws.ndi import NDIController
from ffr.gnc.laws.pd import ControlLawError, PDController
from ffr.plant.interface import HubState
from ffr.gnc.laws.rate import RateController
from ffr.gnc.saturation import Saturation, SaturationError
from ffr.plant.sensors import SensorModel, SensorModelError

J_TEST = np.array([2.0, 3.0, 4.0])
# Tolerances: at most ten times the error measured when they were set (noted beside each), or, where
# that error is round-off, a stated number of eps times the quantity's scale. Hand-computed law
# values of size 0.1-8 from a handful of operations: measured at most 8 eps (1 ulp of 8 is 2 eps),
# bound HAND = 100 eps.
EPS = float(np.finfo(float).eps)
HAND = 100 * EPS


def _state(theta=(0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0), omega_dot=(0.0, 0.0, 0.0), t=0.0) -> HubState:
    return HubState(t=t, q_BN=np.array([0.0, 0.0, 0.0, 1.0]), omega_BN_B=np.array(omega, float),
                    omega_dot_BN_B=np.array(omega_dot, float), theta_pseudo=np.array(theta, float))


def _ref(theta=(0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0), omega_dot=(0.0, 0.0, 0.0), t=0.0) -> Reference:
    return Reference(t=t, omega_RN_R=np.array(omega, float), theta_R=np.array(theta, float),
                     q_RN=np.array([0.0, 0.0, 0.0, 1.0]), omega_dot_RN_R=np.array(omega_dot, float), phase="test")


# --- laws against hand-computed values (all to HAND = 100 eps) ----------------------------------

def test_pd_law_hand_computed():
    """Eq. 27 with kp=(2,3,4), kd=(10,20,30), e=(0.5,-1,0.25), e_dot=(0.1,0.2,-0.3): M=(-2,-1,8)."""
    law = PDController(kp=[2.0, 3.0, 4.0], kd=[10.0, 20.0, 30.0])
    state = _state(theta=[0.6, -0.5, 0.25], omega=[0.3, 0.2, -0.2])
    ref = _ref(theta=[0.1, 0.5, 0.0], omega=[0.2, 0.0, 0.1])
    np.testing.assert_allclose(law.compute(state, ref, 0.0), [-2.0, -1.0, 8.0], rtol=0, atol=HAND)


def test_pd_reference_feedforward_hand_computed():
    """J=diag(2,3,4), omega_R=(1,1,0), omega_dot_R=(0.5,0,-1): J wd_R=(1,0,-4), w_R x J w_R=(0,0,1)."""
    law = PDController(kp=1.0, kd=1.0, feedforward="reference", model_inertia=J_TEST)
    state = _state(theta=[0.0, 0.0, 0.0], omega=[1.0, 1.0, 0.0])
    ref = _ref(omega=[1.0, 1.0, 0.0], omega_dot=[0.5, 0.0, -1.0])
    np.testing.assert_allclose(law.compute(state, ref, 0.0), [1.0, 0.0, -3.0], rtol=0, atol=HAND)


def test_ndi_law_hand_computed():
    """Eq. 28: v = -(1 e + 2 e_dot) = (-0.7, 0.6, 0.35); J v + w x J w = (-1.4, 1.8, 1.4 + 1)."""
    law = NDIController(kp=1.0, kd=2.0, model_inertia=J_TEST)
    state = _state(theta=[0.5, -1.0, 0.25], omega=[1.0, 1.0, 0.0])
    ref = _ref(omega=[0.9, 0.8, 0.3])
    np.testing.assert_allclose(law.compute(state, ref, 0.0), [-1.4, 1.8, 2.4], rtol=0, atol=HAND)


def test_indi_law_hand_computed():
    """Eqs. 31-36 with feed-forward: u2 = (-0.4, 1, -0.25), v = (-1.39, 1.6, -0.3),
    Delta M = J (v - wd_0) = (-2.98, 5.4, -1.4), M = M_c0 + Delta M = (-1.98, 7.4, 1.6)."""
    law = INDIController(kp=1.0, kd=2.0, model_inertia=J_TEST)
    law.record_applied(np.array([1.0, 2.0, 3.0]))
    state = _state(theta=[0.5, -1.0, 0.25], omega=[0.3, 0.2, -0.1], omega_dot=[0.1, -0.2, 0.05])
    ref = _ref(omega=[0.1, 0.0, 0.0], omega_dot=[0.01, 0.0, 0.0])
    np.testing.assert_allclose(law.compute(state, ref, 0.0), [-1.98, 7.4, 1.6], rtol=0, atol=HAND)
    law.reset()
    np.testing.assert_allclose(law.compute(state, ref, 0.0), [-2.98, 5.4, -1.4], rtol=0, atol=HAND)


def test_indi_without_feedforward_is_paper_literal():
    """reference_feedforward=False: u2 = -K_p e, v = -K_d (omega - u2) exactly as Eqs. 34-35."""
    law = INDIController(kp=1.0, kd=2.0, model_inertia=J_TEST, reference_feedforward=False)
    state = _state(theta=[0.5, -1.0, 0.25], omega=[0.3, 0.2, -0.1])
    ref = _ref(omega=[0.1, 0.0, 0.0], omega_dot=[0.01, 0.0, 0.0])
    # u2 = (-0.5, 1, -0.25); v = -2 (0.8, -0.8, 0.15) = (-1.6, 1.6, -0.3); J v = (-3.2, 4.8, -1.2)
    np.testing.assert_allclose(law.compute(state, ref, 0.0), [-3.2, 4.8, -1.2], rtol=0, atol=HAND)


def test_rate_law_hand_computed():
    """M = -K_r (omega - omega_R) with kr=(1,2,3), error (0.1,-0.2,0.3): M = (-0.1, 0.4, -0.9)."""
    law = RateController(kr=[1.0, 2.0, 3.0])
    state = _state(omega=[0.2, -0.1, 0.5], theta=[9.0, 9.0, 9.0])
    ref = _ref(omega=[0.1, 0.1, 0.2], theta=[np.nan] * 3)
    np.testing.assert_allclose(law.compute(state, ref, 0.0), [-0.1, 0.4, -0.9], rtol=0, atol=HAND)


def test_indi_equals_ndi_with_perfect_model_and_exact_acceleration():
    """With omega_dot_0 = J^-1 (M_c0 - w x J w) (a rigid plant under M_c0), Eq. 36 collapses to
    Eq. 28 with K_p,NDI = K_d K_p and K_d,NDI = K_d, for any state (to round-off: measured 1.6e-15
    relative element by element, bound 1e-14)."""
    rng = np.random.default_rng(7)
    j = np.diag(J_CHASER)
    kp, kd = np.array([0.2, 0.3, 0.1]), np.array([0.5, 0.6, 0.7])
    indi = INDIController(kp, kd, j)
    ndi = NDIController(kd * kp, kd, j)
    for _ in range(20):
        omega, m0 = rng.normal(size=3) * 0.1, rng.normal(size=3) * 20
        wdot0 = np.linalg.solve(j, m0 - np.cross(omega, j @ omega))
        state = _state(theta=rng.normal(size=3), omega=omega, omega_dot=wdot0)
        ref = _ref(theta=rng.normal(size=3), omega=rng.normal(size=3) * 0.1, omega_dot=rng.normal(size=3) * 1e-3)
        indi.record_applied(m0)
        expected = ndi.compute(state, ref, 0.0)
        np.testing.assert_allclose(indi.compute(state, ref, 0.0), expected, rtol=1e-14, atol=0)


@pytest.mark.parametrize("law", [
    PDController(1.0, 1.0), NDIController(1.0, 1.0, J_TEST), INDIController(1.0, 1.0, J_TEST),
])
def test_full_state_laws_refuse_missing_angle_reference(law):
    """A NaN angle reference must raise, not silently command NaN torque."""
    with pytest.raises(ControlLawError, match="angle reference"):
        law.compute(_state(), _ref(theta=[np.nan] * 3), 0.0)


def test_gains_are_validated():
    """Zero, negative, NaN or wrongly sized gains are refused naming the gain."""
    with pytest.raises(ControlLawError, match="kp"):
        PDController(kp=[1.0, 0.0, 1.0], kd=1.0)
    with pytest.raises(ControlLawError, match="kd"):
        NDIController(kp=1.0, kd=[1.0, 2.0], model_inertia=J_TEST)
    with pytest.raises(ControlLawError, match="kr"):
        RateController(kr=np.nan)
    with pytest.raises(ControlLawError, match="model_inertia"):
        INDIController(1.0, 1.0, model_inertia=[1.0, -1.0, 1.0])


# --- saturation ----------------------------------------------------------------------------

def test_saturation_clips_per_axis_and_flags_axes():
    """Per-axis clip to +/-limit; mask true only where |demand| > limit (exactly at limit: false)."""
    sat = Saturation(50.0)
    torque, mask = sat.apply(np.array([60.0, -50.0, -75.5]))
    np.testing.assert_array_equal(torque, [50.0, -50.0, -50.0])
    np.testing.assert_array_equal(mask, [True, False, True])
    sat = Saturation([10.0, 25.0, np.inf])
    torque, mask = sat.apply(np.array([-11.0, 20.0, 1e6]))
    np.testing.assert_array_equal(torque, [-10.0, 20.0, 1e6])
    np.testing.assert_array_equal(mask, [True, False, False])


def test_saturation_refuses_bad_limits_and_torques():
    """Non-positive or NaN limits, and non-finite demands, are refused."""
    for bad in (0.0, -5.0, [1.0, np.nan, 1.0], [1.0, 2.0]):
        with pytest.raises(SaturationError, match="limit"):
            Saturation(bad)
    with pytest.raises(SaturationError, match="torque"):
        Saturation().apply(np.array([np.nan, 0.0, 0.0]))


# --- mode switch ---------------------------------------------------------------------------

class _ConstantLaw:
    def __init__(self, torque):
        self.torque = np.asarray(torque, float)
        self.applied = []
        self.resets = 0

    def compute(self, state, ref, t):
        return self.torque.copy()

    def reset(self):
        self.resets += 1

    def record_applied(self, torque):
        self.applied.append(np.array(torque))


def test_mode_switch_hysteresis_sequence():
    """With the return path: rate -> full_state below 1 deg/s; stays full_state up to 3 deg/s; back
    to rate above 3."""
    rate, full = _ConstantLaw([1.0, 0.0, 0.0]), _ConstantLaw([0.0, 2.0, 0.0])
    switch = ModeSwitchController(rate, full, np.deg2rad(1.0), np.deg2rad(3.0), one_way=False)
    sequence = [  # (per-axis max rate error in deg/s, expected mode)
        (5.0, "rate"), (1.2, "rate"), (0.9, "full_state"), (2.5, "full_state"),
        (2.99, "full_state"), (3.1, "rate"), (2.0, "rate"), (0.5, "full_state"),
    ]
    for k, (err_deg, expected) in enumerate(sequence):
        state = _state(omega=np.deg2rad([0.1, -err_deg, 0.2]))
        torque = switch.compute(state, _ref(), float(k))
        assert switch.mode == expected, (k, err_deg)
        np.testing.assert_array_equal(torque, full.torque if expected == "full_state" else rate.torque)
    assert [m for _, m in switch.switch_log] == ["full_state", "rate", "full_state"]
    assert [t for t, _ in switch.switch_log] == [2.0, 5.0, 7.0]


def test_mode_switch_is_one_way_by_default():
    """The paper's switch (the default): the sequence of the hysteresis test switches once, at the
    first error below 1 deg/s, and never returns, not even at 10 deg/s; no return threshold needed."""
    rate, full = _ConstantLaw([1.0, 0.0, 0.0]), _ConstantLaw([0.0, 2.0, 0.0])
    switch = ModeSwitchController(rate, full, np.deg2rad(1.0))
    for k, err_deg in enumerate((5.0, 1.2, 0.9, 2.5, 3.1, 10.0, 0.5)):
        switch.compute(_state(omega=np.deg2rad([0.1, -err_deg, 0.2])), _ref(), float(k))
        assert switch.mode == ("rate" if k < 2 else "full_state"), (k, err_deg)
    assert switch.switch_log == [(2.0, "full_state")]
    with pytest.raises(ControlLawError, match="return_threshold"):
        ModeSwitchController(rate, full, np.deg2rad(1.0), one_way=False)


def test_mode_switch_metric_norm_versus_max_abs():
    """Errors 0.8 deg/s on all axes: max_abs 0.8 < 1 switches, norm 1.39 > 1 does not."""
    state = _state(omega=np.deg2rad([0.8, 0.8, 0.8]))
    by_axis = ModeSwitchController(_ConstantLaw([0, 0, 0]), _ConstantLaw([0, 0, 0]), np.deg2rad(1.0), np.deg2rad(2.0), "max_abs")
    by_norm = ModeSwitchController(_ConstantLaw([0, 0, 0]), _ConstantLaw([0, 0, 0]), np.deg2rad(1.0), np.deg2rad(2.0), "norm")
    by_axis.compute(state, _ref(), 0.0)
    by_norm.compute(state, _ref(), 0.0)
    assert by_axis.mode == "full_state" and by_norm.mode == "rate"


def test_mode_switch_full_state_from_start_and_applied_torque_forwarding():
    """full_state_from_start never enters rate mode; both laws see every applied torque; reset resets both."""
    rate, full = _ConstantLaw([1.0, 0.0, 0.0]), _ConstantLaw([0.0, 2.0, 0.0])
    switch = ModeSwitchController(rate, full, np.deg2rad(1.0), np.deg2rad(3.0), full_state_from_start=True)
    for err in (10.0, 0.1, 10.0):
        switch.compute(_state(omega=np.deg2rad([err, 0, 0])), _ref(), 0.0)
        assert switch.mode == "full_state"
        switch.record_applied(np.array([err, 0.0, 0.0]))
    assert len(rate.applied) == len(full.applied) == 3
    before = (rate.resets, full.resets)
    switch.reset()
    assert (rate.resets, full.resets) == (before[0] + 1, before[1] + 1)


def test_mode_switch_thresholds_validated():
    """return_threshold must exceed switch_threshold (hysteresis), both positive."""
    with pytest.raises(ControlLawError, match="return_threshold"):
        ModeSwitchController(_ConstantLaw([0, 0, 0]), _ConstantLaw([0, 0, 0]), 0.02, 0.01, one_way=False)
    with pytest.raises(ControlLawError, match="switch_threshold"):
        ModeSwitchController(_ConstantLaw([0, 0, 0]), _ConstantLaw([0, 0, 0]), 0.0, 0.01)


# --- sensor model --------------------------------------------------------------------------

def _true(k: int) -> HubState:
    return _state(theta=[0.01 * k, 0.0, 0.0], omega=[0.001 * k, 0.0, 0.0], t=0.01 * k)


def test_ideal_sensor_returns_true_state_copy():
    """Default sensor: measured equals true exactly, and is an independent copy."""
    sensor = SensorModel()
    true = _true(3)
    measured = sensor.measure(true)
    for name in ("q_BN", "omega_BN_B", "omega_dot_BN_B", "theta_pseudo"):
        np.testing.assert_array_equal(getattr(measured, name), getattr(true, name))
    measured.omega_BN_B[0] = 99.0
    assert true.omega_BN_B[0] != 99.0


def test_sensor_noise_statistics_and_bias():
    """N = 20000 samples: mean = bias within 5 sigma/sqrt(N); std = sigma within 5/sqrt(2N) = 2.5 %
    (the sample std has relative standard error 1/sqrt(2N) = 0.5 %). Random draws: the bounds are
    5 standard errors (per-check false-alarm probability ~6e-7 for any seed), not ten times what
    seed 11 gives (measured at most 2.0 and 1.6 standard errors)."""
    sigma_rate, sigma_angle, sigma_acc = 1e-4, 2e-4, 3e-4
    bias_rate, bias_angle = np.array([1e-3, -2e-3, 0.0]), np.array([0.0, 5e-3, -5e-3])
    sensor = SensorModel(sigma_rate, sigma_angle, sigma_acc, bias_rate, bias_angle, seed=11)
    n = 20000
    true = _state()
    samples = [sensor.measure(true) for _ in range(n)]
    for name, sigma, bias in (("omega_BN_B", sigma_rate, bias_rate), ("theta_pseudo", sigma_angle, bias_angle),
                              ("omega_dot_BN_B", sigma_acc, np.zeros(3))):
        values = np.array([getattr(s, name) for s in samples])
        assert np.all(np.abs(values.mean(axis=0) - bias) < 5 * sigma / np.sqrt(n)), name
        assert np.all(np.abs(values.std(axis=0) / sigma - 1.0) < 5 / np.sqrt(2 * n)), name
    # Per-axis noise is independent: off-diagonal correlation below 5/sqrt(N) (5 standard errors;
    # measured 1.8).
    rates = np.array([s.omega_BN_B for s in samples])
    corr = np.corrcoef(rates.T)
    assert np.max(np.abs(corr - np.diag(np.diag(corr)))) < 5 / np.sqrt(n)


def test_sensor_angle_error_rotates_quaternion_consistently():
    """The measured quaternion differs from the true one by the same body rotation as theta (round-off
    of unit quaternion products: measured 0.6 eps, bound 10 eps)."""
    sensor = SensorModel(angle_noise_std=1e-3, angle_bias=[1e-3, 0.0, -2e-3], seed=3)
    true = _state()
    true.q_BN = np.array([0.1, -0.2, 0.3, 0.9]) / np.linalg.norm([0.1, -0.2, 0.3, 0.9])
    measured = sensor.measure(true)
    delta_theta = measured.theta_pseudo - true.theta_pseudo
    delta_q = rotation_vector(quat_multiply(quat_conjugate(true.q_BN), measured.q_BN))
    np.testing.assert_allclose(delta_q, delta_theta, rtol=0, atol=10 * EPS)


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_sensor_delay_in_whole_ticks(delay):
    """With delay d, tick k sees the true state of tick max(0, k - d) (stamps and values)."""
    sensor = SensorModel(delay_ticks=delay, rate_bias=0.0)
    if delay:
        assert not sensor.is_ideal
    for k in range(8):
        measured = sensor.measure(_true(k))
        source = max(0, k - delay)
        assert measured.t == pytest.approx(0.01 * source, abs=1e-15)
        np.testing.assert_allclose(measured.omega_BN_B, _true(source).omega_BN_B, atol=0)


def test_sensor_is_deterministic_for_a_seed():
    """Same seed, same sequence (bitwise), also after reset; another seed differs."""
    def draw(seed, reset_between=False):
        sensor = SensorModel(rate_noise_std=1e-3, seed=seed)
        out = [sensor.measure(_true(k)).omega_BN_B for k in range(5)]
        if reset_between:
            sensor.reset()
            out = [sensor.measure(_true(k)).omega_BN_B for k in range(5)]
        return np.array(out)
    np.testing.assert_array_equal(draw(5), draw(5))
    np.testing.assert_array_equal(draw(5), draw(5, reset_between=True))
    assert not np.array_equal(draw(5), draw(6))


def test_sensor_parameters_validated():
    """Negative std, fractional delay, negative seed are refused naming the parameter."""
    with pytest.raises(SensorModelError, match="rate_noise_std"):
        SensorModel(rate_noise_std=-1.0)
    with pytest.raises(SensorModelError, match="delay_ticks"):
        SensorModel(delay_ticks=1.5)
    with pytest.raises(SensorModelError, match="seed"):
        SensorModel(seed=-1)


# --- gain design and parameter factory ---------------------------------------------------------

@pytest.mark.parametrize("preset", ["chaser", "stack"])
def test_designed_gains_place_poles_at_requested_frequency_and_damping(preset):
    """For each axis the closed-loop polynomials have |s| = omega_n and -Re(s)/|s| = zeta:
    PD s^2 + (K_d/J) s + K_p/J; NDI s^2 + K_d s + K_p; INDI s^2 + K_d s + K_d K_p; rate s + K_r/J.
    Round-off of np.roots' companion eigenvalues: measured <= 1 eps, bound 100 eps; rate gain exact
    (bound 10 eps)."""
    p = GAIN_PRESETS[preset]
    g = design_gains(p.inertia, p.bandwidth, p.damping, p.rate_bandwidth)
    for i in range(3):
        j = p.inertia[i]
        for coeffs in ([1, g["pd_kd"][i] / j, g["pd_kp"][i] / j], [1, g["ndi_kd"][i], g["ndi_kp"][i]],
                       [1, g["indi_kd"][i], g["indi_kd"][i] * g["indi_kp"][i]]):
            roots = np.roots(coeffs)
            np.testing.assert_allclose(np.abs(roots), p.bandwidth, rtol=100 * EPS)
            np.testing.assert_allclose(-roots.real / np.abs(roots), p.damping, rtol=100 * EPS)
        assert g["rate_kr"][i] / j == pytest.approx(p.rate_bandwidth, rel=10 * EPS)
    assert np.all(g["indi_kd"] > g["indi_kp"])  # time-scale separation: inner loop faster


def test_presets_keep_bandwidth_a_decade_below_first_bending_mode():
    """Chaser panel ~0.5 Hz, stack panel >= 0.05 Hz (brief): omega_n, omega_r and the INDI inner
    loop K_d must all stay at least 5 times below 2 pi f1."""
    for preset, f1 in (("chaser", 0.5), ("stack", 0.05)):
        p = GAIN_PRESETS[preset]
        fastest = max(p.bandwidth, p.rate_bandwidth, 2 * p.damping * p.bandwidth)
        assert fastest * 5 <= 2 * np.pi * f1
    np.testing.assert_array_equal(GAIN_PRESETS["stack"].inertia, J_STACK)


def test_factory_defaults_build_rate_then_indi_at_100_hz():
    """Empty sections give: synchronisation guidance, rate-then-INDI, +/-50 N m, ideal sensor, 0.01 s."""
    system = build_control_system({"guidance_node": {}, "controller_node": {"ros__parameters": {}}})
    assert isinstance(system.guidance, SynchronisationGuidance)
    assert isinstance(system.controller, ModeSwitchController)
    assert isinstance(system.controller.full_state_law, INDIController)
    np.testing.assert_array_equal(system.saturation.limit, [50.0, 50.0, 50.0])
    assert system.sensor.is_ideal and system.control_dt == pytest.approx(0.01)


def test_factory_overrides_reach_the_objects():
    """Explicit gains, limit, law, strategy and sensor values end up in the built objects (the
    sensor keys from the plant section: the plant emulates the sensors)."""
    system = build_control_system({
        "ffr_plant_node": {"ros__parameters": {"model": "chaser", "sensor_delay_ticks": 2,
                                               "sensor_rate_noise_std_deg_s": 0.001}},
        "guidance_node": {"profile": "reorientation", "commanded_pseudo_angles_deg": [10.0, 0.0, 0.0]},
        "controller_node": {"law": "pd", "strategy": "full_state", "pd_kp": [1.0, 2.0, 3.0],
                            "pd_feedforward": "none", "torque_limit_nm": [10.0, 25.0, 100.0],
                            "control_rate_hz": 50.0},
    })
    law = system.controller.full_state_law
    assert isinstance(law, PDController) and law.feedforward == "none"
    np.testing.assert_array_equal(law.kp, [1.0, 2.0, 3.0])
    assert system.controller.mode == "full_state"
    np.testing.assert_array_equal(system.saturation.limit, [10.0, 25.0, 100.0])
    assert system.sensor.delay_ticks == 2
    assert system.sensor.rate_noise_std == pytest.approx(np.deg2rad(0.001))
    assert system.control_dt == pytest.approx(0.02)
    np.testing.assert_allclose(system.guidance.reference(0.0).theta_R, np.deg2rad([10.0, 0.0, 0.0]))
    assert isinstance(build_controller({"strategy": "rate_only"}), RateController)


@pytest.mark.parametrize("section, params, fragment", [
    ("controller_node", {"law": "pid"}, "controller_node.law = 'pid'"),
    ("controller_node", {"strategy": 3}, "controller_node.strategy = 3"),
    ("controller_node", {"torque_limit_nm": -1.0}, "controller_node.torque_limit_nm = -1.0"),
    ("controller_node", {"pd_kp": [1.0, 2.0]}, "controller_node.pd_kp = [1.0, 2.0]"),
    ("controller_node", {"damping_ratio": 0.0}, "controller_node.damping_ratio = 0.0"),
    ("controller_node", {"switch_threshold_deg_s": 5.0, "mode_switch": "with_return"}, "controller_node.return_threshold_deg_s"),
    ("controller_node", {"control_rate_hz": 300.0}, "controller_node.control_rate_hz = 300.0"),
    ("ffr_plant_node", {"sensor_delay_ticks": 1.5}, "ffr_plant_node.sensor_delay_ticks = 1.5"),
    ("ffr_plant_node", {"sensor_rate_bias_deg_s": [0.1, 0.2]}, "ffr_plant_node.sensor_rate_bias_deg_s = [0.1, 0.2]"),
    ("controller_node", {"reference_feedforward": "yes"}, "controller_node.reference_feedforward = 'yes'"),
    ("controller_node", {"model_inertia": [1.0, 2.0, -3.0]}, "controller_node.model_inertia"),
    ("controller_node", {"torque_limt_nm": 50.0}, "unknown parameter(s) torque_limt_nm"),
    ("guidance_node", {"profile": "tumble"}, "guidance_node.profile = 'tumble'"),
    ("guidance_node", {"profile": "reorientation"}, "guidance_node.commanded_pseudo_angles_deg is required"),
    ("guidance_node", {"target_inertia": [1.0, 1.0, 5.0]}, "guidance_node.target_inertia = [1.0, 1.0, 5.0]"),
    ("guidance_node", {"target_rates_deg_s": "fast"}, "guidance_node.target_rates_deg_s = 'fast'"),
    # every key given is checked, also one the profile does not read (a bad value is a typo either way)
    ("guidance_node", {"angle_reference": "hold", "profile": "detumbling", "propagation_rtol": 1.0},
     "guidance_node.propagation_rtol = 1.0"),
    ("guidance_node", {"angle_reference": "hold", "profile": "detumbling", "propagation_rtol": 1e-9}, None),
])
def test_factory_errors_name_parameter_value_and_allowed(section, params, fragment):
    """Each bad value raises ParameterError whose message names the parameter and its value and
    says what is allowed (the last case is valid: propagation_rtol is a known key not used there)."""
    other = "guidance_node" if section == "controller_node" else "controller_node"
    if fragment is None:
        build_control_system({section: params, other: {}})
        return
    with pytest.raises(ParameterError) as info:
        build_control_system({section: params, other: {}})
    assert fragment in str(info.value)
    assert "allowed" in str(info.value)


def test_guidance_factory_builds_every_profile():
    """Each profile name builds the matching guidance class and answers reference(0)."""
    for profile, extra in (("synchronisation", {}), ("detumbling", {"angle_reference": "none"}),
                           ("detumbling_reorientation", {"commanded_pseudo_angles_deg": [0.0, 5.0, 0.0]}),
                           ("reorientation", {"commanded_pseudo_angles_deg": [0.0, 5.0, 0.0]}),
                           ("hold", {}),
                           ("slew", {"slew_target_q": [0.0, 0.1, 0.0, 1.0], "slew_rate_limit_deg_s": 1.0,
                                     "slew_accel_limit_deg_s2": 0.1}),
                           ("rate_track", {"rate_profile_deg_s": [0.0, 0.1, 0.0, 0.0]})):
        guidance = build_guidance({"profile": profile, **extra})
        guidance.observe(_state())
        assert guidance.reference(0.0).phase in ("synchronisation", "detumbling", "reorientation", "attitude_hold",
                                                 "slew", "rate_track")


@pytest.mark.parametrize("key, value", [
    ("sensor_delay_ticks", 1), ("sensor_rate_noise_std_deg_s", 0.01), ("sensor_angle_bias_deg", [0.05, 0.0, 0.0]),
    ("sensor_seed", 3),
])
def test_sensor_keys_in_the_controller_section_are_refused_naming_the_new_section(key, value):
    """The sensor model moved to the plant: a sensor_* key left in controller_node stops the build
    with a message naming the key, its value and the ffr_plant_node section (no silent ideal sensor),
    wrapped in ros__parameters or bare, and also when the plant section is fine."""
    for section in ({key: value}, {"ros__parameters": {"law": "pd", key: value}}):
        with pytest.raises(ParameterError) as info:
            build_control_system({"ffr_plant_node": {}, "guidance_node": {}, "controller_node": section})
        message = str(info.value)
        assert f"controller_node.{key} = {value!r}" in message
        assert "ffr_plant_node" in message and "allowed" in message
    with pytest.raises(ParameterError, match=f"controller_node.{key}"):
        build_controller({key: value})
    system = build_control_system({"ffr_plant_node": {key: value}, "controller_node": {}})
    assert not system.sensor.is_ideal or key == "sensor_seed"


def test_factory_accepts_topic_keys_and_refuses_node_only_keys():
    """Topic renames (``*_topic``) belong to every section's schema; a key that only the run
    scripts set on a node's command line (``wait_for_subscribers``) is refused in a file unless
    the caller declares it in extra_allowed."""
    system = build_control_system({"guidance_node": {}, "controller_node": {"torque_topic": "controller/torque"}})
    assert isinstance(system.controller, ModeSwitchController)
    with pytest.raises(ParameterError, match="controller_node.torque_topic = 'a b'"):
        build_control_system({"guidance_node": {}, "controller_node": {"torque_topic": "a b"}})
    params = {"guidance_node": {}, "controller_node": {"wait_for_subscribers": 1}}
    with pytest.raises(ParameterError, match="unknown parameter.*wait_for_subscribers"):
        build_control_system(params)
    build_control_system(params, extra_allowed=("wait_for_subscribers",))


# --- laws on the error quaternion -------------------------------------------------------------

def _turned(angle_deg: float, axis=(0.0, 0.0, 1.0), omega=(0.0, 0.0, 0.0)) -> HubState:
    from ffr.geometry.attitude import quat_from_rotation_vector
    q = quat_from_rotation_vector(np.deg2rad(angle_deg) * np.asarray(axis, float))
    return HubState(t=0.0, q_BN=q, omega_BN_B=np.array(omega, float), omega_dot_BN_B=np.zeros(3),
                    theta_pseudo=np.zeros(3))


def test_quaternion_pd_takes_the_shortest_rotation_for_q_and_minus_q():
    """Body 90 deg about z from the reference (identity): e = 2 vec(q_BR) = (0, 0, 2 sin 45 deg), so
    PD with kp = (2, 3, 4) commands -(0, 0, 4 sqrt 2) N m; -q (the same attitude) commands the same;
    350 deg about z is -10 deg, so the torque turns the body back the short way, +4 * 2 sin 5 deg.
    The pseudo angles (all zero here) play no part. Hand values to HAND."""
    law = PDController(kp=[2.0, 3.0, 4.0], kd=[1.0, 1.0, 1.0], attitude_error="quaternion")
    expected = np.array([0.0, 0.0, -4.0 * 2.0 * np.sin(np.pi / 4)])
    state = _turned(90.0)
    np.testing.assert_allclose(law.compute(state, _ref(), 0.0), expected, rtol=0, atol=HAND)
    flipped = HubState(t=0.0, q_BN=-state.q_BN, omega_BN_B=np.zeros(3), omega_dot_BN_B=np.zeros(3),
                       theta_pseudo=np.zeros(3))
    np.testing.assert_allclose(law.compute(flipped, _ref(), 0.0), expected, rtol=0, atol=HAND)
    np.testing.assert_allclose(law.compute(_turned(350.0), _ref(), 0.0),
                               [0.0, 0.0, 4.0 * 2.0 * np.sin(np.deg2rad(5.0))], rtol=0, atol=HAND)
    assert np.all(PDController(kp=1.0, kd=1.0).compute(state, _ref(), 0.0) == 0.0)  # pseudo angles: no error


def test_quaternion_rate_error_takes_the_reference_rate_in_body_axes():
    """Body 90 deg about z from R, reference turning at (1, 0, 0) rad/s in R = (0, -1, 0) in B: a body
    turning at (0, -1, 0) has no rate error, so the rate law (kr = 5) commands nothing and INDI's rate
    command u2 is exactly the reference rate in body axes plus -K_p e (e about z only)."""
    state = _turned(90.0, omega=(0.0, -1.0, 0.0))
    ref = _ref(omega=(1.0, 0.0, 0.0))
    np.testing.assert_allclose(RateController(5.0, "quaternion").compute(state, ref, 0.0), 0.0, rtol=0, atol=HAND)
    assert np.abs(RateController(5.0).compute(state, ref, 0.0)).max() == pytest.approx(5.0)  # the paper's form
    indi = INDIController(kp=2.0, kd=3.0, model_inertia=J_TEST, attitude_error="quaternion")
    np.testing.assert_allclose(indi.rate_command(state, ref), [0.0, -1.0, -2.0 * 2.0 * np.sin(np.pi / 4)],
                               rtol=0, atol=HAND)


def test_attitude_error_forms_agree_with_the_schema():
    """The laws' forms are the schema's choices (one list for the file and the code)."""
    from ffr.gnc.laws.pd import ATTITUDE_ERRORS
    from ffr.schema.scenario import CONTROLLER_SECTION
    assert set(ATTITUDE_ERRORS) == set(CONTROLLER_SECTION["attitude_error"].choices)
    with pytest.raises(ControlLawError, match="attitude_error"):
        PDController(kp=1.0, kd=1.0, attitude_error="mrp")


def test_status_reports_the_errors_the_law_acts_on():
    """controller/status carries the law's own errors: body 90 deg about z from R with pseudo angles
    of (0.1, 0, 0) and the reference turning at (1, 0, 0) rad/s in R = (0, -1, 0) in B, body rate
    (0, -1, 0): quaternion form e = (0, 0, 2 sin 45 deg) and no rate error; the paper's form
    e = theta - theta_R = (0.1, 0, 0) and omega - omega_R per component = (-1, -1, 0); a
    reference without an angle gives NaN angles and the rate error alone. Hand values to HAND."""
    from ffr.gnc.laws.pd import status_errors

    state = _turned(90.0, omega=(0.0, -1.0, 0.0))
    state = HubState(t=0.0, q_BN=state.q_BN, omega_BN_B=state.omega_BN_B, omega_dot_BN_B=np.zeros(3),
                     theta_pseudo=np.array([0.1, 0.0, 0.0]))
    ref = _ref(omega=(1.0, 0.0, 0.0))
    rate, angle = status_errors(state, ref, "quaternion")
    np.testing.assert_allclose(angle, [0.0, 0.0, 2.0 * np.sin(np.pi / 4)], rtol=0, atol=HAND)
    np.testing.assert_allclose(rate, 0.0, rtol=0, atol=HAND)
    rate, angle = status_errors(state, ref, "pseudo_angles")
    np.testing.assert_allclose(angle, [0.1, 0.0, 0.0], rtol=0, atol=HAND)
    np.testing.assert_allclose(rate, [-1.0, -1.0, 0.0], rtol=0, atol=HAND)
    rate_only = Reference(t=0.0, omega_RN_R=ref.omega_RN_R, theta_R=np.full(3, np.nan), q_RN=ref.q_RN,
                          omega_dot_RN_R=np.zeros(3), phase="rate")
    rate, angle = status_errors(state, rate_only, "quaternion")
    assert np.all(np.isnan(angle))
    np.testing.assert_allclose(rate, 0.0, rtol=0, atol=HAND)
