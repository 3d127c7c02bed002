"""External flight computers close the loop: run_scenario.sh --no-controller plus a process that
imports nothing from this repository (test/ros_helpers/external_rate_damper.py: rclpy,
sensor_msgs/Imu in, geometry_msgs/Vector3Stamped out), and one on Cyclone DDS without ROS. Five
runs side by side (test/ros_helpers/concurrent_runs.py: the runs overlap instead of queueing),
each on its own domain; with the rclpy stand-in:

- ``reliable_after``: a reliable flight computer started 5 s AFTER the bench (the plant waits at
  its start-up handshake), 5 s simulated; from the same writer it also floods controller/torque
  with 10 000 stale commands per second and sends, at every tick % 50 == 25, a command with a
  non-normalised stamp (sec - 1, nanosec + 1e9: the tick's instant if read naively, torque 7 N m)
  and an empty payload before its good one;
- ``best_effort_before``: a best-effort flight computer (reader and writer, the sensor-data
  profile of many flight stacks) started 5 s BEFORE the bench, 30 s simulated, its actuator
  limit 10 N m (the scenario's controller_node.torque_limit_nm says the same), so that it
  saturates at first.

What must hold:
- every tick is commanded (no tick lost at start, whichever started first) and the plant applies
  exactly the external law's torque -K omega of the same tick's IMU sample (to 1e-12 N m: the
  same float arithmetic, done in the other process): the flood, the bad stamps and the empty
  payloads never displace the good command;
- the refused samples are counted one by one (bad_stamp: one per tick % 50 == 25; the empty
  payloads as malformed where the middleware delivers them) and the flood is counted (stale,
  future or overflow), not applied;
- the loop really is closed: rate damping from 2 deg/s drains the hub's kinetic + elastic energy
  (rigid-body bound exp(-2 K t / J_max) = 0.04 after 5 s; the panel and the gyroscopic coupling
  slow it, so up to 0.2 is allowed);
- the summary says the controller was external, which reference it was judged on, and takes
  saturation and peak torque from what the plant applied (the best-effort computer is at its
  10 N m limit for the first ticks: saturation_fraction > 0, peak 10 N m).

Beside them, a flight computer on Eclipse Cyclone DDS without ROS
(test/ros_helpers/cyclone_rate_damper.py: the `cyclonedds` wheel only, ROS 2 names on the wire,
XCDR1, config/cyclonedds/localhost.xml for the bench's localhost discovery), in three runs:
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

And ``best_effort_refused``: with ``torque_reliability: reliable`` the rclpy computer writing best
effort never matches (a reader may not ask for more than a writer offers): exit 4 at the start-up
timeout, the plant's log naming the writer and the policy (RELIABILITY). The default, ``either``,
takes both kinds (the two rclpy cases above).
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
import concurrent_runs  # noqa: E402
from scenario_runs import REPO, RunningScenario, run_scenario, write_scenario  # noqa: E402

from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import ProcessGroup, ros_environment  # noqa: E402

EXTERNAL = Path(__file__).parent / 'ros_helpers' / 'external_rate_damper.py'
GAIN = 500.0
START_OFFSET_S = 5.0
CASES = {
    # name: (duration s, ticks, flight computer limit N m, flight computer options, start after the bench)
    'reliable_after': (5.0, 501, 50.0, ('--bad-samples', '--flood', '10000'), True),
    'best_effort_before': (30.0, 3001, 10.0, ('--best-effort',), False),
}


CYCLONE_FC = Path(__file__).parent / 'ros_helpers' / 'cyclone_rate_damper.py'
CYCLONE_CONFIG = REPO / 'config' / 'cyclonedds' / 'localhost.xml'
CYCLONE_CASES = {  # name: (duration s, run_scenario options, flight computer options)
    'cyclone_lockstep': (30.0, (), ()),
    'cyclone_realtime': (3.0, ('--mode', 'realtime'), ()),
    'cyclone_xcdr2': (1.0, ('--startup-timeout', '6'), ('--xcdr2',)),
}


def _run_cyclone_case(name: str, root: Path, results: dict) -> None:
    duration, options, fc_options = CYCLONE_CASES[name]
    domain = concurrent_runs.domain_for('flight_computer', name)
    params = write_scenario(root / f'{name}.yaml', domain,
                            plant={'duration_s': duration, 'initial_rates_deg_s': [2.0, 2.0, 2.0]})
    env = ros_environment(domain)
    env['CYCLONEDDS_URI'] = CYCLONE_CONFIG.as_uri()
    result: dict = {'out': root / name}
    try:
        with ProcessGroup(env, root / f'{name}_fc_logs') as group:
            group.start('flight_computer', [sys.executable, str(CYCLONE_FC), '--domain', str(domain), '--gain',
                                            str(GAIN), '--limit', '50.0', *fc_options])
            result['done'] = run_scenario(params, root / name, '--no-controller', *options, timeout=240)
            group.stop('flight_computer', timeout_s=10)
            result['fc_log'] = group.log('flight_computer')
            result['returncode'] = result['done'].returncode
            result['stdout'] = result['done'].stdout + result['done'].stderr
    except Exception as error:  # noqa: BLE001 - reported by the tests that read this case
        result['error'] = repr(error)
    results[name] = result


def _run_case(name: str, root: Path, results: dict) -> None:
    duration, _, limit, options, after = CASES[name]
    domain = concurrent_runs.domain_for('flight_computer', name)
    params = write_scenario(root / f'{name}.yaml', domain,
                            plant={'duration_s': duration, 'initial_rates_deg_s': [2.0, 2.0, 2.0]},
                            controller={'torque_limit_nm': limit})
    argv = [sys.executable, str(EXTERNAL), '--gain', str(GAIN), '--limit', str(limit), *options]
    out = root / name
    result: dict = {'out': out}
    try:
        with ProcessGroup(ros_environment(domain), root / f'{name}_fc_logs') as group:
            if after:
                with RunningScenario(params, out, '--no-controller') as run:
                    time.sleep(START_OFFSET_S)
                    group.start('flight_computer', argv)
                    result['returncode'], result['stdout'] = run.wait(timeout=240)
            else:
                group.start('flight_computer', argv)
                time.sleep(START_OFFSET_S)
                done = run_scenario(params, out, '--no-controller', timeout=240)
                result['returncode'], result['stdout'] = done.returncode, done.stdout + done.stderr
            result['fc_log'] = group.log('flight_computer')
    except Exception as error:  # noqa: BLE001 - reported by the tests that read this case
        result['error'] = repr(error)
    results[name] = result


# The plant asking for more than a writer offers: with torque_reliability reliable a best-effort
# flight computer never matches (DDS's request/offer rule), and the plant says so naming it.
REFUSED_CASES = {'best_effort_refused': {'torque_reliability': 'reliable'}}


def _run_refused_case(name: str, root: Path, results: dict) -> None:
    domain = concurrent_runs.domain_for('flight_computer', name)
    params = write_scenario(root / f'{name}.yaml', domain, plant={'duration_s': 1.0, **REFUSED_CASES[name]})
    result: dict = {'out': root / name}
    try:
        with ProcessGroup(ros_environment(domain), root / f'{name}_fc_logs') as group:
            group.start('flight_computer', [sys.executable, str(EXTERNAL), '--gain', str(GAIN), '--limit', '50.0',
                                            '--best-effort'])
            done = run_scenario(params, root / name, '--no-controller', '--startup-timeout', '6', timeout=240)
            result['returncode'], result['stdout'] = done.returncode, done.stdout + done.stderr
            result['fc_log'] = group.log('flight_computer')
    except Exception as error:  # noqa: BLE001 - reported by the tests that read this case
        result['error'] = repr(error)
    results[name] = result


def _case(name: str, root: Path, results: dict) -> None:
    if name in CYCLONE_CASES:
        _run_cyclone_case(name, root, results)
    elif name in REFUSED_CASES:
        _run_refused_case(name, root, results)
    else:
        _run_case(name, root, results)


# The real-time run is paced by the wall clock: beside four lock-step runs on two cores its flight
# computer was starved of the CPU (fewer than 95 % of the ticks commanded), so it runs alone after them.
# So does the 10 kHz flood: the plant reads a reliable writer with both torque readers (20 000
# samples/s to take and refuse), and beside four runs on two cores its readers' keep-last
# histories overflowed and evicted the tick's own command (timeout at tick 462 of 501).
ALONE = ('cyclone_realtime', 'reliable_after')
concurrent_runs.register('flight_computer',
                         tuple(n for n in (*CASES, *CYCLONE_CASES, *REFUSED_CASES) if n not in ALONE), _case,
                         group='computers')


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    """The lock-step runs side by side, then the real-time run alone."""
    root = tmp_path_factory.getbasetemp() / 'concurrent_runs'
    results = concurrent_runs.results('flight_computer', root)
    for name in ALONE:
        folder = root / 'flight_computer_alone'
        folder.mkdir(parents=True, exist_ok=True)
        _case(name, folder, results)
    return results


def _checked(runs, name):
    run = runs[name]
    assert 'error' not in run, run.get('error')
    assert run['returncode'] == 0, run['stdout'] + run.get('fc_log', '')
    return run


def _report(run) -> dict:
    return json.loads((run['out'] / 'plant_report.json').read_text())


@pytest.mark.parametrize('name', CASES)
def test_every_tick_commanded_and_applied_exactly(runs, name):
    run = _checked(runs, name)
    _, ticks, limit, _, _ = CASES[name]
    report = _report(run)
    assert report['outcome'] == 'completed'
    assert report['ticks_commanded'] == ticks
    assert report['faults'] == {}
    assert report['controller'] == 'external' and report['intruders'] == []
    writers = report['torque_writers']
    assert len(writers) == 1 and writers[0]['node'] == '/external_rate_damper'
    assert writers[0]['reliability'] == ('best_effort' if 'best_effort' in name else 'reliable')

    imu: dict[int, np.ndarray] = {}
    applied: dict[int, np.ndarray] = {}
    with open_bag_reader(run['out'] / 'bag') as reader:
        assert reader.message_counts.get('/controller/status', 0) == 0
        for message in reader.messages(['/plant/imu', '/plant/applied_torque']):
            stamp = message.message.header.stamp.sec * 1_000_000_000 + message.message.header.stamp.nanosec
            target = imu if message.topic == '/plant/imu' else applied
            vec = message.message.angular_velocity if message.topic == '/plant/imu' else message.message.vector
            target[stamp] = np.array([vec.x, vec.y, vec.z])
    assert len(imu) == ticks and sorted(imu) == sorted(applied)
    for stamp, omega in imu.items():
        np.testing.assert_allclose(applied[stamp], np.clip(-GAIN * omega, -limit, limit), rtol=0, atol=1e-12)


def test_bad_samples_and_flood_refused_one_by_one(runs):
    report = _report(_checked(runs, 'reliable_after'))
    rejected = report['rejected_commands']
    bad_ticks = len([k for k in range(CASES['reliable_after'][1]) if k % 50 == 25])
    assert rejected.get('bad_stamp') == bad_ticks, rejected
    # The empty payloads: Fast DDS 2.14 between processes drops a 0-byte sample before the plant's
    # reader (it arrives, as 0 bytes, only within one process), so at most one per bad tick is
    # counted as malformed; what matters is that the good command after it was applied (above).
    assert rejected.get('malformed', 0) in (0, bad_ticks), rejected
    # 10 000/s over a loop of about a second or more: thousands, each counted and none applied
    flood = rejected.get('stale', 0) + rejected.get('future', 0) + rejected.get('overflow', 0)
    assert flood >= 1000, rejected


def test_external_loop_is_closed(runs):
    run = _checked(runs, 'reliable_after')
    series = np.load(run['out'] / 'timeseries.npz')
    assert set(series['mode'].tolist()) == {'external'}
    energy = series['energy_kinetic'] + series['energy_elastic']
    assert energy[-1] < 0.2 * energy[0]


def test_summary_judges_what_was_applied(runs):
    run = _checked(runs, 'best_effort_before')
    summary = json.loads((run['out'] / 'summary.json').read_text())
    assert summary['controller'] == 'external'
    assert summary['judged_on']['reference_topic'] == '/guidance/reference'
    assert summary['judged_on']['guidance_profile'] == 'synchronisation'
    assert 'external controller' in summary['judged_on']['note']
    series = np.load(run['out'] / 'timeseries.npz')
    applied = series['torque_applied']
    at_limit = np.mean(np.any(np.abs(applied) >= 10.0, axis=1))
    assert 0.0 < at_limit < 1.0
    assert summary['saturation_fraction'] == pytest.approx(at_limit, abs=0)
    assert summary['peak_torque_nm'] == 10.0
    assert summary['torque_applied_stats']['source'] == '/plant/applied_torque'


def _cyclone_report(runs, name, returncode=0):
    run = runs[name]
    assert 'error' not in run, run.get('error')
    done = run['done']
    assert done.returncode == returncode, done.stdout + done.stderr + run['fc_log']
    return run, json.loads((run['out'] / 'plant_report.json').read_text())


def test_cyclone_lockstep_every_tick_applied_exactly(runs):
    run, report = _cyclone_report(runs, 'cyclone_lockstep')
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
        np.testing.assert_allclose(applied[stamp], np.clip(-GAIN * omega, -50.0, 50.0), rtol=0, atol=1e-12)
    summary = json.loads((run['out'] / 'summary.json').read_text())
    assert summary['controller'] == 'external' and summary['failure'] == ''


def test_cyclone_realtime_closes_the_loop(runs):
    _, report = _cyclone_report(runs, 'cyclone_realtime')
    assert report['outcome'] == 'completed'
    assert report['ticks_commanded'] >= 0.95 * 301, report
    assert report['command_latency']['median_ms'] < 10.0, report['command_latency']


def test_cyclone_xcdr2_writer_is_refused_and_named(runs):
    run, report = _cyclone_report(runs, 'cyclone_xcdr2', returncode=4)
    assert report['outcome'] == 'startup_timeout' and report['ticks_commanded'] == 0
    log = (run['out'] / 'logs' / 'plant.log').read_text()
    assert 'incompatible QoS, last policy INVALID' in log, log
    assert 'no ROS node (a plain DDS writer)' in log


def test_best_effort_writer_refused_by_a_reliable_torque_reader_is_named(runs):
    """torque_reliability reliable: the best-effort computer never matches, the run ends at the
    start-up timeout (exit 4) and the plant's log names the writer and the policy (RELIABILITY)."""
    run = runs['best_effort_refused']
    assert 'error' not in run, run.get('error')
    assert run['returncode'] == 4, run['stdout'] + run.get('fc_log', '')
    report = json.loads((run['out'] / 'plant_report.json').read_text())
    assert report['outcome'] == 'startup_timeout' and report['torque_reliability'] == 'reliable'
    log = (run['out'] / 'logs' / 'plant.log').read_text()
    assert "does not match the plant's reader (torque_reliability reliable): incompatible QoS, last policy " \
           'RELIABILITY' in log, log
    assert 'external_rate_damper' in log and 'best_effort' in log, log
