"""A lock-step run with a noisy, biased, delayed sensor through the ROS graph, as real processes.

The plant emulates the sensors (the `sensor_*` keys of its section): it measures the true state
once per control tick and publishes the measurement on plant/state and plant/imu, and the true
state on plant/true_state. The scenario's guidance (detumbling, attitude hold) latches the
attitude it observes, so it shows whether guidance and controller see the same measured state
as in the batch runner. What must hold:

- the ROS run's true trajectory, references, torques, modes and phases equal the batch runner's
  to 1e-9 (measured difference 0), and the summaries agree;
- plant/imu and plant/state carry the measured state: the sensor model of the file, fed the
  recorded true states in tick order, reproduces them; they differ from the true rates;
- plant/true_state holds one message per tick with the ticks and stamps of plant/state, and the
  summary is made from it.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import assert_same_series, run_scenario  # noqa: E402

from ffr.loop.batch import load_timeseries, run_from_params  # noqa: E402
from ffr.scenario.parameters import build_scenario, load_parameter_file  # noqa: E402
from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros import convert, stamps  # noqa: E402
from ffr_ros.processes import domain_id_for  # noqa: E402

DURATION_S = 3.0
TICKS = 301
SENSOR = {
    'sensor_rate_noise_std_deg_s': 0.01, 'sensor_angle_noise_std_deg': 0.002,
    'sensor_accel_noise_std_deg_s2': 0.01, 'sensor_rate_bias_deg_s': [0.02, -0.01, 0.0],
    'sensor_angle_bias_deg': 0.05, 'sensor_delay_ticks': 1, 'sensor_seed': 7,
}


def _scenario(path: Path, domain_id: int) -> Path:
    """Chaser detumbling from about 2.5 deg/s with attitude hold (latched below 2 deg/s, about
    0.9 s in), INDI after the rate phase, and the noisy sensor above."""
    content = {
        'ffr_plant_node': {'ros__parameters': {
            'model': 'chaser', 'plant': 'flexible', 'hub_model': 'rigid', 'panel_elements': 1,
            'initial_rates_deg_s': [2.6, -2.3, 2.4], 'duration_s': DURATION_S, 'mode': 'lockstep',
            'fault_policy': 'stop', 'domain_id': int(domain_id), **SENSOR}},
        'guidance_node': {'ros__parameters': {
            'profile': 'detumbling', 'angle_reference': 'hold', 'phase_rate_threshold_deg_s': 2.0}},
        'controller_node': {'ros__parameters': {
            'strategy': 'rate_then_full_state', 'law': 'indi', 'gain_preset': 'chaser', 'torque_limit_nm': 50.0,
            'control_rate_hz': 100.0}},
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(content, sort_keys=False))
    return path


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    """One ROS lock-step run and one batch run of the same parameter file."""
    root = tmp_path_factory.mktemp('sensor')
    params = _scenario(root / 'chaser_detumbling_noisy.yaml', domain_id_for('lockstep_sensor'))
    done = run_scenario(params, root / 'ros')
    assert done.returncode == 0, done.stdout + done.stderr
    run_from_params(params, root / 'batch')
    return {'params': params, 'ros': root / 'ros', 'batch': root / 'batch'}


def test_ros_run_matches_batch_runner_with_a_noisy_sensor(runs):
    batch = load_timeseries(runs['batch'] / 'timeseries.npz')
    ros = load_timeseries(runs['ros'] / 'timeseries.npz')
    assert_same_series(ros, batch, TICKS)
    # the guidance latched its hold attitude within the run, and the law switched to full state
    assert 'attitude_hold' in set(batch.phase) and 'detumbling' in set(batch.phase)
    assert 'full_state' in set(batch.mode)

    summary_b = json.loads((runs['batch'] / 'summary.json').read_text())
    summary_r = json.loads((runs['ros'] / 'summary.json').read_text())
    for key in ('settled', 'final_rate_error_deg_s', 'final_angle_error_deg', 'peak_torque_nm',
                'saturation_fraction', 'peak_tip_deflection_m', 'energy_drift_rel', 'sim_time_s', 'switch_time_s',
                'peak_rate_deg_s', 'stopped_early'):
        assert summary_r[key] == summary_b[key], key
    assert summary_r['ros']['outcome'] == 'completed' and summary_r['ros']['faults'] == {}
    assert summary_r['bag_record']['truth_topic'] == '/plant/true_state'
    assert summary_r['bag_record']['ticks'] == TICKS and summary_r['bag_record']['ticks_without_state'] == 0


def _stamp(msg) -> int:
    return stamps.ns_from_stamp(msg.header.stamp)


def test_imu_and_state_carry_the_measurement_and_true_state_the_truth(runs):
    with open_bag_reader(runs['ros'] / 'bag') as reader:
        counts = reader.message_counts
        true = [m.message for m in reader.messages(['/plant/true_state'])]
        state = [m.message for m in reader.messages(['/plant/state'])]
        imu = [m.message for m in reader.messages(['/plant/imu'])]
    assert counts['/plant/true_state'] == counts['/plant/state'] == counts['/plant/imu'] == TICKS
    assert [int(m.tick) for m in true] == [int(m.tick) for m in state] == list(range(TICKS))
    assert [_stamp(m) for m in true] == [_stamp(m) for m in state] == [_stamp(m) for m in imu]

    # The file's sensor model, fed the recorded true states in tick order, gives the recorded
    # measurements: the plant measured each tick exactly once.
    sensor = build_scenario(load_parameter_file(runs['params'])).control.sensor
    assert not sensor.is_ideal
    measured = [sensor.measure(convert.hub_state_from_msg(m)) for m in true]
    imu_rates = np.array([convert.array3(m.angular_velocity) for m in imu])
    imu_q = np.array([convert.array4(m.orientation) for m in imu])
    state_hub = [convert.hub_state_from_msg(m) for m in state]
    true_rates = np.array([convert.array3(m.omega_bn_b) for m in true])
    np.testing.assert_allclose(imu_rates, [s.omega_BN_B for s in measured], rtol=0, atol=1e-12)
    np.testing.assert_allclose(imu_q, [s.q_BN for s in measured], rtol=0, atol=1e-12)
    for name in ('omega_BN_B', 'omega_dot_BN_B', 'theta_pseudo', 'q_BN'):
        np.testing.assert_allclose([getattr(s, name) for s in state_hub], [getattr(s, name) for s in measured],
                                   rtol=0, atol=1e-12, err_msg=name)
    # ... and they are not the true rates (bias 0.02 deg/s on x, noise 0.01 deg/s, one tick late)
    difference = np.abs(imu_rates - true_rates)
    assert np.all(difference.max(axis=0) > np.deg2rad(0.005))
    np.testing.assert_allclose(np.mean(imu_rates - true_rates, axis=0)[0], np.deg2rad(0.02), atol=np.deg2rad(0.01))
    # The IMU reports the model's white-noise variances on the diagonals of its covariances.
    for m in imu[:3]:
        np.testing.assert_allclose(np.reshape(m.angular_velocity_covariance, (3, 3)),
                                   np.deg2rad(0.01) ** 2 * np.eye(3), rtol=1e-15, atol=0)
        np.testing.assert_allclose(np.reshape(m.orientation_covariance, (3, 3)),
                                   np.deg2rad(0.002) ** 2 * np.eye(3), rtol=1e-15, atol=0)
    # the summary's true rates are the plant/true_state ones
    ros = load_timeseries(runs['ros'] / 'timeseries.npz')
    np.testing.assert_array_equal(ros.omega, true_rates)
