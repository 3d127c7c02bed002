"""A flight computer on Eclipse Cyclone DDS, without ROS, closes the loop with the bench (Fast DDS).

test/ros_helpers/cyclone_rate_damper.py uses the `cyclonedds` wheel only (ROS 2 names on the wire,
XCDR1, config/cyclonedds/localhost.xml for the bench's localhost discovery). Three runs side by
side, each on its own domain:
- ``lockstep``: 30 s simulated; every one of the 3001 ticks is commanded and the plant applies
  exactly the computer's -K omega of the same tick's IMU sample (to 1e-12 N m: the same float
  arithmetic in the other process);
- ``realtime``: 3 s at 100 Hz control / 1 kHz plant, paced by the wall clock: the run completes,
  at least 95 % of the 301 ticks are answered within the run (the machine is shared with other
  test runs: a tick answered late is still counted, a stall of the machine can cost a few) and
  the command latency median is below one control period (10 ms);
- ``xcdr2``: the same computer writing XCDR2 is refused by the plant's reader (Fast DDS 2.14
  reads XCDR1 only): no tick is commanded, the run ends at the start-up timeout (exit 4) and the
  plant's log names the incompatible policy (INVALID) and the writer.
"""
from __future__ import annotations

import json
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import REPO, run_scenario, write_scenario  # noqa: E402

from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import ProcessGroup, domain_id_for, ros_environment  # noqa: E402

pytest.importorskip('cyclonedds')

CYCLONE_FC = Path(__file__).parent / 'ros_helpers' / 'cyclone_rate_damper.py'
CYCLONE_CONFIG = REPO / 'config' / 'cyclonedds' / 'localhost.xml'
GAIN = 500.0
LIMIT = 50.0
CASES = {  # name: (duration s, run_scenario options, flight computer options)
    'lockstep': (30.0, (), ()),
    'realtime': (3.0, ('--mode', 'realtime'), ()),
    'xcdr2': (1.0, ('--startup-timeout', '6'), ('--xcdr2',)),
}


def _run_case(name: str, root: Path, results: dict) -> None:
    duration, options, fc_options = CASES[name]
    domain = domain_id_for(f'cyclone_{name}')
    params = write_scenario(root / f'{name}.yaml', domain,
                            plant={'duration_s': duration, 'initial_rates_deg_s': [2.0, 2.0, 2.0]})
    env = ros_environment(domain)
    env['CYCLONEDDS_URI'] = CYCLONE_CONFIG.as_uri()
    result: dict = {'out': root / name}
    try:
        with ProcessGroup(env, root / f'{name}_fc_logs') as group:
            group.start('flight_computer', [sys.executable, str(CYCLONE_FC), '--domain', str(domain), '--gain',
                                            str(GAIN), '--limit', str(LIMIT), *fc_options])
            result['done'] = run_scenario(params, root / name, '--no-controller', *options, timeout=240)
            group.stop('flight_computer', timeout_s=10)
            result['fc_log'] = group.log('flight_computer')
    except Exception as error:  # noqa: BLE001 - reported by the tests that read this case
        result['error'] = repr(error)
    results[name] = result


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp('cyclone')
    results: dict = {}
    threads = [threading.Thread(target=_run_case, args=(name, root, results)) for name in CASES]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return results


def _report(runs, name, returncode=0):
    run = runs[name]
    assert 'error' not in run, run.get('error')
    done = run['done']
    assert done.returncode == returncode, done.stdout + done.stderr + run['fc_log']
    return run, json.loads((run['out'] / 'plant_report.json').read_text())


def test_cyclone_lockstep_every_tick_applied_exactly(runs):
    run, report = _report(runs, 'lockstep')
    assert report['outcome'] == 'completed'
    assert report['ticks_commanded'] == 3001 and report['faults'] == {}
    writers = report['torque_writers']
    assert len(writers) == 1 and 'BARE_DDS' in writers[0]['node'] and writers[0]['reliability'] == 'reliable'
    imu: dict[int, np.ndarray] = {}
    applied: dict[int, np.ndarray] = {}
    with open_bag_reader(run['out'] / 'bag') as reader:
        assert reader.message_counts['/controller/torque'] == 3001
        for message in reader.messages(['/plant/imu', '/plant/applied_torque']):
            stamp = message.message.header.stamp.sec * 1_000_000_000 + message.message.header.stamp.nanosec
            target = imu if message.topic == '/plant/imu' else applied
            vec = message.message.angular_velocity if message.topic == '/plant/imu' else message.message.vector
            target[stamp] = np.array([vec.x, vec.y, vec.z])
    assert len(imu) == 3001 and sorted(imu) == sorted(applied)
    for stamp, omega in imu.items():
        np.testing.assert_allclose(applied[stamp], np.clip(-GAIN * omega, -LIMIT, LIMIT), rtol=0, atol=1e-12)
    summary = json.loads((run['out'] / 'summary.json').read_text())
    assert summary['controller'] == 'external' and summary['failure'] == ''


def test_cyclone_realtime_closes_the_loop(runs):
    _, report = _report(runs, 'realtime')
    assert report['outcome'] == 'completed'
    assert report['ticks_commanded'] >= 0.95 * 301, report
    assert report['command_latency']['median_ms'] < 10.0, report['command_latency']


def test_cyclone_xcdr2_writer_is_refused_and_named(runs):
    run, report = _report(runs, 'xcdr2', returncode=4)
    assert report['outcome'] == 'startup_timeout' and report['ticks_commanded'] == 0
    log = (run['out'] / 'logs' / 'plant.log').read_text()
    assert 'incompatible QoS, last policy INVALID' in log, log
    assert 'no ROS node (a plain DDS writer)' in log
