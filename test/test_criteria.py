"""Success criteria (ffr.loop.criteria): the paper's pseudo angles, the true attitude, the appendages.

What must hold:

- ``attitude_error_deg`` is the rotation angle of q_R^-1 q: a hand-built error rotation is read back
  to round-off, q and -q are the same attitude, and 350 deg about an axis is a 10 deg error;
- the true rate error compares the reference rate in body axes (a hand-computed 90 deg case);
- a run that meets the pseudo-angle criterion but not the attitude one is not settled, and the
  note names the attitude; asked only for the pseudo angles, the same run is settled;
- a ringing panel fails the appendage part, named; a rigid plant is not judged on appendages;
- the settle time is the start of the final interval in which every asked part holds together;
- a run that stopped early is not settled, and no part of it is met;
- the scenario keys set the criterion, and a file that asks for nothing is refused by name;
- closed loop on the rigid chaser (the paper's synchronisation, +/-50 N m): the pseudo-angle law
  meets the paper's criterion while the attitude stays about 2 deg off (not settled, attitude
  named); the quaternion law settles on the true attitude (below 0.1 deg held 60 s).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from ffr.errors import ClosedLoopError, ScenarioError
from ffr.geometry.attitude import quat_from_rotation_vector, quat_multiply
from ffr.gnc.gain_design import J_CHASER
from ffr.loop.closed_loop import run_closed_loop, summarise
from ffr.loop.criteria import SettlingCriterion, attitude_error_deg, mark_stopped, rate_error_B
from ffr.loop.timeseries import TimeSeries
from ffr.plant.rigid import RigidPlant
from ffr.scenario.factory import build_control_system
from ffr.scenario.parameters import parse_plant_section

# A few quaternion products and one arctan2 on numbers of size 1: round-off of some 1e-16 rad;
# 1e-12 deg leaves four orders of magnitude for the conversions.
ROUND_OFF_DEG = 1e-12


def _series(t: np.ndarray, q: np.ndarray | None = None, q_ref: np.ndarray | None = None,
            omega: np.ndarray | None = None, omega_ref: np.ndarray | None = None,
            theta: np.ndarray | None = None, tips: dict[str, np.ndarray] | None = None,
            elastic: np.ndarray | None = None) -> TimeSeries:
    n = t.size
    zeros = np.zeros((n, 3))
    identity = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    energies = {} if elastic is None else {"elastic": elastic}
    return TimeSeries(
        t=t, omega=zeros.copy() if omega is None else omega, theta=zeros.copy() if theta is None else theta,
        q=identity.copy() if q is None else q, omega_ref=zeros.copy() if omega_ref is None else omega_ref,
        theta_ref=zeros.copy(), q_ref=identity.copy() if q_ref is None else q_ref, attitude_error=zeros.copy(),
        torque_cmd=zeros.copy(), torque_applied=zeros.copy(), saturated=np.zeros((n, 3), bool),
        mode=np.array(["full_state"] * n), phase=np.array(["test"] * n), energies=energies,
        tip_deflections=tips or {},
    )


# --- the error series ----------------------------------------------------------------------------

def test_attitude_error_is_the_rotation_angle_of_the_error_quaternion():
    """q = q_R ⊗ exp(40 deg about (1, 2, 3)/sqrt(14)) with q_R 90 deg about z: the error reads
    40 deg; -q reads the same (the same attitude); q_R ⊗ exp(350 deg about x) reads 10 deg (the
    short way round); q = q_R reads 0."""
    q_ref = quat_from_rotation_vector(np.deg2rad(90.0) * np.array([0.0, 0.0, 1.0]))
    axis = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    q = quat_multiply(q_ref, quat_from_rotation_vector(np.deg2rad(40.0) * axis))
    q_350 = quat_multiply(q_ref, quat_from_rotation_vector(np.deg2rad(350.0) * np.array([1.0, 0.0, 0.0])))
    ts = _series(np.arange(4.0), q=np.array([q, -q, q_350, q_ref]), q_ref=np.tile(q_ref, (4, 1)))
    np.testing.assert_allclose(attitude_error_deg(ts), [40.0, 40.0, 10.0, 0.0], rtol=0, atol=ROUND_OFF_DEG)


def test_true_rate_error_takes_the_reference_rate_in_body_axes():
    """B is R turned 90 deg about z, so R's x axis is -y in B: omega_R = (1, 0, 0) rad/s in R is
    (0, -1, 0) in B. A body turning at (0, -1, 0) has no rate error; the paper's per-component
    omega - omega_R would read (-1, -1, 0)."""
    q_BN = quat_from_rotation_vector(np.deg2rad(90.0) * np.array([0.0, 0.0, 1.0]))
    ts = _series(np.arange(1.0), q=q_BN[None, :], omega=np.array([[0.0, -1.0, 0.0]]),
                 omega_ref=np.array([[1.0, 0.0, 0.0]]))
    np.testing.assert_allclose(rate_error_B(ts), [[0.0, 0.0, 0.0]], rtol=0, atol=1e-15)


# --- the parts and the verdict -------------------------------------------------------------------

T = np.arange(0.0, 100.01, 0.5)


def test_pseudo_angles_met_but_attitude_off_is_not_settled_and_names_the_attitude():
    """Pseudo angles and rates equal their references at every tick, the attitude 1 deg off
    throughout: the paper's criterion is met, the attitude is not, so the run is not settled and
    the note names the attitude part with its final value. Asked only for the pseudo angles (the
    paper's scenario) the same run is settled at 0 s."""
    q_off = quat_from_rotation_vector(np.deg2rad(1.0) * np.array([0.0, 1.0, 0.0]))
    ts = _series(T, q=np.tile(q_off, (T.size, 1)))
    summary = summarise(ts, SettlingCriterion(judge_pseudo_angles=True))
    parts = summary["criteria"]
    assert parts["pseudo_angles"]["met"] and parts["pseudo_angles"]["asked"]
    assert parts["attitude"]["asked"] and not parts["attitude"]["met"]
    assert parts["attitude"]["final"]["angle_deg"] == pytest.approx(1.0, abs=ROUND_OFF_DEG)
    assert not summary["settled"] and math.isnan(summary["settle_time_s"])
    assert summary["note"].startswith("attitude not met") and "angle 1 deg (tol 0.1)" in summary["note"]
    paper = summarise(ts, SettlingCriterion(judge_pseudo_angles=True, judge_attitude=False))
    assert paper["settled"] and paper["settle_time_s"] == 0.0
    assert not paper["criteria"]["attitude"]["asked"] and not paper["criteria"]["attitude"]["met"]


def test_ringing_panel_fails_the_appendage_part_and_a_rigid_plant_is_not_judged_on_it():
    """Attitude perfect, a panel tip ringing at 25 mm (the stack's INDI residual) decaying to 5 mm
    only after 70 s: the appendage part holds for the last 30 s only, the run is not settled and
    the note names the appendages. The same run without panels (rigid plant) is settled; its
    appendage part is not asked and says why."""
    amplitude = np.where(T < 70.0, 0.025, 0.005)
    # bending in two planes a quarter period apart: the tip circles, its deflection norm is the amplitude
    phase = 2 * np.pi * 0.061 * T
    tip = np.stack([amplitude * np.cos(phase), amplitude * np.sin(phase), np.zeros_like(T)], axis=1)
    flexible = summarise(_series(T, tips={"envisat": tip}, elastic=np.full(T.size, 1e-5)))
    assert flexible["criteria"]["attitude"]["met"] and not flexible["criteria"]["appendages"]["met"]
    assert not flexible["settled"] and flexible["note"].startswith("appendages not met")
    assert "within tolerance only for the last 30" in flexible["note"]
    rigid = summarise(_series(T))
    assert rigid["settled"] and not rigid["criteria"]["appendages"]["asked"]
    assert "no appendages" in rigid["criteria"]["appendages"]["note"]


def test_elastic_energy_alone_fails_the_appendages():
    """The tip at rest but 2e-3 J of elastic energy (a mode the tip does not show, above the 1e-3 J
    tolerance) to the end: the appendage part is not met, and its final energy is reported."""
    zero_tip = np.zeros((T.size, 3))
    summary = summarise(_series(T, tips={"panel": zero_tip}, elastic=np.full(T.size, 2e-3)))
    assert not summary["settled"] and not summary["criteria"]["appendages"]["met"]
    assert summary["criteria"]["appendages"]["final"] == {"tip_deflection_m": 0.0, "elastic_energy_j": 2e-3}


def test_settle_time_is_where_every_asked_part_holds_together():
    """The attitude is inside from 20 s, the panel from 40 s: each part's own settle time is its
    own, and the run's is 40 s, the start of the interval in which both hold."""
    q_off = quat_from_rotation_vector(np.deg2rad(1.0) * np.array([1.0, 0.0, 0.0]))
    q = np.where((T < 20.0)[:, None], q_off, np.array([0.0, 0.0, 0.0, 1.0]))
    tip = np.where((T < 40.0)[:, None], [0.02, 0.0, 0.0], [0.001, 0.0, 0.0])
    summary = summarise(_series(T, q=q, tips={"panel": tip}, elastic=np.zeros(T.size)))
    assert summary["criteria"]["attitude"]["settle_time_s"] == 20.0
    assert summary["criteria"]["appendages"]["settle_time_s"] == 40.0
    assert summary["settled"] and summary["settle_time_s"] == 40.0


def test_stopped_run_is_not_settled_and_no_part_is_met():
    """A record inside every tolerance, but the run stopped early (diverged): not settled, no part met."""
    summary = summarise(_series(T))
    assert summary["settled"]
    mark_stopped(summary, "stopped at t = 100 s (diverged): test")
    assert not summary["settled"] and math.isnan(summary["settle_time_s"])
    assert not any(part["met"] for part in summary["criteria"].values())
    assert summary["criteria"]["attitude"]["note"].startswith("the run stopped early")


def test_criterion_asks_for_something_and_takes_the_scenario_keys():
    """The plant section's settle_* keys set every tolerance; asking for no part is refused naming
    the keys, in the criterion and in a scenario file."""
    config = parse_plant_section({"settle_attitude_tol_deg": 0.05, "settle_tip_deflection_m": 0.002,
                                  "settle_pseudo_angles": True, "settle_appendages": False, "settle_hold_s": 30.0})
    c = config.criterion
    assert (c.attitude_tol_deg, c.tip_deflection_tol_m, c.judge_pseudo_angles, c.judge_appendages, c.hold_s) == (
        0.05, 0.002, True, False, 30.0)
    assert parse_plant_section({}).criterion == SettlingCriterion()
    with pytest.raises(ScenarioError, match="settle_pseudo_angles, settle_attitude and settle_appendages"):
        parse_plant_section({"settle_attitude": False, "settle_appendages": False})
    with pytest.raises(ClosedLoopError, match="at least one"):
        SettlingCriterion(judge_attitude=False, judge_appendages=False)


# --- closed loop: the paper's synchronisation on the rigid chaser -----------------------------------

def _sync(form: str) -> tuple[dict, np.ndarray]:
    system = build_control_system({"guidance_node": {"profile": "synchronisation"},
                                   "controller_node": {"law": "indi", "attitude_error": form}})
    ts = run_closed_loop(RigidPlant(J_CHASER), system.guidance, system.controller, system.saturation,
                         system.sensor, 90.0, system.control_dt)  # the hold of 60 s fits after 30 s
    return summarise(ts, SettlingCriterion(judge_pseudo_angles=True, judge_attitude=True)), attitude_error_deg(ts)


def test_pseudo_angle_law_tracks_the_pseudo_angles_but_not_the_attitude():
    """INDI on pseudo angles (the paper's form), rate then full state: the pseudo angles settle (the
    paper's success, measured 24.7 s), but the true attitude stays 1.8 deg off over the last 60 s
    (measured 1.76 deg on the flexible chaser: the offset the rate phase left; bound > 1 deg, ten
    times the tolerance), so the run is not settled and the attitude is named."""
    summary, error = _sync("pseudo_angles")
    assert summary["criteria"]["pseudo_angles"]["met"]
    assert summary["criteria"]["pseudo_angles"]["settle_time_s"] < 30.0
    assert error[-6001:].min() > 1.0
    assert not summary["settled"] and "attitude not met" in summary["note"]


def test_quaternion_law_synchronises_the_true_attitude():
    """INDI on the error quaternion (the default): the true attitude error stays below 0.1 deg for
    the last 60 s (measured 1.6e-3 deg, the zero-order-hold lag) and the attitude part is met
    within 30 s (measured 25.4 s, flexible chaser the same); its pseudo angles keep the offset of the
    rate phase (1.5 deg: they are not an attitude), so with them asked as well it is not settled."""
    summary, error = _sync("quaternion")
    assert error[-6001:].max() < 0.1
    assert summary["criteria"]["attitude"]["met"] and summary["criteria"]["attitude"]["settle_time_s"] < 30.0
    assert not summary["criteria"]["pseudo_angles"]["met"]
    assert not summary["settled"] and summary["note"].startswith("pseudo angles not met")
