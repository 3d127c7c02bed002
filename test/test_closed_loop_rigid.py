"""Rigid plant physics and the sampled closed loop on it (synchronisation, detumbling)."""

from __future__ import annotations

import numpy as np
import pytest

from ffr.geometry.attitude import quat_from_rotation_vector
from ffr.loop.closed_loop import ClosedLoopError, SettlingCriterion, run_closed_loop, summarise
from ffr.loop.timeseries import TimeSeries
from ffr.scenario.factory import GAIN_PRESETS, J_CHASER, J_STACK, build_control_system, design_gains
from ffr.gnc.guidance import DetumblingGuidance, SynchronisationGuidance
from ffr.gnc.laws.indi import INDIController
from ffr.gnc.mode_switch import ModeSwitchController
from ffr.gnc.laws.ndi import NDIController
from ffr.gnc.laws.pd import PDController
from ffr.plant.interface import HubState, Plant
from ffr.gnc.laws.rate import RateController
from ffr.plant.rigid import RigidPlant, RigidPlantError
from ffr.gnc.saturation import Saturation
from ffr.plant.sensors import SensorModel

# Physics tolerances: at most ten times the error measured when they were set (noted beside each),
# or, where that error is round-off, a stated number of eps times the quantity's scale.
EPS = float(np.finfo(float).eps)
SYNC_RATES = np.deg2rad([3.5, 3.5, 3.5])
CHASER = GAIN_PRESETS["chaser"]
GAINS = design_gains(CHASER.inertia, CHASER.bandwidth, CHASER.damping, CHASER.rate_bandwidth)


def _switching(law, from_start: bool = False) -> ModeSwitchController:
    return ModeSwitchController(
        RateController(GAINS["rate_kr"]), law, np.deg2rad(CHASER.switch_threshold_deg_s),
        np.deg2rad(CHASER.return_threshold_deg_s), full_state_from_start=from_start,
    )


def _sync_run(controller, t_end: float, control_dt: float = 0.01, sensor: SensorModel | None = None) -> TimeSeries:
    return run_closed_loop(RigidPlant(J_CHASER), SynchronisationGuidance(SYNC_RATES), controller,
                           Saturation(50.0), sensor or SensorModel(), t_end, control_dt)


# --- rigid plant ---------------------------------------------------------------------------

def test_rigid_plant_satisfies_plant_protocol_and_starts_at_rest_state():
    """RigidPlant is a Plant; initial omega_dot is the torque-free Euler acceleration (measured exact;
    bound 10 eps of its 3e-4 rad/s^2)."""
    omega0 = np.array([0.01, -0.02, 0.03])
    plant = RigidPlant(J_CHASER, omega0_BN_B=omega0)
    assert isinstance(plant, Plant)
    state = plant.hub_state()
    expected = -np.cross(omega0, J_CHASER * omega0) / J_CHASER
    np.testing.assert_allclose(state.omega_dot_BN_B, expected, rtol=0, atol=10 * EPS * np.abs(expected).max())
    assert plant.panel_tips() == {}


def test_torque_free_rigid_plant_conserves_momentum_and_energy():
    """Torque-free tumbling (3.5 deg/s all axes) for 120 s at 1 ms: H_N and T constant up to the
    rounding accumulated over 120 000 steps (RK4 local error ~ (omega h)^5 ~ 1e-21 per step, far
    below it): measured 1.3e-13 (567 eps) and 3.1e-14 (140 eps), bounds 1e-12 and 2.5e-13."""
    plant = RigidPlant(J_CHASER, omega0_BN_B=SYNC_RATES)
    h0, e0 = plant.angular_momentum_N(), plant.energy()["kinetic"]
    for _ in range(120):
        plant.advance(np.zeros(3), 1.0)
        assert np.linalg.norm(plant.angular_momentum_N() - h0) < 1e-12 * np.linalg.norm(h0)
        assert abs(plant.energy()["kinetic"] - e0) < 2.5e-13 * e0


def test_constant_torque_about_principal_axis_from_rest_is_exact():
    """From rest, M about z: omega_z = M t / J_z, theta_z = M t^2 / (2 J_z) (trapezoid exact for
    linear rates), q = rotation by theta_z about z, to the rounding of 10 000 steps (measured 1.0e-14,
    6.4e-15, 5.5e-15 absolute on 0.089 rad/s, 0.45 rad and a unit quaternion; bounds 1e-13, 5e-14,
    5e-14); work = kinetic energy (trapezoid of the power over 10 000 steps: measured 2.2e-13
    relative, bound 2e-12)."""
    plant = RigidPlant(J_CHASER)
    torque = np.array([0.0, 0.0, 5.0])
    plant.advance(torque, 10.0)
    state = plant.hub_state()
    jz, t = J_CHASER[2], 10.0
    np.testing.assert_allclose(state.omega_BN_B, [0.0, 0.0, 5.0 * t / jz], rtol=0, atol=1e-13)
    np.testing.assert_allclose(state.theta_pseudo, [0.0, 0.0, 5.0 * t * t / (2 * jz)], rtol=0, atol=5e-14)
    np.testing.assert_allclose(state.q_BN, quat_from_rotation_vector([0.0, 0.0, 5.0 * t * t / (2 * jz)]), rtol=0,
                               atol=5e-14)
    np.testing.assert_allclose(state.omega_dot_BN_B, [0.0, 0.0, 5.0 / jz], atol=1e-15)
    energy = plant.energy()
    assert energy["external_work"] == pytest.approx(energy["kinetic"], rel=2e-12)
    assert state.t == pytest.approx(10.0, abs=1e-12)


def test_energy_balance_under_general_torque():
    """Tumbling under a torque that is held per period and varies between periods: total =
    kinetic - external work stays at its initial value to 5e-14 of the largest energy term
    (rounding of 2000 periods: measured 6.1e-15 = 28 eps)."""
    plant = RigidPlant(J_CHASER, omega0_BN_B=SYNC_RATES)
    e0 = plant.energy()["total"]
    largest = 0.0
    for k in range(2000):
        plant.advance(np.array([20.0 * np.sin(0.01 * k), -10.0, 15.0 * np.cos(0.02 * k)]), 0.01)
        energy = plant.energy()
        largest = max(largest, abs(energy["kinetic"]), abs(energy["external_work"]))
    assert abs(plant.energy()["total"] - e0) < 5e-14 * largest


def test_advance_is_the_same_in_one_call_or_in_sub_steps():
    """Holding a torque for 10 ms in one call equals ten 1 ms calls (same RK4 steps, 1e-15)."""
    a, b = RigidPlant(J_CHASER, omega0_BN_B=SYNC_RATES), RigidPlant(J_CHASER, omega0_BN_B=SYNC_RATES)
    torque = np.array([3.0, -4.0, 5.0])
    a.advance(torque, 0.01)
    for _ in range(10):
        b.advance(torque, 0.001)
    sa, sb = a.hub_state(), b.hub_state()
    for name in ("q_BN", "omega_BN_B", "theta_pseudo", "omega_dot_BN_B"):
        np.testing.assert_allclose(getattr(sa, name), getattr(sb, name), rtol=0, atol=1e-15)


def test_advance_refuses_fractional_steps_and_bad_torque():
    """Durations that are not whole plant steps, and NaN torques, are refused."""
    plant = RigidPlant(J_CHASER)
    with pytest.raises(RigidPlantError, match="duration"):
        plant.advance(np.zeros(3), 0.0015)
    with pytest.raises(RigidPlantError, match="torque_B"):
        plant.advance(np.array([np.nan, 0.0, 0.0]), 0.01)
    with pytest.raises(RigidPlantError, match="inertia"):
        RigidPlant([1.0, 2.0, -3.0])


# --- zero-order hold timing ------------------------------------------------------------------

class _RecordingPlant:
    """Wraps a rigid plant and logs (time, torque, duration) of every advance call."""

    def __init__(self, plant: RigidPlant) -> None:
        self.plant = plant
        self.calls: list[tuple[float, np.ndarray, float]] = []

    def hub_state(self) -> HubState:
        return self.plant.hub_state()

    def advance(self, torque_B, duration) -> None:
        self.calls.append((self.plant.t, np.array(torque_B), float(duration)))
        self.plant.advance(torque_B, duration)

    def energy(self):
        return self.plant.energy()

    def panel_tips(self):
        return {}


def test_zero_order_hold_one_torque_per_control_period_from_t0():
    """Torque is handed to the plant once per 10 ms tick, at t = k 0.01 s starting at 0, held for
    exactly 0.01 s, equal to the recorded applied torque; the first command is the rate law's
    -K_r (omega_0 - omega_R(0)) at t = 0 (1e-12)."""
    plant = _RecordingPlant(RigidPlant(J_CHASER))
    ts = run_closed_loop(plant, SynchronisationGuidance(SYNC_RATES), _switching(INDIController(GAINS["indi_kp"], GAINS["indi_kd"], J_CHASER)),
                         Saturation(50.0), SensorModel(), 0.5)
    assert len(plant.calls) == 50 and ts.t.size == 51
    for k, (t, torque, duration) in enumerate(plant.calls):
        assert t == pytest.approx(0.01 * k, abs=1e-12)
        assert duration == pytest.approx(0.01, abs=1e-15)
        np.testing.assert_array_equal(torque, ts.torque_applied[k])
    assert ts.t[0] == 0.0
    np.testing.assert_allclose(ts.torque_cmd[0], -GAINS["rate_kr"] * (0.0 - SYNC_RATES), atol=1e-12)
    # The command moves between ticks (the plant and reference move), so the hold is not trivial.
    assert np.all(np.any(np.diff(ts.torque_applied[:-1], axis=0) != 0.0, axis=1))


def test_closed_loop_refuses_non_whole_number_of_ticks():
    """t_end must be a whole number of control periods."""
    with pytest.raises(ClosedLoopError, match="t_end"):
        _sync_run(RateController(GAINS["rate_kr"]), 1.005)


# --- synchronisation on the rigid chaser ------------------------------------------------------

@pytest.fixture(scope="module")
def indi_runs():
    """INDI, full state from the start, perfect model, ideal sensors, 120 s at 100 Hz and 200 Hz."""
    runs = {}
    for dt in (0.01, 0.005):
        law = INDIController(GAINS["indi_kp"], GAINS["indi_kd"], J_CHASER)
        runs[dt] = _sync_run(_switching(law, from_start=True), 120.0, dt)
    return runs


def _steady_angle_error(ts: TimeSeries, t_from: float) -> np.ndarray:
    window = ts.t >= t_from
    return np.max(np.abs(ts.theta - ts.theta_ref)[window], axis=0)


def test_indi_steady_state_error_is_the_sampling_error(indi_runs):
    """INDI with a perfect rigid model leaves only the zero-order-hold error: the held torque lags
    the torque the reference needs, M_req = J wd_R + w_R x J w_R, by dt/2 on average, a quasi-static
    disturbance (dt/2) dM_req/dt against the loop stiffness J omega_n^2. So, per axis, for t >= 60 s:
    error <= 1.1 x (dt/2) max|dM_req/dt| / (J omega_n^2) and >= 0.8 x that (it is this effect;
    measured 0.90-0.96 x on the three axes at both rates), and halving dt halves the error (ratio
    measured 1.9992, bound 2 +/- 0.008). At 100 Hz this is about 1e-3 deg (measured 1.3e-3)."""
    guidance = SynchronisationGuidance(SYNC_RATES)
    t = np.arange(60.0, 120.0, 0.01)
    refs = [guidance.reference(float(x)) for x in t]
    m_req = np.array([J_CHASER * r.omega_dot_RN_R + np.cross(r.omega_RN_R, J_CHASER * r.omega_RN_R) for r in refs])
    m_rate = np.max(np.abs(np.gradient(m_req, 0.01, axis=0)), axis=0)
    errors = {}
    for dt, ts in indi_runs.items():
        estimate = (dt / 2) * m_rate / (J_CHASER * CHASER.bandwidth**2)
        errors[dt] = _steady_angle_error(ts, 60.0)
        assert np.all(errors[dt] <= 1.1 * estimate), (dt, errors[dt], estimate)
        assert np.all(errors[dt] >= 0.8 * estimate), (dt, errors[dt], estimate)
    ratio = errors[0.01] / errors[0.005]
    assert np.all(np.abs(ratio - 2.0) < 0.008), ratio
    assert np.max(np.rad2deg(errors[0.01])) < 2e-3


def test_indi_and_ndi_coincide_on_rigid_plant_with_perfect_model():
    """On the rigid plant the measured omega_dot_0 is exactly J^-1 (M_c0 - w x J w), so INDI (Eq. 36)
    and NDI (Eq. 28) with K_p,NDI = K_d K_p command the same torques: equal to 3e-13 N m over 30 s
    of rate-then-full-state synchronisation (rounding accumulates over 3000 ticks: measured 4.0e-14
    on torques up to 43 N m)."""
    indi = _sync_run(_switching(INDIController(GAINS["indi_kp"], GAINS["indi_kd"], J_CHASER)), 30.0)
    ndi = _sync_run(_switching(NDIController(GAINS["indi_kd"] * GAINS["indi_kp"], GAINS["indi_kd"], J_CHASER)), 30.0)
    np.testing.assert_allclose(indi.torque_applied, ndi.torque_applied, rtol=0, atol=3e-13)
    np.testing.assert_array_equal(indi.mode, ndi.mode)


@pytest.mark.parametrize("law_name", ["pd", "indi"])
def test_rate_then_full_state_synchronises_within_50_nm(law_name):
    """The paper's successful case: rigid chaser, target at 3.5 deg/s about all axes, rate control
    then full state, +/-50 N m. Built from parameters (the factory defaults for the chaser; PD with
    its reference feed-forward). Settled by the written criterion within a 120 s run (so the hold
    of 60 s is met by 60 s; measured 28.0 s PD, 24.7 s INDI), torque never beyond the limit, one
    switch to full state; energy balance to the rounding of 12 000 RK4 steps (measured 3.2e-14,
    bound 3e-13)."""
    system = build_control_system({"guidance_node": {"profile": "synchronisation"},
                                   "controller_node": {"law": law_name, "strategy": "rate_then_full_state"}})
    ts = run_closed_loop(RigidPlant(J_CHASER), system.guidance, system.controller, system.saturation,
                         system.sensor, 120.0, system.control_dt)
    summary = summarise(ts)
    assert summary["settled"], summary
    assert summary["settle_time_s"] <= 60.0
    assert summary["peak_torque_nm"] <= 50.0
    assert ts.mode[0] == "rate" and ts.mode[-1] == "full_state"
    assert [m for _, m in system.controller.switch_log] == ["full_state"]
    assert summary["energy_drift_rel"] < 3e-13


def test_pd_without_feedforward_keeps_the_quasi_static_tracking_error():
    """Eq. (27) alone cannot follow the tumbling target to 0.1 deg at this bandwidth: it lags by
    about max|M_req| / K_p per axis (the reference varies at ~0.05 rad/s, far below omega_n = 0.3,
    so the response is quasi-static). Measured error over t >= 100 s must agree with that
    estimate within 5 % (measured within 1.0 %), and the run must not count as settled."""
    law = PDController(GAINS["pd_kp"], GAINS["pd_kd"], feedforward="none")
    ts = _sync_run(_switching(law), 200.0)
    guidance = SynchronisationGuidance(SYNC_RATES)
    window = ts.t >= 100.0
    refs = [guidance.reference(float(x)) for x in ts.t[window]]
    m_req = np.array([J_CHASER * r.omega_dot_RN_R + np.cross(r.omega_RN_R, J_CHASER * r.omega_RN_R) for r in refs])
    estimate = np.max(np.abs(m_req), axis=0) / GAINS["pd_kp"]
    measured = _steady_angle_error(ts, 100.0)
    np.testing.assert_allclose(measured, estimate, rtol=0.05)
    assert not summarise(ts)["settled"]


def test_noisy_delayed_run_is_deterministic_and_still_bounded():
    """With rate/angle/acceleration noise, bias and a 2-tick delay: two runs with one seed are
    identical bitwise, and the loop stays stable (final rate error below 0.5 deg/s: a stability
    bound, not an accuracy one; measured 0.457 for seed 42 and 0.40-0.46 for seeds 1-5)."""
    def run():
        sensor = SensorModel(rate_noise_std=np.deg2rad(0.001), angle_noise_std=np.deg2rad(0.002),
                             accel_noise_std=1e-5, rate_bias=np.deg2rad(0.0005), delay_ticks=2, seed=42)
        law = INDIController(GAINS["indi_kp"], GAINS["indi_kd"], J_CHASER)
        return _sync_run(_switching(law), 40.0, sensor=sensor)
    a, b = run(), run()
    np.testing.assert_array_equal(a.torque_applied, b.torque_applied)
    np.testing.assert_array_equal(a.omega, b.omega)
    assert summarise(a)["final_rate_error_deg_s"] < 0.5


# --- detumbling the rigid stack --------------------------------------------------------------

def test_rigid_stack_detumbles_with_rate_control_only():
    """Rigid stack (Eq. 20) at 1.5 deg/s about all axes, P rate control, +/-50 N m, no angle
    reference: settles on rate alone within 300 s; the limit saturates at the start (momentum
    |J w| ~ 3.5e3 N m s against 50 N m), and the angle error is not judged (NaN)."""
    system = build_control_system({
        "guidance_node": {"profile": "detumbling", "angle_reference": "none"},
        "controller_node": {"strategy": "rate_only", "gain_preset": "stack"},
    })
    plant = RigidPlant(J_STACK, omega0_BN_B=np.deg2rad([1.5, 1.5, 1.5]))
    ts = run_closed_loop(plant, system.guidance, system.controller, system.saturation, system.sensor, 300.0)
    summary = summarise(ts)
    assert summary["settled"], summary
    assert summary["saturation_fraction"] > 0.0 and summary["peak_torque_nm"] == pytest.approx(50.0)
    assert np.isnan(summary["final_angle_error_deg"])
    assert isinstance(system.guidance, DetumblingGuidance)


# --- summary logic ---------------------------------------------------------------------------

def _synthetic(t: np.ndarray, rate_err_deg_s: np.ndarray, angle_err_deg: np.ndarray) -> TimeSeries:
    n = t.size
    zeros = np.zeros((n, 3))
    q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    return TimeSeries(
        t=t, omega=np.deg2rad(rate_err_deg_s)[:, None] * np.ones((1, 3)), theta=np.deg2rad(angle_err_deg)[:, None] * np.ones((1, 3)),
        q=q, omega_ref=zeros, theta_ref=zeros.copy(), q_ref=q, attitude_error=zeros, torque_cmd=zeros,
        torque_applied=zeros, saturated=np.zeros((n, 3), bool), mode=np.array(["full_state"] * n),
        phase=np.array(["test"] * n),
    )


def test_summary_settle_time_is_start_of_final_held_interval():
    """Errors leave tolerance once (t in [20, 30)) and stay inside from 30 s to the 100 s end:
    settled, settle_time 30 s; with a 80 s hold requirement the same run is not settled."""
    t = np.arange(0.0, 100.01, 0.5)
    rate = np.where((t >= 20) & (t < 30), 0.02, 0.001)
    angle = np.where(t < 5, 1.0, 0.01)
    summary = summarise(_synthetic(t, rate, angle))
    assert summary["settled"] and summary["settle_time_s"] == pytest.approx(30.0)
    strict = summarise(_synthetic(t, rate, angle), SettlingCriterion(hold_s=80.0))
    assert not strict["settled"] and np.isnan(strict["settle_time_s"]) and "70" in strict["note"]


def test_summary_short_run_is_not_settled_and_says_why():
    """A 30 s run inside tolerance throughout cannot show a 60 s hold: settled False, note says so."""
    t = np.arange(0.0, 30.01, 0.5)
    summary = summarise(_synthetic(t, np.zeros_like(t), np.zeros_like(t)))
    assert not summary["settled"] and "shorter than the required hold" in summary["note"]
