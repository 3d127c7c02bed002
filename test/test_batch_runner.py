"""Scenario parameter files and the closed-loop batch runner (ffr.scenario.parameters, ffr.loop.batch)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from ffr import cli
from ffr.loop.batch import SUMMARY_KEYS, execute, load_timeseries, run_from_params
from ffr.scenario.factory import ParameterError
from ffr.scenario.parameters import (
    NODES,
    ScenarioError,
    build_scenario,
    load_parameter_file,
    parse_plant_section,
)

PARAMS_DIR = Path(__file__).resolve().parents[1] / "params"


def _chaser_sync(duration_s: float = 20.0, **plant) -> dict:
    """Chaser synchronisation with INDI, rate + full state (the default scenario), shortened."""
    return {
        "ffr_plant_node": {"ros__parameters": {"model": "chaser", "plant": "flexible", "hub_model": "rigid",
                                               "duration_s": duration_s, **plant}},
        "guidance_node": {"ros__parameters": {"profile": "synchronisation", "target_rates_deg_s": [3.5, 3.5, 3.5]}},
        "controller_node": {"ros__parameters": {"strategy": "rate_then_full_state", "law": "indi",
                                                "gain_preset": "chaser", "torque_limit_nm": 50.0}},
    }


def _write(path: Path, parameters: dict) -> Path:
    path.write_text(yaml.safe_dump(parameters, sort_keys=False))
    return path


# --- parameter file validation -------------------------------------------------------------

@pytest.mark.parametrize("key, value", [
    ("model", "satellite"),
    ("plant", "soft"),
    ("hub_model", "hollow"),
    ("inertia", "diagonal"),
    ("panel_elements", 0),
    ("panel_elements", 2),          # no Table 1 modulus for 2 elements without young_modulus
    ("young_modulus", -1.0),
    ("initial_rates_deg_s", [1.0, 2.0]),
    ("dt", -1e-3),
    ("rho_inf", 1.5),
    ("duration_s", 0.0),
    ("duration_s", 10.005),         # not a whole number of 10 ms control periods
    ("torque_safety_limit_nm", "big"),
    ("mode", "fast"),
    ("lockstep_timeout_s", 0.0),
    ("fault_policy", "retry"),
    ("domain_id", 300),
    ("record_bag", "yes"),
    ("control_rate_hz", 50.0),      # differs from controller_node.control_rate_hz (default 100)
    ("state_topic", ""),
    ("envisat_elements", 3),        # only for the stack
    ("sensor_delay_ticks", 1.5),    # the sensor model is the plant's
    ("sensor_rate_noise_std_deg_s", -0.01),
    ("sensor_angle_bias_deg", [0.05, 0.0]),
])
def test_bad_plant_value_is_refused_naming_parameter_value_and_allowed(key, value):
    """Each bad plant value raises a ParameterError whose message names ffr_plant_node.<key>,
    the value as written, and what is allowed."""
    parameters = _chaser_sync()
    parameters["ffr_plant_node"]["ros__parameters"][key] = value
    with pytest.raises(ParameterError) as info:
        build_scenario(parameters)
    message = str(info.value)
    assert f"ffr_plant_node.{key}" in message
    assert repr(value) in message
    assert "allowed" in message


def test_unknown_keys_and_nodes_are_refused_by_name():
    """A typo in a key or a node name is refused (no silent default), naming the offender."""
    parameters = _chaser_sync()
    parameters["ffr_plant_node"]["ros__parameters"]["duraton_s"] = 5.0
    with pytest.raises(ScenarioError, match="duraton_s"):
        build_scenario(parameters)
    with pytest.raises(ScenarioError, match="plant_node"):
        build_scenario({**_chaser_sync(), "plant_node": {"ros__parameters": {}}})


def test_guidance_and_controller_sections_are_checked_too():
    """Errors in the other nodes' sections come from controller_factory, with their node prefix."""
    parameters = _chaser_sync()
    parameters["controller_node"]["ros__parameters"]["law"] = "pid"
    with pytest.raises(ParameterError, match=r"controller_node\.law = 'pid'"):
        build_scenario(parameters)


def test_sensor_model_is_built_from_the_plant_section_and_refused_in_the_controller_section():
    """The plant emulates the sensors: the batch runner's sensor comes from ffr_plant_node.sensor_*;
    the same key in controller_node stops the check, naming the key and where it belongs now."""
    parameters = _chaser_sync(sensor_delay_ticks=2, sensor_rate_bias_deg_s=[0.1, 0.0, -0.1], sensor_seed=4)
    sensor = build_scenario(parameters).control.sensor
    assert (sensor.delay_ticks, sensor.seed, sensor.is_ideal) == (2, 4, False)
    np.testing.assert_allclose(sensor.rate_bias, np.deg2rad([0.1, 0.0, -0.1]))
    assert build_scenario(_chaser_sync()).control.sensor.is_ideal
    parameters = _chaser_sync()
    parameters["controller_node"]["ros__parameters"]["sensor_delay_ticks"] = 1
    with pytest.raises(ParameterError) as info:
        build_scenario(parameters)
    message = str(info.value)
    assert "controller_node.sensor_delay_ticks = 1" in message
    assert "ffr_plant_node" in message and "allowed" in message


def test_timing_and_ros_keys_are_accepted_and_kept():
    """Keys the ROS nodes read later (timing mode, fault policy, domain, topics) pass the check in
    every section and are kept in the plant config as given."""
    parameters = _chaser_sync(mode="realtime", lockstep_timeout_s=2.5, fault_policy="hold_last", domain_id=7,
                              imu_topic="plant/imu", control_rate_hz=100.0)
    parameters["controller_node"]["ros__parameters"]["torque_topic"] = "controller/torque"
    parameters["guidance_node"]["ros__parameters"]["reference_topic"] = "guidance/reference"
    scenario = build_scenario(parameters)
    ros = scenario.plant_config.ros
    assert (ros["mode"], ros["lockstep_timeout_s"], ros["fault_policy"], ros["domain_id"]) == ("realtime", 2.5, "hold_last", 7)
    assert ros["imu_topic"] == "plant/imu"


def test_every_scenario_file_in_params_is_valid():
    """Every params/*.yaml builds; the three node sections are ros__parameters mappings; floats are
    written as floats (ROS 2 types a parameter from its literal)."""
    files = sorted(PARAMS_DIR.glob("*.yaml"))
    assert PARAMS_DIR.joinpath("chaser_sync_indi.yaml") in files
    for path in files:
        raw = yaml.safe_load(path.read_text())
        assert set(raw) == set(NODES), path.name
        assert all(set(section) == {"ros__parameters"} for section in raw.values()), path.name
        scenario = build_scenario(load_parameter_file(path))
        plant = raw["ffr_plant_node"]["ros__parameters"]
        for key in ("dt", "duration_s", "rho_inf"):
            assert isinstance(plant[key], float), f"{path.name}: {key}"
        assert scenario.plant_config.duration_s >= 120.0  # room for the 60 s hold after settling


def test_default_scenario_is_chaser_sync_indi_rate_then_full_state():
    """The default scenario: chaser, INDI, rate + full state, 3.5 deg/s about all axes."""
    p = load_parameter_file(PARAMS_DIR / "chaser_sync_indi.yaml")
    assert p["ffr_plant_node"]["model"] == "chaser"
    assert p["controller_node"]["law"] == "indi"
    assert p["controller_node"]["strategy"] == "rate_then_full_state"
    assert p["guidance_node"]["target_rates_deg_s"] == [3.5, 3.5, 3.5]


def test_plant_section_defaults_follow_the_paper():
    """Defaults: 1e-3 s plant step, rho_inf 0.9, the criterion 0.01 deg/s / 0.1 deg / 60 s."""
    config = parse_plant_section({})
    assert (config.dt, config.rho_inf) == (1e-3, 0.9)
    assert (config.criterion.rate_tol_deg_s, config.criterion.angle_tol_deg, config.criterion.hold_s) == (0.01, 0.1, 60.0)


# --- batch runs ----------------------------------------------------------------------------

def test_batch_run_writes_all_files_with_documented_keys_and_consistent_shapes(tmp_path):
    """ffr-sim run on a 20 s chaser scenario: exit 0; summary.json has the documented keys;
    timeseries.npz has duration/control_dt + 1 rows in every per-tick array; the parameter file
    is copied byte for byte; the five plots are PNG files."""
    params = _write(tmp_path / "short_sync.yaml", _chaser_sync(20.0))
    out = tmp_path / "run"
    assert cli.main(["run", str(params), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in SUMMARY_KEYS + ("inertia_report", "criterion", "note", "switch_time_s"):
        assert key in summary, key
    assert summary["sim_time_s"] == pytest.approx(20.0)
    assert summary["settled"] is False  # 20 s < the 60 s hold: cannot count as settled
    # round-off (measured <= 1 eps), bound 100 eps
    assert summary["inertia_report"]["model_inertia_kg_m2"] == pytest.approx([1521.0, 1322.0, 560.0],
                                                                            rel=100 * np.finfo(float).eps)
    series = load_timeseries(out / "timeseries.npz")
    n = 2001
    assert series.t.shape == (n,)
    for name in ("omega", "theta", "omega_ref", "theta_ref", "attitude_error", "torque_cmd", "torque_applied", "saturated"):
        assert getattr(series, name).shape == (n, 3), name
    assert series.q.shape == (n, 4) and series.mode.shape == (n,)
    assert set(series.energies) == {"kinetic", "elastic", "external_work", "total"}
    assert series.tip_deflections["chaser_panel"].shape == (n, 3)
    assert (out / "short_sync.yaml").read_bytes() == params.read_bytes()
    for name in ("rates", "angle_errors", "torques", "tip_deflections", "energies"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    # the run honours the limit and the summary agrees with the series
    assert np.max(np.abs(series.torque_applied)) <= 50.0
    assert summary["peak_torque_nm"] == pytest.approx(np.max(np.abs(series.torque_applied)))


def test_flexible_and_rigid_chaser_agree_closely_but_not_exactly():
    """Same 30 s synchronisation on the flexible chaser and on a rigid body with the model's total
    inertia. The panel's elastic motion carries angular momentum of order
    (m L^2 / 3)(delta omega_1 / L) ~ 70 kg m^2 x (0.7 mm x 3.1 rad/s / 2.9 m) ~ 0.05 N m s, i.e. a
    rate difference of order 0.002-0.01 deg/s on axes of 560-1521 kg m^2 (measured 0.0095 deg/s).
    Bounds: the rates differ by less than 0.05 deg/s (1.4 % of the 3.5 deg/s scale) and by more
    than 1e-3 deg/s (ten times below the measured value, far above the integrators' agreement for
    a rigid body, ~1e-9)."""
    flexible = _chaser_sync(30.0)
    rigid = copy.deepcopy(flexible)
    rigid["ffr_plant_node"]["ros__parameters"]["plant"] = "rigid"
    a = execute(build_scenario(flexible))
    b = execute(build_scenario(rigid))
    diff = np.rad2deg(np.max(np.abs(a.series.omega - b.series.omega)))
    assert 1e-3 < diff < 0.05
    assert b.summary["peak_tip_deflection_m"] == 0.0
    assert a.summary["peak_tip_deflection_m"] > 0.0


def test_run_that_diverges_is_stopped_reported_and_still_written(tmp_path, capsys):
    """The paper-faithful lumped stack has almost no inertia about y (the model's own report):
    a 25 N m y demand spins the hub past the divergence limit within the first control periods.
    The run stops, is not settled, says why, and its partial record is written."""
    parameters = load_parameter_file(PARAMS_DIR / "stack_reorientation_pd_lumped_hub.yaml")
    params = _write(tmp_path / "lumped.yaml", {node: {"ros__parameters": s} for node, s in parameters.items()})
    result = run_from_params(params, tmp_path / "out")
    summary = result.summary
    assert summary["stopped_early"] and summary["failure"] == "diverged"
    assert summary["settled"] is False and "diverged" in summary["note"]
    assert summary["peak_rate_deg_s"] > 60.0
    # only the panels' own thin sections about their axis: measured 0.054 kg m^2 = 2.0e-6 of it
    assert summary["inertia_report"]["model_inertia_kg_m2"][1] < 1e-5 * 27282.0
    series = load_timeseries(tmp_path / "out" / "timeseries.npz")
    assert 1 <= len(series.t) < 100 and series.omega.shape == (len(series.t), 3)
    assert np.array_equal(series.omega, result.series.omega) and np.array_equal(series.t, result.series.t)
    # The user was told why before the run, and the summary keeps it: only the y axis is short.
    assert len(summary["warnings"]) == 1 and "about y" in summary["warnings"][0]
    assert "warning: model inertia about y" in capsys.readouterr().err


def test_rigid_hub_models_carry_no_inertia_warning():
    from ffr.models.satellites import build, chaser_spec, inertia_warnings, stack_spec
    assert inertia_warnings(build(stack_spec()).report) == []
    assert inertia_warnings(build(chaser_spec(3)).report) == []
    assert ["about y" in w for w in inertia_warnings(build(chaser_spec(3, hub_model="lumped")).report)] == [True]
