"""The flexible-aware detumbling law (strategy momentum_braking) and the momentum bound.

Long studies (the full detumbling, the robustness grid, Table 2) are `ffr-sim detumble-study` and
`ffr-sim campaign table2`; these tests run reduced cases only.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest

from ffr.errors import ControlLawError, ParameterError
from ffr.gnc.guidance import Reference
from ffr.gnc.laws.momentum_braking import (
    PANEL_PRESETS,
    MomentumBrakingController,
    RingPeriodEstimator,
    panel_damping_bandwidth,
    panel_mode_damping,
)
from ffr.gnc.saturation import Saturation
from ffr.loop.batch import execute
from ffr.loop.closed_loop import run_closed_loop
from ffr.loop.momentum_bound import bound_record, detumble_time_bound, invariant_time_bound
from ffr.plant.rigid import RigidPlant
from ffr.plant.sensors import SensorModel
from ffr.scenario.factory import controller_design
from ffr.scenario.parameters import build_scenario, load_parameter_file

SCENARIO = Path(__file__).resolve().parents[1] / "params" / "stack_detumbling_momentum_braking.yaml"
J_STACK = np.diag([130521.0, 27282.0, 134251.0])


class _ZeroRate:
    """The detumbling reference: zero rate, no angle."""

    def observe(self, state) -> None:
        pass

    def reset(self) -> None:
        pass

    def reference(self, t: float) -> Reference:
        return Reference(t=t, omega_RN_R=np.zeros(3), theta_R=np.full(3, np.nan), q_RN=np.array([0.0, 0.0, 0.0, 1.0]),
                         omega_dot_RN_R=np.zeros(3), phase="detumbling")


def test_rate_loop_bandwidth_is_the_one_that_damps_the_panel_most():
    """panel_damping_bandwidth (g = w_p sqrt(w_p / w_z)) is the maximum of the panel pair's damping
    over the gain (checked against the roots on a +/-30 % grid), and that damping is the
    pole-zero estimate (w_p - w_z) / (2 w_z) to 10 % (the estimate is first order in the spacing)."""
    fp, fz = PANEL_PRESETS["stack"]
    g = panel_damping_bandwidth(fp, fz)
    best = panel_mode_damping(g, fp, fz)
    for factor in (0.7, 0.85, 0.95, 1.05, 1.15, 1.3):
        assert panel_mode_damping(g * factor, fp, fz) < best
    assert best == pytest.approx((fp - fz) / (2.0 * fz), rel=0.10)
    # the paper's preset rate loop (0.03 rad/s) leaves the panel almost undamped
    assert panel_mode_damping(0.03, fp, fz) < 0.01 < best


def test_stack_panel_frequencies_come_from_the_model():
    """The preset's free-vehicle frequency is the stack's first elastic mode (modal analysis) and the
    clamped one the Euler-Bernoulli cantilever of Envisat's panel, both to 0.5 % (the preset keeps
    three digits)."""
    from ffr.engine.modal_analysis import analyse_modes
    from ffr.models.model_file import load_model

    fp, fz = PANEL_PRESETS["stack"]
    analysis = analyse_modes(load_model("stack").simulation(), count=2)
    assert analysis.frequencies_hz[0] == pytest.approx(fp, rel=5e-3)
    e_i = 1.71e11 * 0.03**4 / 12.0
    rho_a, length = 338.0 / 14.2, 14.2
    clamped = 1.8751**2 / (2.0 * math.pi) * math.sqrt(e_i / (rho_a * length**4))
    assert clamped == pytest.approx(fz, rel=5e-3)


def test_bound_is_reached_only_with_the_momentum_on_the_box_diagonal():
    """On a spherical rigid body (no gyroscopic turn) with H along (1, 1, 1), the corner torque
    -T sign(H) is along -H and the stop takes |H| / (sqrt(3) T) (the bound is tight, to the 10 ms
    sampling); with H along x alone it takes sqrt(3) times the bound (only one axis brakes)."""
    j = np.eye(3) * 1000.0
    for direction, expected_ratio in (((1.0, 1.0, 1.0), 1.0), ((1.0, 0.0, 0.0), math.sqrt(3.0))):
        omega0 = 0.02 * np.asarray(direction) / np.linalg.norm(direction)
        plant = RigidPlant(j, step=1e-3, omega0_BN_B=omega0)
        bound = detumble_time_bound(j @ omega0, 5.0)
        t, dt = 0.0, 0.01
        while np.linalg.norm(plant.hub_state().omega_BN_B) > 1e-9 and t < 3.0 * bound:
            h = j @ plant.hub_state().omega_BN_B
            # the corner, and the last step only what is left (a sampled bang-bang overshoots)
            torque = -np.minimum(5.0, np.abs(h) / dt) * np.sign(h)
            plant.advance(torque, dt)
            t += dt
        assert t == pytest.approx(expected_ratio * bound, abs=0.02)


def test_bound_holds_for_the_law_on_the_rigid_stack():
    """The law on the rigid stack (3.5 deg/s about all axes, +/-50 N m), first 60 s: the momentum
    never falls faster than ||T||_2 (the bound's premise, a physical truth for any law), and the law
    brakes at more than 1.1 T on average (more than one axis at a time, through the precession
    that turns H in the body in these first seconds: one axis alone would give at most T)."""
    omega0 = np.deg2rad([3.5, 3.5, 3.5])
    plant = RigidPlant(J_STACK, step=1e-3, omega0_BN_B=omega0)
    law = MomentumBrakingController(J_STACK, 50.0, 1.0 / 0.0669, panel_damping_bandwidth(0.0669, 0.0611), 0.01)
    ts = run_closed_loop(plant, _ZeroRate(), law, Saturation(50.0), SensorModel(), 60.0, 0.01)
    h = np.linalg.norm(ts.omega @ J_STACK, axis=1)
    rate = -np.diff(h) / np.diff(ts.t)
    assert np.max(rate) <= 50.0 * math.sqrt(3.0) * (1.0 + 1e-6)
    assert (h[0] - h[-1]) / 60.0 > 1.1 * 50.0
    # the invariant bound's premise on the same run: sqrt(Q), Q = sum (1/J_y - 1/J_i) H_i^2 (the
    # x-z face's momentum, which the y torque cannot change), falls at most
    # T sqrt(sum (1/J_y - 1/J_i)); 1e-3 relative: the plant's 1 ms integration of the gyroscopic term
    w = 1.0 / J_STACK[1, 1] - 1.0 / np.diag(J_STACK)
    sqrt_q = np.sqrt(((ts.omega @ J_STACK) ** 2) @ w)
    assert np.max(-np.diff(sqrt_q) / np.diff(ts.t)) <= 50.0 * math.sqrt(w.sum()) * (1.0 + 1e-3)
    record = bound_record(J_STACK, omega0, np.full(3, 50.0), math.radians(0.01), 600.0, 60.0)
    assert record["bound_no_tolerance_s"] == pytest.approx(133.47, abs=0.01)   # the 133.5 s
    assert not record["infeasible"]
    assert bound_record(J_STACK, omega0, np.full(3, 10.0), math.radians(0.01), 600.0, 60.0)["infeasible"]


def test_invariant_bound_counts_only_the_torque_that_can_brake_the_face():
    """The bound from the gyroscopic invariants (momentum_bound, (3)) on the rigid stack:

    * the torque about the axis of least inertia (y) cannot change Q = sum (1/J_y - 1/J_i) H_i^2:
      with y torque only (50 N m, 20 s from 3.5 deg/s about all axes, where H precesses by tens of
      degrees) Q stays put to 1e-4 relative (the 1 ms integration), while H_y and |H| fall;
    * from 3.5 deg/s about z at +/-10 N m it is sqrt(1/J_y - 1/J_z) |H_z| / (T sqrt(2/J_y - 1/J_x - 1/J_z))
      less the tolerance's residual: 578.6 s, so with the 60 s hold the 600 s cell is infeasible,
      which |H| / (sqrt(3) T) (471 s) did not show; from all axes at +/-50 N m it is 161.3 s (the
      x-z face braked at sqrt(2) T), above the 133.0 s of (2);
    * it is tight where it should be: an axisymmetric body (J_x = J_z) with H on the x-z diagonal,
      braked at the x-z corner, stops in the bound to the sampling (the y axis cannot help)."""
    omega0 = np.deg2rad([3.5, 3.5, 3.5])
    plant = RigidPlant(J_STACK, step=1e-3, omega0_BN_B=omega0)
    w = 1.0 / J_STACK[1, 1] - 1.0 / np.diag(J_STACK)
    q = [float(((J_STACK @ omega0) ** 2) @ w)]
    for _ in range(200):
        plant.advance(np.array([0.0, -50.0, 0.0]), 0.1)
        q.append(float(((J_STACK @ plant.hub_state().omega_BN_B) ** 2) @ w))
    assert np.max(np.abs(np.asarray(q) / q[0] - 1.0)) < 1e-4
    # while the torque really acts: H_y (1667 N m s) falls by more than half, |H| by 50 N m s and more
    h_end = J_STACK @ plant.hub_state().omega_BN_B
    assert h_end[1] < 0.5 * J_STACK[1, 1] * omega0[1]
    assert np.linalg.norm(h_end) < np.linalg.norm(J_STACK @ omega0) - 50.0

    c = 1.0 / np.diag(J_STACK)
    tol = math.radians(0.01)
    hz = J_STACK[2, 2] * math.radians(3.5)
    residual = math.sqrt((c[1] - c[0]) * (J_STACK[0, 0] * tol) ** 2 + (c[1] - c[2]) * (J_STACK[2, 2] * tol) ** 2)
    expected = (math.sqrt(c[1] - c[2]) * hz - residual) / (10.0 * math.sqrt(2.0 * c[1] - c[0] - c[2]))
    record = bound_record(J_STACK, np.deg2rad([0.0, 0.0, 3.5]), np.full(3, 10.0), tol, 600.0, 60.0)
    assert record["bound_invariant_s"] == pytest.approx(expected, rel=1e-9)
    assert record["bound_s"] == record["bound_invariant_s"] == pytest.approx(578.6, abs=0.1)
    assert record["bound_box_s"] == pytest.approx(471.1, abs=0.1) and record["infeasible"]
    stack = bound_record(J_STACK, omega0, np.full(3, 50.0), tol, 600.0, 60.0)
    assert stack["bound_s"] == pytest.approx(161.3, abs=0.1) and stack["bound_kind"] == "invariant"

    j = np.diag([1000.0, 200.0, 1000.0])
    omega0 = np.array([0.01, 0.0, 0.01])
    bound, _ = invariant_time_bound(j, j @ omega0, 5.0)
    plant = RigidPlant(j, step=1e-3, omega0_BN_B=omega0)
    t, dt = 0.0, 0.01
    while np.linalg.norm(plant.hub_state().omega_BN_B) > 1e-9 and t < 3.0 * bound:
        h = j @ plant.hub_state().omega_BN_B
        plant.advance(-np.minimum(5.0, np.abs(h) / dt) * np.sign(h) * np.array([1.0, 0.0, 1.0]), dt)
        t += dt
    assert t == pytest.approx(bound, abs=0.02)
    assert bound == pytest.approx(np.linalg.norm(j @ omega0) / (math.sqrt(2.0) * 5.0), rel=1e-9)


def test_ring_period_is_measured_on_the_hub_rate_and_noise_makes_none():
    """RingPeriodEstimator on a synthetic hub-rate residual: a panel ringing 20 % softer than
    designed (period 1.25 x 14.95 s), decaying at 5 % damping from 3e-4 rad/s, with the sensor
    noise model's white rate noise (1.75e-5 rad/s per 10 ms sample) and a rate offset of 1e-5 rad/s,
    is measured to 2 % (zero crossings of a low-passed signal: the filter's lag is the same at every
    crossing); the noise and offset alone, for 200 s, give no estimate (the hysteresis)."""
    design = 1.0 / 0.0669
    period = 1.25 * design
    rng = np.random.default_rng(5)
    t = np.arange(1, 15001) * 0.01
    w = 2.0 * math.pi / period
    ring = 3e-4 * np.exp(-0.05 * w * t) * np.sin(w * t)
    for signal, expect in ((ring, period), (np.zeros_like(t), None)):
        est = RingPeriodEstimator(design, 0.01, (0, 2))
        value = None
        for k in range(len(t)):
            noisy = signal[k] + 1e-5 + rng.normal(0.0, 1.75e-5, 3)
            value = est.update(np.array([noisy[0], 0.0, noisy[2]]))
        if expect is None:
            assert value is None
        else:
            assert value == pytest.approx(expect, rel=0.02)


def test_damping_gain_rises_where_the_momentum_crosses_a_braking_axis():
    """damping_scale: with H on a diagonal of the x-z face (the braking axes) the factor is 1 on
    every axis; where H crosses x (H_x = 0) x gets 1 + free_axis_boost (3) and z keeps 1; in between
    1 / share (share = sqrt(2) |H_i| / |H_xz|); the steering axis y always keeps 1; free_axis_boost
    0 gives 1 everywhere; a negative boost is refused."""
    law = MomentumBrakingController(J_STACK, 50.0, 1.0 / 0.0669, panel_damping_bandwidth(0.0669, 0.0611), 0.01)
    assert law.brake_axes == (0, 2) and law.steer_axis == 1
    assert law.damping_scale(np.array([800.0, 500.0, -800.0])) == pytest.approx([1.0, 1.0, 1.0])
    assert law.damping_scale(np.array([0.0, 500.0, -800.0])) == pytest.approx([3.0, 1.0, 1.0])
    h = np.array([math.sin(math.radians(20.0)), 0.3, math.cos(math.radians(20.0))]) * 1000.0
    share_x = math.sqrt(2.0) * math.sin(math.radians(20.0))
    assert law.damping_scale(h) == pytest.approx([1.0 / share_x, 1.0, 1.0])
    law.free_axis_boost = 0.0
    assert law.damping_scale(np.array([0.0, 500.0, -800.0])) == pytest.approx([1.0, 1.0, 1.0])
    with pytest.raises(ControlLawError, match="free_axis_boost"):
        MomentumBrakingController(J_STACK, 50.0, 15.0, 0.44, 0.01, free_axis_boost=-1.0)


def test_panel_lag_is_the_quasi_static_share_of_the_hub_rate():
    """The design's panel lag: kappa / omega_z^2 with kappa = 1 - (f_z / f_p)^2 (0.166 on the stack):
    a 50 N m ramp over one panel period shifts the x rate by 2.9e-5 rad/s (kappa dM/dt / (J_x omega_z^2)),
    only on the braking axes (x, z), and scales with the measured period squared."""
    scenario = build_scenario(load_parameter_file(SCENARIO))
    law = scenario.control.controller
    fp, fz = 0.0669, 0.0611
    kappa = 1.0 - (fz / fp) ** 2
    assert kappa == pytest.approx(0.166, abs=1e-3)
    assert law.panel_lag_s2 == pytest.approx(kappa / (2.0 * math.pi * fz) ** 2)
    law.brake_rate_B = np.full(3, 50.0 * fp)
    lag = law.panel_lag()
    assert lag[0] == pytest.approx(2.9e-5, rel=0.01)
    assert lag[1] == 0.0 and lag[2] == pytest.approx(lag[0] * J_STACK[0, 0] / J_STACK[2, 2])
    law.shaping_time_s = 1.25 / fp
    assert law.panel_lag()[0] == pytest.approx(1.25**2 * lag[0])


def test_torque_is_ramped_and_stays_in_the_box():
    """From rest of torque, the braking rises at most rise_factor T / T_r per second plus the damping
    torque, stays within the limit, and the square-root branch brings it to zero with H (no overshoot
    beyond the rate loop's linear zone): on the rigid stack from 0.5 deg/s the torque ends below
    1 N m and the rate below 0.01 deg/s within 60 s."""
    omega0 = np.deg2rad([0.5, 0.5, 0.5])
    plant = RigidPlant(J_STACK, step=1e-3, omega0_BN_B=omega0)
    t_r = 1.0 / 0.0669
    law = MomentumBrakingController(J_STACK, 50.0, t_r, panel_damping_bandwidth(0.0669, 0.0611), 0.01)
    ts = run_closed_loop(plant, _ZeroRate(), law, Saturation(50.0), SensorModel(), 60.0, 0.01)
    m = ts.torque_applied
    assert np.max(np.abs(m)) <= 50.0 + 1e-9
    slope = np.abs(np.diff(m[:, [0, 2]], axis=0)) / 0.01
    # rigid plant: the damping torque is only the observer's round-off, so the rise is the slew limit
    assert np.max(slope) <= law.rise_factor * 50.0 / t_r * 1.01
    assert np.max(np.abs(m[-1])) < 1.0
    assert np.max(np.abs(np.rad2deg(ts.omega[-1]))) < 0.01


def test_braking_ends_in_two_half_steps_that_leave_the_mode_still_and_end_sooner():
    """The zero-vibration ending on the rigid stack from 0.5 deg/s about all axes: on each braking axis
    the torque's last fall from T to 0 is two steps whose starts are half a shaping period apart, so
    the vibration they leave in the mode they are shaped for, the panel ringing at 1 / T_r with the
    closed loop's damping zeta, |sum dM e^((zeta w + i w_d) t)| / (T e^(zeta w t_end)) (a share of
    what a step of T at the end would leave), is below 3 % (exact for the two steps; 3 % allows the
    rate loop's last N m and the 10 ms ticks), against 7 % for the same steps on an undamped mode
    (the step sizes, 0.54 and 0.46 T, are the damped mode's); and the rates are within
    0.01 deg/s sooner than with the one-period ramp (``ending="ramp"``), by at least 0.5 s: the ramp
    costs T_r / 2 = 7.5 s of braking at the limit, of which the tolerance hides the last
    sqrt(2 h T_r / T) = 3.7 s (h = J_x 0.01 deg/s = 23 N m s), the two steps T_r / 4 + tau / 2 = 4.2 s
    (tau = T_r / 16, the law's rise), of which it hides part of the last step: 0.7 s sooner measured
    (deterministic; the same with tau = T_r / 8), 0.5 s asserted."""
    omega0 = np.deg2rad([0.5, 0.5, 0.5])
    t_r = 1.0 / 0.0669
    settle = {}
    for ending in ("zero_vibration", "ramp"):
        plant = RigidPlant(J_STACK, step=1e-3, omega0_BN_B=omega0)
        law = MomentumBrakingController(J_STACK, 50.0, t_r, panel_damping_bandwidth(0.0669, 0.0611), 0.01,
                                        ending=ending, ending_damping=panel_mode_damping(0.44, 0.0669, 0.0611))
        ts = run_closed_loop(plant, _ZeroRate(), law, Saturation(50.0), SensorModel(), 60.0, 0.01)
        fast = np.flatnonzero(np.max(np.abs(np.rad2deg(ts.omega)), axis=1) >= 0.01)
        settle[ending] = ts.t[fast[-1] + 1]
        if ending == "zero_vibration":
            m = ts.torque_applied
            for axis in (0, 2):
                # the ending: from the last tick at the limit on (within 0.1 N m: on the rigid plant
                # the damping torque is the observer's round-off, a few 0.01 N m)
                start = np.flatnonzero(np.abs(m[:, axis]) >= 50.0 - 0.1)[-1]
                dm = np.diff(m[start:, axis])
                t = ts.t[start + 1:]
                w = 2.0 * math.pi / t_r
                zeta = law.ending_damping
                decay = np.exp(zeta * w * (t - t[-1]))
                residual = abs(np.sum(dm * decay * np.exp(1j * w * math.sqrt(1.0 - zeta**2) * t))) / 50.0
                assert residual < 0.03, (axis, residual)
                undamped = abs(np.sum(dm * np.exp(1j * w * t))) / 50.0
                assert undamped > 0.05
                # the dwell between the steps: near u_d = T K / (1 + K), not a ramp through it
                level = np.abs(m[start:, axis])
                k = math.exp(-law.ending_damping * math.pi / math.sqrt(1.0 - law.ending_damping ** 2))
                dwell = np.abs(level - 50.0 * k / (1.0 + k)) < 1.0
                assert np.sum(dwell) * 0.01 > 0.3 * t_r
    assert settle["zero_vibration"] <= settle["ramp"] - 0.5, settle


def test_scenario_file_builds_the_law_and_bad_designs_are_refused():
    """params/stack_detumbling_momentum_braking.yaml builds the law with the stack's panel design
    (one panel period, the panel-damping bandwidth); a clamped frequency above the free one and a
    preset without panel data are refused naming the key."""
    scenario = build_scenario(load_parameter_file(SCENARIO))
    law = scenario.control.controller
    assert isinstance(law, MomentumBrakingController)
    assert law.shaping_time_s == pytest.approx(1.0 / 0.0669)
    assert law.rate_bandwidth == pytest.approx(panel_damping_bandwidth(0.0669, 0.0611))
    assert scenario.control.gains["panel_damping_ratio"][0] > 0.04
    with pytest.raises(ParameterError, match="panel_clamped_frequency_hz"):
        controller_design({"strategy": "momentum_braking", "gain_preset": "stack",
                           "panel_frequency_hz": 0.05, "panel_clamped_frequency_hz": 0.06})
    with pytest.raises(ParameterError, match="panel_frequency_hz is required"):
        controller_design({"strategy": "momentum_braking", "gain_preset": "chaser"})


def test_reduced_flexible_detumbling_with_delay_noise_and_a_stiffer_panel():
    """A reduced case on the flexible stack: 0.5 deg/s about all axes, 50 ms sensor delay, rate /
    angle / acceleration noise, and a panel 20 % above the design frequency (Young's modulus x 1.44),
    the law designed for the nominal panel. It settles (rates within 0.01 deg/s held 20 s, a shortened
    hold for the test), no sooner than the bound of its summary, the panel tip ends below 10 mm,
    and the summary carries the bound and the ratio. The full runs (3.5 deg/s, the panel +/-20 %
    with and without delay and noise) are bench/bench_detumble.py, docs/scenarios.md."""
    params = copy.deepcopy(load_parameter_file(SCENARIO))
    plant = params["ffr_plant_node"]
    plant = plant.get("ros__parameters", plant)
    plant.update(initial_rates_deg_s=[0.5, 0.5, 0.5], duration_s=70.0, settle_hold_s=20.0,
                 young_modulus=1.71e11 * 1.44, sensor_delay_ticks=5, sensor_rate_noise_std_deg_s=0.001,
                 sensor_angle_noise_std_deg=0.002, sensor_accel_noise_std_deg_s2=0.001, sensor_seed=3)
    result = execute(build_scenario(params))
    s = result.summary
    assert s["settled"], s["note"]
    # (|J omega_0| - ||J||_2 sqrt(3) 0.01 deg/s) / (sqrt(3) 50 N m), the model's J being Eq. 20's to 1e-6
    h0 = np.linalg.norm(J_STACK @ np.deg2rad([0.5, 0.5, 0.5]))
    residual = 134251.0 * math.sqrt(3.0) * math.radians(0.01)
    assert s["detumble_bound"]["bound_box_s"] == pytest.approx((h0 - residual) / (math.sqrt(3.0) * 50.0), rel=1e-4)
    # the invariant bound (the x-z face at about sqrt(2) T) is the larger one here
    assert s["detumble_bound_s"] == s["detumble_bound"]["bound_invariant_s"] > s["detumble_bound"]["bound_box_s"]
    assert s["settle_time_s"] >= s["detumble_bound_s"]
    assert s["settle_to_bound_ratio"] == pytest.approx(s["settle_time_s"] / s["detumble_bound_s"])
    tip = max(float(np.linalg.norm(v[-1])) for v in result.series.tip_deflections.values())
    assert tip < 0.01, s
