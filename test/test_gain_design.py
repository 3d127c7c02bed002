"""Gains designed from the plant model's inertia (``gain_preset: model``), and closed loops on a
rigid body that is neither the chaser nor the stack.

Tolerances: pole placement to 1e-9 relative (np.roots / eigvals of 2x2 and 6x6 problems: round-off
measured below 1e-15); closed-loop bounds are stated beside each test with what was measured.
"""

from __future__ import annotations

import numpy as np
import pytest

from ffr.errors import ParameterError
from ffr.geometry.attitude import quat_conjugate, quat_from_rotation_vector, quat_multiply, rotation_vector
from ffr.gnc.gain_design import GAIN_PRESETS, J_CHASER, design_gains, design_inertia
from ffr.gnc.laws.pd import PDController
from ffr.gnc.laws.rate import RateController
from ffr.loop.closed_loop import run_closed_loop, summarise
from ffr.plant.rigid import RigidPlant
from ffr.scenario.factory import build_control_system, controller_design

J_ANY = np.diag([800.0, 700.0, 500.0])  # kg m^2: an arbitrary vehicle, principal axes = body axes
J_COUPLED = np.array([[800.0, 40.0, -25.0], [40.0, 700.0, 30.0], [-25.0, 30.0, 500.0]])
DESIGN = {"gain_preset": "model", "bandwidth_rad_s": 0.2, "damping_ratio": 0.7, "rate_bandwidth_rad_s": 0.15,
          "switch_threshold_deg_s": 0.5, "return_threshold_deg_s": 1.0}


def _frequency_and_damping(roots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.abs(roots), -roots.real / np.abs(roots)


# --- pole placement ------------------------------------------------------------------------------------

@pytest.mark.parametrize("law", ["pd", "ndi", "indi"])
def test_model_gains_place_the_rigid_per_axis_poles(law):
    """gain_preset model with the plant model's inertia diag(800, 700, 500): on each axis the rigid
    closed loop's characteristic roots have |s| = omega_n and -Re(s)/|s| = zeta to 1e-9 (PD:
    J s^2 + K_d s + K_p; NDI: s^2 + K_d s + K_p; INDI: s^2 + K_d s + K_d K_p), and the rate loop's
    root is -K_r / J = -omega_r. The recorded gains are those of the built laws."""
    controller, gains = controller_design(dict(DESIGN, law=law), model_inertia=J_ANY)
    wn, zeta, wr = 0.2, 0.7, 0.15
    kp, kd = np.array(gains[f"{law}_kp"]), np.array(gains[f"{law}_kd"])
    np.testing.assert_array_equal(controller.full_state_law.kp, kp)
    np.testing.assert_array_equal(controller.full_state_law.kd, kd)
    np.testing.assert_array_equal(controller.rate_law.kr, gains["rate_kr"])
    for i in range(3):
        j = J_ANY[i, i]
        coeffs = {"pd": [j, kd[i], kp[i]], "ndi": [1.0, kd[i], kp[i]], "indi": [1.0, kd[i], kd[i] * kp[i]]}[law]
        freq, damp = _frequency_and_damping(np.roots(coeffs))
        np.testing.assert_allclose(freq, wn, rtol=1e-9)
        np.testing.assert_allclose(damp, zeta, rtol=1e-9)
        assert gains["rate_kr"][i] / j == pytest.approx(wr, rel=1e-9)
    assert gains["design_inertia_kg_m2"] == [800.0, 700.0, 500.0]
    assert gains["bandwidth_rad_s"] == [0.2] and gains["damping_ratio"] == [0.7]
    assert gains["rate_bandwidth_rad_s"] == [0.15]


def test_products_of_inertia_move_the_pd_poles_as_documented():
    """A non-diagonal tensor: the gains use its diagonal D in body axes; the rigid PD loop
    J e'' + K_d e' + K_p e = 0 then has modes at omega_n / sqrt(mu_k) with damping zeta / sqrt(mu_k),
    mu_k the eigenvalues of D^-1/2 J D^-1/2 (docs/control.md). The 6 eigenvalues of the loop's
    state matrix agree with that to 1e-9; with J diagonal every mu_k = 1 (exact placement)."""
    controller, gains = controller_design(dict(DESIGN, law="pd"), model_inertia=J_COUPLED)
    np.testing.assert_array_equal(gains["design_inertia_kg_m2"], np.diag(J_COUPLED))
    np.testing.assert_array_equal(np.reshape(gains["model_inertia_kg_m2"], (3, 3)), J_COUPLED)
    np.testing.assert_array_equal(controller.full_state_law.model_inertia, J_COUPLED)  # the law: full tensor
    kp, kd = np.diag(gains["pd_kp"]), np.diag(gains["pd_kd"])
    j_inv = np.linalg.inv(J_COUPLED)
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-j_inv @ kp, -j_inv @ kd]])
    freq, damp = _frequency_and_damping(np.linalg.eigvals(a))
    d = np.diag(1.0 / np.sqrt(np.diag(J_COUPLED)))
    mu = np.linalg.eigvalsh(d @ J_COUPLED @ d)
    order = np.argsort(freq)
    np.testing.assert_allclose(freq[order], np.repeat(np.sort(0.2 / np.sqrt(mu)), 2), rtol=1e-9)
    np.testing.assert_allclose(damp[order], np.repeat(0.7 / np.sqrt(mu[np.argsort(0.2 / np.sqrt(mu))]), 2), rtol=1e-9)
    assert np.max(np.abs(mu - 1.0)) < 0.1  # mu in 0.90-1.06 here: the modes stay within 6 % of omega_n


def test_model_preset_with_chaser_inertia_and_bandwidths_is_the_chaser_preset():
    """gain_preset model, given the chaser's inertia (Eq. 18) as the plant model's and the chaser's
    bandwidth, damping and thresholds, builds the chaser preset's controller: equal gain records and
    equal law gains, for every law and strategy."""
    chaser = GAIN_PRESETS["chaser"]
    model = {"gain_preset": "model", "bandwidth_rad_s": chaser.bandwidth, "damping_ratio": chaser.damping,
             "rate_bandwidth_rad_s": chaser.rate_bandwidth, "switch_threshold_deg_s": chaser.switch_threshold_deg_s,
             "return_threshold_deg_s": chaser.return_threshold_deg_s}
    for law in ("pd", "ndi", "indi"):
        for strategy in ("rate_then_full_state", "full_state", "rate_only"):
            a, gains_a = controller_design({"law": law, "strategy": strategy}, model_inertia=np.diag(J_CHASER))
            b, gains_b = controller_design(dict(model, law=law, strategy=strategy), model_inertia=np.diag(J_CHASER))
            assert gains_a == gains_b
            if strategy == "rate_only":
                np.testing.assert_array_equal(a.kr, b.kr)
                continue
            np.testing.assert_array_equal(a.full_state_law.kp, b.full_state_law.kp)
            np.testing.assert_array_equal(a.full_state_law.kd, b.full_state_law.kd)
            np.testing.assert_array_equal(a.rate_law.kr, b.rate_law.kr)
            assert (a.switch_threshold, a.return_threshold) == (b.switch_threshold, b.return_threshold)


def test_inertia_sources_file_wins_then_caller_and_presets_ignore_the_caller():
    """With gain_preset model the file's controller_node.model_inertia wins over the caller's plant
    inertia; the chaser and stack presets keep their paper inertia whatever the caller passes."""
    _, from_caller = controller_design(DESIGN, model_inertia=J_ANY)
    _, from_file = controller_design(dict(DESIGN, model_inertia=[1000.0, 900.0, 600.0]), model_inertia=J_ANY)
    assert from_caller["design_inertia_kg_m2"] == [800.0, 700.0, 500.0]
    assert from_file["design_inertia_kg_m2"] == [1000.0, 900.0, 600.0]
    _, preset = controller_design({"gain_preset": "chaser"}, model_inertia=J_ANY)
    assert preset["design_inertia_kg_m2"] == J_CHASER.tolist()
    system = build_control_system({"controller_node": DESIGN}, model_inertia=J_ANY)
    assert system.gains == from_caller


def test_gain_record_holds_the_gains_after_overrides_and_only_the_laws_used():
    """An explicit pd_kp replaces the designed one in the law and in the record; the record lists the
    gains of the laws the strategy runs (no rate_kr for full_state, no full-state gains for rate_only)."""
    controller, gains = controller_design(dict(DESIGN, law="pd", strategy="full_state", pd_kp=[1.0, 2.0, 3.0]),
                                          model_inertia=J_ANY)
    assert isinstance(controller.full_state_law, PDController)
    np.testing.assert_array_equal(controller.full_state_law.kp, [1.0, 2.0, 3.0])
    assert gains["pd_kp"] == [1.0, 2.0, 3.0]
    assert gains["pd_kd"] == pytest.approx((2 * 0.7 * 0.2 * np.diag(J_ANY)).tolist(), rel=1e-15)
    assert "rate_kr" not in gains and "switch_threshold_deg_s" not in gains
    rate_only, gains = controller_design(dict(DESIGN, strategy="rate_only"), model_inertia=J_ANY)
    assert isinstance(rate_only, RateController)
    assert {k for k in gains if k.endswith(("_kp", "_kd", "_kr"))} == {"rate_kr"}
    _, gains = controller_design(dict(DESIGN, law="ndi"), model_inertia=J_ANY)
    assert {k for k in gains if k.endswith(("_kp", "_kd", "_kr"))} == {"rate_kr", "ndi_kp", "ndi_kd"}
    # the one-way switch (the default) has no return threshold to record; the switch with return has
    assert gains["switch_threshold_deg_s"] == [0.5] and "return_threshold_deg_s" not in gains
    _, gains = controller_design(dict(DESIGN, law="ndi", mode_switch="with_return"), model_inertia=J_ANY)
    assert gains["switch_threshold_deg_s"] == [0.5] and gains["return_threshold_deg_s"] == [1.0]


def test_design_inertia_is_the_body_axis_diagonal():
    """design_gains on a tensor equals design_gains on its diagonal (the eigenvalues would differ)."""
    a = design_gains(J_COUPLED, 0.2, 0.7, 0.15)
    b = design_gains(np.diag(J_COUPLED), 0.2, 0.7, 0.15)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    np.testing.assert_array_equal(design_inertia(J_COUPLED), [800.0, 700.0, 500.0])


# --- refusals ------------------------------------------------------------------------------------------

def test_model_preset_without_an_inertia_says_where_it_comes_from():
    """No controller_node.model_inertia and no plant inertia from the caller: refused, naming both
    sources."""
    with pytest.raises(ParameterError) as info:
        build_control_system({"controller_node": DESIGN})
    message = str(info.value)
    assert "controller_node.gain_preset = 'model' needs the model's inertia" in message
    assert "plant model" in message and "controller_node.model_inertia" in message and "allowed" in message


@pytest.mark.parametrize("missing, strategy", [
    ("bandwidth_rad_s", "full_state"), ("damping_ratio", "full_state"), ("rate_bandwidth_rad_s", "rate_only"),
    ("switch_threshold_deg_s", "rate_then_full_state"), ("return_threshold_deg_s", "rate_then_full_state"),
])
def test_model_preset_refuses_each_missing_design_key_by_name(missing, strategy):
    """Each key gain_preset model needs is refused by name when absent (the thresholds only with the
    strategy that switches)."""
    params = {k: v for k, v in DESIGN.items() if k != missing}
    if missing == "return_threshold_deg_s":
        params["mode_switch"] = "with_return"  # the one-way switch (default) never returns: needs none
    with pytest.raises(ParameterError) as info:
        controller_design(dict(params, strategy=strategy), model_inertia=J_ANY)
    assert f"controller_node.{missing} is required with gain_preset 'model'" in str(info.value)
    assert "allowed: a number in (0," in str(info.value)


def test_model_preset_without_thresholds_builds_when_no_switch_happens():
    """full_state and rate_only never switch: the thresholds are not needed."""
    params = {k: v for k, v in DESIGN.items() if "threshold" not in k}
    controller_design(dict(params, strategy="full_state"), model_inertia=J_ANY)
    controller_design(dict(params, strategy="rate_only"), model_inertia=J_ANY)


def test_a_bad_caller_inertia_is_refused_naming_its_source():
    """A plant inertia that is not symmetric positive definite is refused naming the argument."""
    with pytest.raises(ParameterError, match=r"model_inertia \(the plant model's inertia about the hub\)"):
        controller_design(DESIGN, model_inertia=np.diag([800.0, -1.0, 500.0]))


# --- closed loop on a rigid body of any inertia ------------------------------------------------------------

AXIS = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
SLEW_TARGET = quat_from_rotation_vector(np.deg2rad(30.0) * AXIS)


def _slew_run(feedforward: str, form: str = "pseudo_angles"):
    system = build_control_system({
        "guidance_node": {"profile": "slew", "slew_target_q": SLEW_TARGET.tolist(), "slew_rate_limit_deg_s": 1.0,
                          "slew_accel_limit_deg_s2": 0.2},
        "controller_node": dict(DESIGN, law="pd", strategy="full_state", damping_ratio=0.9, pd_feedforward=feedforward,
                                torque_limit_nm=20.0, attitude_error=form),
    }, model_inertia=J_ANY)
    assert system.guidance.duration_s == pytest.approx(35.0, rel=1e-12)  # 5 s + 25 s + 5 s
    ts = run_closed_loop(RigidPlant(J_ANY), system.guidance, system.controller, system.saturation, system.sensor,
                         120.0, system.control_dt)
    miss = np.rad2deg(np.linalg.norm(rotation_vector(quat_multiply(quat_conjugate(SLEW_TARGET), ts.q[-1]))))
    return ts, miss


def test_pd_slew_of_30_degrees_settles_on_the_target_attitude():
    """PD (with the reference feed-forward, the default) slews a diag(800, 700, 500) kg m^2 rigid body
    by 30 deg about (1, 2, 3)/sqrt(14) at 1 deg/s and 0.2 deg/s^2 and holds it: at 120 s the true
    attitude is within 5e-5 deg of the target (measured 5.1e-6 deg: what remains is the zero-order
    hold's effect on the rotation axis, since the law acts on pseudo angles) and the rates are
    below 1e-6 deg/s (measured 2e-12); the bench's criterion (0.01 deg/s, 0.1 deg, 60 s) is met;
    the torque stays far inside 20 N m (J alpha plus gyroscopic terms: measured 1.4 N m)."""
    ts, miss = _slew_run("reference")
    assert miss < 5e-5
    assert np.rad2deg(np.abs(ts.omega[-1]).max()) < 1e-6
    assert summarise(ts)["settled"]
    assert np.abs(ts.torque_applied).max() < 2.0


def test_pd_slew_without_feedforward_converges_the_pseudo_angles_not_quite_the_attitude():
    """Eq. 27 alone lags the slew; the pseudo angles still converge (theta - theta_R below 1e-5 deg
    at 120 s, measured 1.3e-6), but the lag tilted the rotation off the eigen-axis, so the attitude
    misses the target by what that path left (measured 0.026 deg; bound 0.05 deg, and more than the
    feed-forward run's), as docs/control.md says for pseudo-angle laws."""
    ts, miss = _slew_run("none")
    assert np.rad2deg(np.abs(ts.theta[-1] - ts.theta_ref[-1]).max()) < 1e-5
    assert 1e-3 < miss < 0.05


def test_pd_slew_without_feedforward_on_the_quaternion_error_reaches_the_target_attitude():
    """The same slew, Eq. 27 alone, on the true attitude error (attitude_error: quaternion): the lag
    is the same, but the law's error is the attitude itself, so what it drives to zero is the miss:
    below 1e-5 deg at 120 s (measured 1.6e-6, still decaying at exp(-zeta omega_n t); the
    pseudo-angle law's 0.026 deg above stays). With the feed-forward the miss is 1.8e-11 deg."""
    _, miss = _slew_run("none", "quaternion")
    assert miss < 1e-5


def test_pd_detumbling_from_2_deg_s_at_20_nm_stops_the_rates():
    """Detumbling (hold) with PD from the start, gains designed for diag(800, 700, 500) at
    omega_n = 0.5 rad/s: the initial demand K_d omega = 25 N m is clipped at 20 N m (a few ticks
    saturate), the rates fall below 1e-6 deg/s by 60 s (measured 4e-13: after the clipped braking
    the decay is exp(-zeta omega_n t)) and the run meets the bench's settling criterion."""
    system = build_control_system({
        "guidance_node": {"profile": "detumbling", "angle_reference": "hold"},
        "controller_node": dict(DESIGN, law="pd", strategy="full_state", bandwidth_rad_s=0.5, damping_ratio=0.9,
                                rate_bandwidth_rad_s=0.5, torque_limit_nm=20.0),
    }, model_inertia=J_ANY)
    plant = RigidPlant(J_ANY, omega0_BN_B=np.deg2rad([2.0, 2.0, 2.0]))
    ts = run_closed_loop(plant, system.guidance, system.controller, system.saturation, system.sensor, 120.0,
                         system.control_dt)
    rates = np.rad2deg(np.abs(ts.omega).max(axis=1))
    assert np.abs(ts.torque_applied).max() == pytest.approx(20.0) and ts.saturated.any()
    assert rates[6000] < 1e-6 and rates[-1] < 1e-6
    assert summarise(ts)["settled"]
