"""An external flight computer closes the loop: run_scenario.sh --no-controller plus a process
that imports nothing from this repository (test/ros_helpers/external_rate_damper.py: rclpy,
sensor_msgs/Imu in, geometry_msgs/Vector3Stamped out).

What must hold:
- the plant takes every one of the 501 commands (5 s at 100 Hz) and applies exactly the
  external law's torque -K omega of the same tick's IMU sample (to 1e-12 N m: the same float
  arithmetic, done in the other process);
- the loop really is closed: rate damping from 2 deg/s on every axis drains the hub's
  kinetic + elastic energy. For a rigid body under -K omega the energy decays at least as
  exp(-2 K t / J_max) = exp(-2 * 500 * 5 / 1521) = 0.04 after 5 s; the flexible panel stores a
  little and the gyroscopic coupling moves energy between axes, so the test allows up to 0.2;
- the summary marks the commands as coming from an external controller.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import run_scenario, write_scenario  # noqa: E402

from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import ProcessGroup, domain_id_for, ros_environment  # noqa: E402

EXTERNAL = Path(__file__).parent / 'ros_helpers' / 'external_rate_damper.py'
GAIN = 500.0
LIMIT = 50.0
TICKS = 501


def test_external_flight_computer_closes_the_loop(tmp_path):
    domain = domain_id_for('flight_computer')
    params = write_scenario(tmp_path / 'external.yaml', domain,
                            plant={'duration_s': 5.0, 'initial_rates_deg_s': [2.0, 2.0, 2.0]})
    with ProcessGroup(ros_environment(domain), tmp_path / 'fc_logs') as group:
        group.start('flight_computer', [sys.executable, str(EXTERNAL), '--gain', str(GAIN), '--limit', str(LIMIT)])
        done = run_scenario(params, tmp_path / 'run', '--no-controller')
        assert done.returncode == 0, done.stdout + done.stderr + group.log('flight_computer')

    report = json.loads((tmp_path / 'run' / 'plant_report.json').read_text())
    assert report['outcome'] == 'completed'
    assert report['ticks_commanded'] == TICKS
    assert report['faults'] == {}

    imu: dict[int, np.ndarray] = {}
    applied: dict[int, np.ndarray] = {}
    with open_bag_reader(tmp_path / 'run' / 'bag') as reader:
        assert reader.message_counts['/controller/torque'] == TICKS
        assert reader.message_counts.get('/controller/status', 0) == 0
        for message in reader.messages(['/plant/imu', '/plant/applied_torque']):
            stamp = message.message.header.stamp.sec * 1_000_000_000 + message.message.header.stamp.nanosec
            target = imu if message.topic == '/plant/imu' else applied
            vec = message.message.angular_velocity if message.topic == '/plant/imu' else message.message.vector
            target[stamp] = np.array([vec.x, vec.y, vec.z])
    assert sorted(imu) == sorted(applied)
    for stamp, omega in imu.items():
        np.testing.assert_allclose(applied[stamp], np.clip(-GAIN * omega, -LIMIT, LIMIT), rtol=0, atol=1e-12)

    summary = json.loads((tmp_path / 'run' / 'summary.json').read_text())
    assert summary['ros']['outcome'] == 'completed'
    series = np.load(tmp_path / 'run' / 'timeseries.npz')
    assert set(series['mode'].tolist()) == {'external'}
    energy = series['energy_kinetic'] + series['energy_elastic']
    assert energy[-1] < 0.2 * energy[0]
