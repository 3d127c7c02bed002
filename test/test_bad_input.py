"""Bad input never crashes the plant or loses the bag (nodes as real processes).

- A command source that sends NaN / inf torques, a wrong frame, stale and future stamps and bytes
  that are no Vector3Stamped
  (test/ros_helpers/external_rate_damper.py --faults, at known ticks of a 5 s run): the plant
  refuses every bad command, counts each by reason, applies the fault policy hold_last at
  the faulty ticks (the applied torque equals the previous tick's, exactly), applies the good
  command that follows a stale and a future one, and completes the run with a full bag.
- The controller killed (SIGKILL) mid-run: with zero_torque the plant times out once
  (lockstep_timeout_s 0.5), counts a timeout per remaining tick, holds zero torque and completes
  the run; with stop it ends the run (fault_stop). Both leave a readable bag and a summary, and
  exit with code 6 (a node of the run was lost; docs/faults.md): the run is not the scenario's.
- SIGINT, SIGTERM and SIGHUP to run_scenario.sh mid-run: exit 130 / 143 / 129, a finalised bag whose ticks
  have no gaps, and a summary of what was recorded.
- Malformed parameter files: a YAML syntax error, a bad value and an unknown key stop the run
  (and a node started directly) at start with exit code 2 and a message naming the parameter.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import RUN_SCENARIO, RunningScenario, run_scenario, script_environment, write_scenario  # noqa: E402
from side_by_side import SideBySide  # noqa: E402

from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import ProcessGroup, domain_id_for, ros_environment  # noqa: E402

EXTERNAL = Path(__file__).parent / 'ros_helpers' / 'external_rate_damper.py'
BIN = Path(sys.executable).parent
PERIOD_NS = 10_000_000
# The five runs of the graph, three at a time side by side (ros_helpers/side_by_side.py): each
# checks its own bag and report, so their overlap changes no verdict, only the wall time.
RUNS = SideBySide(workers=3)


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _applied_and_states(bag: Path) -> tuple[dict[int, np.ndarray], int, dict[str, int]]:
    applied = {}
    with open_bag_reader(bag) as reader:
        counts = reader.message_counts
        for message in reader.messages(['/plant/applied_torque']):
            v = message.message.vector
            applied[_stamp(message.message) // PERIOD_NS] = np.array([v.x, v.y, v.z])
        states = [int(m.message.tick) for m in reader.messages(['/plant/state'])]
    assert states == list(range(len(states))), 'state ticks have gaps'
    return applied, len(states), counts


@RUNS.case
def bad_commands_case(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp('bad_commands')
    domain = domain_id_for('bad_commands')
    params = write_scenario(tmp_path / 'bad.yaml', domain, plant={
        'duration_s': 5.0, 'initial_rates_deg_s': [2.0, 2.0, 2.0], 'fault_policy': 'hold_last'})
    with ProcessGroup(ros_environment(domain), tmp_path / 'fc_logs') as group:
        group.start('flight_computer', [sys.executable, str(EXTERNAL), '--faults'])
        done = run_scenario(params, tmp_path / 'run', '--no-controller')
        return tmp_path, done, group.log('flight_computer')


@pytest.fixture(scope='module')
def bad_commands(request):
    return RUNS.result(request)


def test_bad_commands_are_refused_and_the_fault_policy_applies(bad_commands):
    tmp_path, done, fc_log = bad_commands
    assert done.returncode == 0, done.stdout + done.stderr + fc_log

    ticks = range(501)
    nan_ticks = [k for k in ticks if k % 50 in (10, 20)]
    frame_ticks = [k for k in ticks if k % 50 == 30]
    stamp_ticks = [k for k in ticks if k % 50 == 40]
    report = json.loads((tmp_path / 'run' / 'plant_report.json').read_text())
    assert report['outcome'] == 'completed'
    assert report['faults'] == {'non_finite': len(nan_ticks), 'wrong_frame': len(frame_ticks)}
    assert report['rejected_commands'] == {'non_finite': len(nan_ticks), 'wrong_frame': len(frame_ticks),
                                           'stale': len(stamp_ticks), 'future': len(stamp_ticks),
                                           'malformed': len(stamp_ticks)}
    assert report['ticks_commanded'] == 501 - len(nan_ticks) - len(frame_ticks)

    applied, n_states, counts = _applied_and_states(tmp_path / 'run' / 'bag')
    assert n_states == 501 and counts['/plant/applied_torque'] == 501
    for k in nan_ticks + frame_ticks:
        np.testing.assert_array_equal(applied[k], applied[k - 1], err_msg=f'tick {k}: hold_last')
    for k in stamp_ticks:
        # The good command of the tick was applied, not the +1 N m of the stale / future ones.
        assert not np.allclose(applied[k], 1.0)
    assert all(np.all(np.isfinite(v)) for v in applied.values())


@RUNS.cases(('zero_torque', 'stop'))
def controller_killed_case(tmp_path_factory, policy: str):
    tmp_path = tmp_path_factory.mktemp(f'kill_{policy}')
    params = write_scenario(tmp_path / f'kill_{policy}.yaml', domain_id_for(f'kill_{policy}'), plant={
        'duration_s': 6.0, 'fault_policy': policy, 'lockstep_timeout_s': 0.2})
    with RunningScenario(params, tmp_path / 'run') as run:
        run.wait_for_log('plant', 'tick 0 commanded', timeout=60)
        time.sleep(0.5)
        os.kill(run.pid_of('controller'), signal.SIGKILL)
        rc, output = run.wait(timeout=90)
    return tmp_path, rc, output, policy


@pytest.fixture(scope='module')
def controller_killed(request):
    return RUNS.result(request)


@pytest.mark.parametrize('controller_killed', ['zero_torque', 'stop'], indirect=True)
def test_controller_killed_mid_run(controller_killed):
    tmp_path, rc, output, policy = controller_killed
    report = json.loads((tmp_path / 'run' / 'plant_report.json').read_text())
    applied, n_states, counts = _applied_and_states(tmp_path / 'run' / 'bag')
    recorded = counts['/controller/torque']
    # Count with the plant's own report: the last sample of a publisher killed with SIGKILL can reach
    # one subscriber and not the other, so the bag and the plant may differ by that one torque.
    commanded = report['ticks_commanded']
    assert abs(recorded - commanded) <= 1, (recorded, commanded)
    assert 0 < commanded < 601, 'the controller was not killed mid-run'
    assert (tmp_path / 'run' / 'summary.json').exists(), f'no summary.json; run_scenario.sh said:\n{output}'
    summary = json.loads((tmp_path / 'run' / 'summary.json').read_text())
    assert rc == 6, output
    assert summary['lost_nodes'] == ['controller killed by SIGKILL']
    if policy == 'zero_torque':
        assert report['outcome'] == 'completed'
        assert summary['outcome'] == 'node_lost (controller killed by SIGKILL)'
        assert n_states == 601
        assert report['faults'] == {'timeout': 601 - commanded}
        for k in range(commanded, 601):
            np.testing.assert_array_equal(applied[k], np.zeros(3))
    else:
        assert report['outcome'] == f'fault_stop (timeout at tick {commanded})'
        assert n_states == commanded + 1
        assert summary['stopped_early'] is True and summary['failure'] == 'fault_stop'


@RUNS.cases((signal.SIGINT, signal.SIGTERM, signal.SIGHUP))
def signalled_case(tmp_path_factory, signum: int):
    tmp_path = tmp_path_factory.mktemp(f'signal_{signum}')
    params = write_scenario(tmp_path / 'long.yaml', domain_id_for(f'signal_{signum}'), plant={'duration_s': 60.0})
    with RunningScenario(params, tmp_path / 'run') as run:
        run.wait_for_log('plant', 'tick 0 commanded', timeout=60)
        time.sleep(1.0)
        run.process.send_signal(signum)
        rc, output = run.wait(timeout=60)
    return tmp_path, rc, output


@pytest.fixture(scope='module')
def signalled(request):
    return RUNS.result(request)


@pytest.mark.parametrize(('signalled', 'code'), [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)],
                         indirect=['signalled'])
def test_signal_mid_run_leaves_a_finalised_bag(signalled, code):
    tmp_path, rc, output = signalled
    assert rc == code, output
    report = json.loads((tmp_path / 'run' / 'plant_report.json').read_text())
    assert report['outcome'] == 'stopped_by_signal'
    assert report['stop_signal'] == 'SIGINT'  # the script asks the plant to stop with SIGINT
    assert (tmp_path / 'run' / 'bag' / 'metadata.yaml').is_file()
    applied, n_states, counts = _applied_and_states(tmp_path / 'run' / 'bag')
    assert 10 < n_states < 6001
    for topic in ('/clock', '/plant/imu', '/plant/energy', '/plant/panels'):
        assert counts[topic] == n_states, topic
    # the guidance previews each next tick's reference: the one of the tick the stop cut off may be in
    assert n_states <= counts['/guidance/reference'] <= n_states + 1
    for topic in ('/controller/torque', '/controller/status', '/plant/applied_torque'):
        assert n_states - 1 <= counts[topic] <= n_states, topic
    summary = json.loads((tmp_path / 'run' / 'summary.json').read_text())
    assert summary['stopped_early'] is True


def _run_script(params: Path, out: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(RUN_SCENARIO), str(params), '--out', str(out)], env=script_environment(),
                          capture_output=True, text=True, timeout=60)


def test_yaml_syntax_error_stops_the_run_at_start(tmp_path):
    params = tmp_path / 'broken.yaml'
    params.write_text('ffr_plant_node:\n  ros__parameters:\n    duration_s: [1.0\n')
    done = _run_script(params, tmp_path / 'run')
    assert done.returncode == 2
    assert 'is not valid YAML' in done.stderr
    assert not (tmp_path / 'run' / 'bag').exists()


@pytest.mark.parametrize(('section', 'key', 'value', 'expected'), [
    ('controller_node', 'law', 'fuzzy', "controller_node.law = 'fuzzy' is not allowed"),
    ('ffr_plant_node', 'fault_policy', 'ignore', "ffr_plant_node.fault_policy = 'ignore' is not allowed"),
    ('guidance_node', 'profil', 'synchronisation', 'unknown parameter(s) profil'),
    ('controller_node', 'sensor_delay_ticks', 1,
     'controller_node.sensor_delay_ticks = 1 is not allowed in controller_node'),
    ('ffr_plant_node', 'sensor_rate_noise_std_deg_s', -0.1, 'ffr_plant_node.sensor_rate_noise_std_deg_s = -0.1'),
])
def test_bad_value_stops_the_run_at_start(tmp_path, section, key, value, expected):
    params = write_scenario(tmp_path / 'bad.yaml', domain_id_for('bad_value'), **{
        {'controller_node': 'controller', 'ffr_plant_node': 'plant', 'guidance_node': 'guidance'}[section]: {key: value}})
    done = _run_script(params, tmp_path / 'run')
    assert done.returncode == 2
    assert expected in done.stderr


@pytest.mark.parametrize(('node', 'args', 'expected'), [
    ('ffr_plant_node', ['-p', 'mode:=fast'], "ffr_plant_node.mode = 'fast' is not allowed; allowed: lockstep, realtime"),
    ('ffr_plant_node', ['-p', 'duration_s:=-1.0'], 'ffr_plant_node.duration_s = -1.0 is not allowed'),
    ('ffr_plant_node', ['-p', 'duration_s:=0.015'], 'ffr_plant_node.duration_s = 0.015 is not allowed'),
    ('controller_node', ['-p', 'lwa:=indi'], 'controller_node has unknown parameter(s) lwa'),
    ('controller_node', ['-p', 'sensor_delay_ticks:=1'],
     'controller_node.sensor_delay_ticks = 1 is not allowed in controller_node'),
    ('ffr_plant_node', ['-p', 'sensor_delay_ticks:=-1'], 'ffr_plant_node.sensor_delay_ticks = -1 is not allowed'),
    ('guidance_node', ['-p', 'target_rates_deg_s:=[1.0, 2.0]'], 'guidance_node.target_rates_deg_s = [1.0, 2.0]'),
])
def test_node_refuses_bad_parameter_at_start(tmp_path, node, args, expected):
    env = ros_environment(domain_id_for('bad_node'))
    env['ROS_LOG_DIR'] = str(tmp_path / 'ros')
    done = subprocess.run([str(BIN / node), '--ros-args', *args], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    assert expected in done.stderr
