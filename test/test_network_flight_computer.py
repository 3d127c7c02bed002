"""``run_scenario.sh --network`` with a flight computer on another network host: two network namespaces.

The bench runs in namespace A (10.77.0.1), the stand-in flight computer in namespace B
(10.77.0.2), joined by a veth pair: nothing but that link connects them (each namespace has its
own loopback). Discovery is unicast to the other side's address, as the README tells users to
set it where multicast does not pass: ``ROS_STATIC_PEERS`` (the bench side gets the flight
computer's address, the flight computer the bench's) with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``
(``--network``). What must hold: the run completes with every one of the 301 ticks commanded and
applied exactly as the external law computed them (to 1e-12 N m).

Needs root (``ip netns add``); skipped elsewhere.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
import concurrent_runs  # noqa: E402
from scenario_runs import RUN_SCENARIO, kill_leftovers, script_environment, write_scenario  # noqa: E402

from ffr_bag.bag_io import open_bag_reader  # noqa: E402

EXTERNAL = Path(__file__).parent / 'ros_helpers' / 'external_rate_damper.py'
GAIN = 500.0
LIMIT = 50.0
TICKS = 301
BENCH_NS, FC_NS = f'ffr_bench_{os.getpid()}', f'ffr_fc_{os.getpid()}'
BENCH_IP, FC_IP = '10.77.0.1', '10.77.0.2'


def _ip(*args: str) -> None:
    subprocess.run(['ip', *args], check=True, capture_output=True)


def _namespaces_up() -> str:
    """Make the two namespaces and their link; '' or why they cannot be made here."""
    if os.geteuid() != 0 or shutil.which('ip') is None:
        return 'needs root and iproute2 for network namespaces'
    try:
        _ip('netns', 'add', BENCH_NS)
        _ip('netns', 'add', FC_NS)
    except subprocess.CalledProcessError as error:
        return f'network namespaces not allowed here: {error.stderr.decode().strip()}'
    veth_a, veth_b = f'vfa{os.getpid() % 100000}', f'vfb{os.getpid() % 100000}'
    _ip('link', 'add', veth_a, 'netns', BENCH_NS, 'type', 'veth', 'peer', 'name', veth_b, 'netns', FC_NS)
    for ns, dev, address in ((BENCH_NS, veth_a, BENCH_IP), (FC_NS, veth_b, FC_IP)):
        _ip('-n', ns, 'addr', 'add', f'{address}/24', 'dev', dev)
        _ip('-n', ns, 'link', 'set', dev, 'up', 'multicast', 'on')
        _ip('-n', ns, 'link', 'set', 'lo', 'up')
        _ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', dev)  # as on a LAN: multicast leaves by the link
    return ''


def _run_case(name: str, root: Path, results: dict) -> None:
    try:
        skip = _namespaces_up()
        results[name] = {'skip': skip} if skip else {'run': _run(root)}
    except Exception as error:  # noqa: BLE001 - reported by the test
        results[name] = {'error': repr(error)}
    finally:
        for ns in (BENCH_NS, FC_NS):
            subprocess.run(['ip', 'netns', 'del', ns], capture_output=True)


def _run(root: Path):
    domain = concurrent_runs.domain_for('network', 'network')
    params = write_scenario(root / 'network.yaml', domain,
                            plant={'duration_s': 3.0, 'initial_rates_deg_s': [2.0, 2.0, 2.0]})
    env = script_environment()
    fc_env = dict(env, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET', ROS_STATIC_PEERS=BENCH_IP,
                  RMW_IMPLEMENTATION='rmw_fastrtps_cpp', ROS_LOG_DIR=str(root / 'fc_ros_logs'))
    with open(root / 'flight_computer.log', 'wb') as log:
        fc = subprocess.Popen(['ip', 'netns', 'exec', FC_NS, sys.executable, str(EXTERNAL), '--gain', str(GAIN),
                               '--limit', str(LIMIT)], env=fc_env, stdout=log, stderr=subprocess.STDOUT)
    out = root / 'run'
    try:
        done = subprocess.run(['ip', 'netns', 'exec', BENCH_NS, str(RUN_SCENARIO), str(params), '--out', str(out),
                               '--network', '--no-controller', '--startup-timeout', '30'],
                              env=dict(env, ROS_STATIC_PEERS=FC_IP), capture_output=True, text=True, timeout=180)
    finally:
        kill_leftovers(out)
        fc.terminate()
        try:
            fc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            fc.kill()
            fc.wait()
    return done, out, (root / 'flight_computer.log').read_text(errors='replace')


concurrent_runs.register('network', ('network',), _run_case, group='guards')


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """The run, side by side with the intruder tests' runs."""
    result = concurrent_runs.results('network', tmp_path_factory.getbasetemp() / 'concurrent_runs')['network']
    if 'skip' in result:
        pytest.skip(result['skip'])
    assert 'error' not in result, result['error']
    return result['run']


def test_flight_computer_in_another_namespace_closes_the_loop(run):
    done, out, fc_log = run
    assert done.returncode == 0, done.stdout + done.stderr + fc_log
    assert 'SUBNET discovery' in done.stdout
    report = json.loads((out / 'plant_report.json').read_text())
    assert report['outcome'] == 'completed' and report['ticks_commanded'] == TICKS and report['faults'] == {}
    imu: dict[int, np.ndarray] = {}
    applied: dict[int, np.ndarray] = {}
    with open_bag_reader(out / 'bag') as reader:
        for message in reader.messages(['/plant/imu', '/plant/applied_torque']):
            stamp = message.message.header.stamp.sec * 1_000_000_000 + message.message.header.stamp.nanosec
            target = imu if message.topic == '/plant/imu' else applied
            vec = message.message.angular_velocity if message.topic == '/plant/imu' else message.message.vector
            target[stamp] = np.array([vec.x, vec.y, vec.z])
    assert len(imu) == TICKS and sorted(imu) == sorted(applied)
    for stamp, omega in imu.items():
        np.testing.assert_allclose(applied[stamp], np.clip(-GAIN * omega, -LIMIT, LIMIT), rtol=0, atol=1e-12)
