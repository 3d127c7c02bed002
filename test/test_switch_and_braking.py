"""The paper's one-way mode switch, and guidance that does not unwind the pseudo angles after braking.

What must hold:

- detumbling_reorientation with reorientation_origin braked (the default) follows the measured
  state until the rates are small, then commands the rotation from where the hub is (theta_L +
  delta, q_L ⊗ exp(delta)); with origin initial the command is absolute from the start;
- a rigid body braking from 1.5 deg/s towards theta = 0 (origin initial, the old guidance; the
  stack's Table 2 case on the chaser, ten times faster): the switch with return cycles between the
  modes (the full-state law itself demands rates above the return threshold); the one-way switch
  (the default) switches once and never returns, under the same command;
- from the braked attitude the full-state law holds where braking ended: the pseudo angles stay at
  their latched values and the attitude at the latched one, instead of turning back through the
  degrees integrated while braking (tens of degrees on the stack).
"""
from __future__ import annotations

import numpy as np
import pytest

from ffr.geometry.attitude import quat_from_rotation_vector, quat_multiply
from ffr.gnc.gain_design import J_CHASER
from ffr.gnc.guidance import DetumblingReorientationGuidance
from ffr.loop.closed_loop import run_closed_loop
from ffr.loop.criteria import attitude_error_angle_rad
from ffr.plant.interface import HubState
from ffr.plant.rigid import RigidPlant
from ffr.scenario.factory import build_control_system

THRESHOLD = np.deg2rad(0.2)


def _state(t: float, omega_deg_s: float, theta: np.ndarray, q: np.ndarray) -> HubState:
    return HubState(t=t, q_BN=q, omega_BN_B=np.full(3, np.deg2rad(omega_deg_s)), omega_dot_BN_B=np.zeros(3),
                    theta_pseudo=theta)


def test_braked_origin_follows_then_commands_the_rotation_from_where_the_hub_stopped():
    """Command theta_cmd - theta0 = (10, -10, 20) deg. While the hub turns at 1 deg/s the reference
    is the measured state (phase detumbling); at the first state below 0.2 deg/s the reference
    becomes theta_L + delta and q_L ⊗ exp(delta), and stays so whatever is observed later. With
    origin initial the reference is the absolute command throughout. Exact: copies and one product."""
    delta = np.deg2rad([10.0, -10.0, 20.0])
    theta0 = np.deg2rad([1.0, 2.0, 3.0])
    braked = DetumblingReorientationGuidance(theta0 + delta, None, theta0, THRESHOLD, "braked")
    initial = DetumblingReorientationGuidance(theta0 + delta, None, theta0, THRESHOLD, "initial")
    q_moving = quat_from_rotation_vector(np.deg2rad([30.0, 0.0, 0.0]))
    theta_moving = np.array([2.0, 3.0, 4.0])
    for guidance in (braked, initial):
        guidance.observe(_state(10.0, 1.0, theta_moving, q_moving))
    ref = braked.reference(10.0)
    assert ref.phase == "detumbling"
    np.testing.assert_array_equal(ref.theta_R, theta_moving)
    np.testing.assert_array_equal(ref.q_RN, q_moving)
    np.testing.assert_array_equal(initial.reference(10.0).theta_R, theta0 + delta)

    q_L, theta_L = quat_from_rotation_vector(np.deg2rad([40.0, 5.0, 0.0])), np.array([2.5, 3.5, 4.5])
    for guidance in (braked, initial):
        guidance.observe(_state(20.0, 0.1, theta_L, q_L))
        guidance.observe(_state(30.0, 5.0, theta_L + 1.0, q_moving))  # later states change nothing
    ref = braked.reference(30.0)
    assert ref.phase == "reorientation" and braked.latch_time == 20.0
    np.testing.assert_array_equal(ref.theta_R, theta_L + delta)
    np.testing.assert_array_equal(ref.q_RN, quat_multiply(q_L, quat_from_rotation_vector(delta)))
    np.testing.assert_array_equal(ref.omega_RN_R, np.zeros(3))
    fixed = initial.reference(30.0)
    assert fixed.phase == "reorientation"
    np.testing.assert_array_equal(fixed.theta_R, theta0 + delta)
    braked.reset()
    assert braked.reference(0.0).phase == "detumbling" and braked.latch_time is None


def _braking_run(origin: str, mode_switch: str) -> tuple:
    """Rigid chaser (Eq. 18) from 1.5 deg/s about all axes, +/-50 N m, PD on pseudo angles (the
    paper's laws, chaser gains: omega_n = omega_r = 0.3 rad/s), rate then full state at 0.2 deg/s
    (return at 0.4 deg/s when it may), command theta = 0, 40 s. The stack's Table 2 case at ten
    times its bandwidth: the same behaviour in a tenth of the time."""
    system = build_control_system({
        "guidance_node": {"profile": "detumbling_reorientation", "commanded_pseudo_angles_deg": [0.0, 0.0, 0.0],
                          "phase_rate_threshold_deg_s": 0.2, "reorientation_origin": origin},
        "controller_node": {"strategy": "rate_then_full_state", "law": "pd", "gain_preset": "chaser",
                            "switch_threshold_deg_s": 0.2, "return_threshold_deg_s": 0.4,
                            "attitude_error": "pseudo_angles", "mode_switch": mode_switch, "torque_limit_nm": 50.0},
    })
    plant = RigidPlant(J_CHASER, omega0_BN_B=np.deg2rad([1.5, 1.5, 1.5]))
    ts = run_closed_loop(plant, system.guidance, system.controller, system.saturation, system.sensor, 40.0,
                         system.control_dt)
    return ts, system.controller.switch_log


@pytest.fixture(scope="module")
def unwinding():
    return {switch: _braking_run("initial", switch) for switch in ("with_return", "one_way")}


def test_switch_with_return_cycles_where_the_one_way_switch_does_not(unwinding):
    """Under the command back to theta = 0 (4.4 deg away when braking ends) the full-state law asks
    for rates of omega_n e = 1.3 deg/s, above the 0.4 deg/s return threshold: the switch with return
    falls back to rate control and switches again (measured: full state at 6.83 s, rate at 8.77 s,
    full state at 11.07 s, rate at 12.83 s, ...). The one-way switch changes once, at the same
    6.83 s, and every later tick is full state."""
    ts, log = unwinding["with_return"]
    assert [mode for _, mode in log][:4] == ["full_state", "rate", "full_state", "rate"]
    ts_one, log_one = unwinding["one_way"]
    assert len(log_one) == 1 and log_one[0] == (log[0][0], "full_state")
    k = int(np.flatnonzero(ts_one.t == log_one[0][0])[0])
    assert np.all(ts_one.mode[k:] == "full_state") and np.all(ts_one.mode[:k] == "rate")


def test_braked_origin_holds_where_braking_ended(unwinding):
    """From the braked attitude (the default) the full-state law brings the residual 0.2 deg/s to
    rest and returns to the pseudo angles and the attitude latched at the switch: both within
    1e-3 deg of them at 40 s (measured 1.8e-4 deg on the worst axis; the stopping excursion peaked
    at 0.44 deg). The old guidance (origin initial) turns the hub back through the 4.4 deg on every
    axis it integrated while braking (measured 4.23-4.44 deg)."""
    ts, log = _braking_run("braked", "one_way")
    k = int(np.flatnonzero(ts.t == log[0][0])[0])
    assert len(log) == 1 and np.rad2deg(ts.theta[k]).min() > 4.0
    assert np.rad2deg(np.abs(ts.theta[-1] - ts.theta[k])).max() < 1e-3
    assert np.rad2deg(attitude_error_angle_rad(ts.q[-1:], ts.q[k:k + 1]))[0] < 1e-3
    old, _ = unwinding["one_way"]
    assert np.all(np.rad2deg(old.theta[k] - old.theta[-1]) > 4.0)
