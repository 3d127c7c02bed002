"""Lock-step runs of the default scenario through the ROS graph, as real processes.

scripts/run_scenario.sh starts the plant, guidance and controller nodes and the recorder on a
private ROS_DOMAIN_ID on this host; the batch runner runs the same parameter file in-process.
What must hold:

- the ROS run's recorded trajectory (rates, pseudo angles, attitude, references, torques,
  energies, tip deflections) equals the batch runner's to 1e-9 (it is the same floating-point
  computation in the same order; measured difference 0);
- two lock-step runs of the same file record identical message payloads on every topic
  (compared as decoded messages: serialised padding bytes are not defined);
- the bag holds every topic of the contract with one message per control tick (5 s at 100 Hz:
  501 ticks, 0..500), tick stamps in steps of exactly 10 ms, no gaps; with the default ideal
  sensor plant/true_state (recorded, but published only for a sensor model that is not ideal)
  stays empty and the summary takes the truth from plant/state;
- summary.json of the ROS run has the batch runner's keys, the same settling figures and the same
  criteria (the true attitude, the panel, the pseudo angles: ffr.loop.criteria);
- the controller node ran the scenario's laws on the true attitude (attitude_error: quaternion):
  the paper's pseudo-angle form gives other torques;
- the guidance ran with its reference preview (synchronisation depends on time alone), so the
  equalities above hold with references published a tick ahead.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import assert_same_series, plain, run_scenario, write_scenario  # noqa: E402

from ffr.loop.batch import load_timeseries, run_from_params, run_parameters  # noqa: E402
from ffr.scenario.parameters import load_parameter_file  # noqa: E402
from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import domain_id_for  # noqa: E402

DURATION_S = 5.0
TICKS = 501
MARKER_ARRAYS = 101  # plant/markers at the default 20 Hz of sim time: t = 0, 0.05, ..., 5 s
TOPICS = ('/clock', '/plant/state', '/plant/imu', '/plant/energy', '/plant/panels', '/plant/applied_torque',
          '/guidance/reference', '/controller/torque', '/controller/status')


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    """Two ROS lock-step runs and one batch run of the same 5 s parameter file."""
    root = tmp_path_factory.mktemp('lockstep')
    params = write_scenario(root / 'chaser_sync_indi.yaml', domain_id_for('lockstep'), plant={'duration_s': DURATION_S})
    results = {}
    for name in ('ros_a', 'ros_b'):
        done = run_scenario(params, root / name)
        assert done.returncode == 0, done.stdout + done.stderr
        results[name] = root / name
    run_from_params(params, root / 'batch')
    results['batch'] = root / 'batch'
    return results


def test_ros_run_matches_batch_runner(runs, tmp_path):
    batch = load_timeseries(runs['batch'] / 'timeseries.npz')
    ros = load_timeseries(runs['ros_a'] / 'timeseries.npz')
    assert_same_series(ros, batch, TICKS)
    # The scenario's laws act on the true attitude (attitude_error: quaternion): the controller node
    # ran that form, since the paper's pseudo-angle form commands other torques within the first
    # second (measured 0.065 N m; bound 1e-3 N m, a million times the equality's tolerance).
    params = write_scenario(tmp_path / 'pseudo.yaml', 0, plant={'duration_s': 1.0},
                            controller={'attitude_error': 'pseudo_angles'})
    pseudo = run_parameters(load_parameter_file(params)).series
    assert abs(pseudo.torque_applied - ros.torque_applied[:len(pseudo.t)]).max() > 1e-3


def test_summary_has_batch_keys_and_figures(runs):
    batch = json.loads((runs['batch'] / 'summary.json').read_text())
    ros = json.loads((runs['ros_a'] / 'summary.json').read_text())
    assert set(batch) - {'build_wall_time_s'} <= set(ros)
    # the same judgement (ffr.loop.criteria) of the same series; times to 1e-9 s, since the ROS series
    # takes them from the tick stamps (2.51) and the batch one as t0 + k dt (2.5100000000000002)
    assert _rounded(ros['criteria']) == _rounded(batch['criteria'])
    for key in ('settled', 'settle_time_s', 'final_rate_error_deg_s', 'final_angle_error_deg', 'peak_torque_nm',
                'saturation_fraction', 'peak_tip_deflection_m', 'energy_drift_rel', 'sim_time_s', 'switch_time_s',
                'peak_rate_deg_s', 'stopped_early', 'final_attitude_error_deg'):
        assert _rounded(ros[key]) == _rounded(batch[key]), key
    assert ros['ros']['outcome'] == 'completed'
    assert ros['ros']['faults'] == {}
    assert ros['bag_record']['truth_topic'] == '/plant/state'
    assert 'the reference of each next tick is published ahead' in (runs['ros_a'] / 'logs' / 'guidance.log').read_text()
    for name in ('rates.png', 'torques.png', 'tip_deflections.png', 'energies.png', 'angle_errors.png'):
        assert (runs['ros_a'] / name).stat().st_size > 0


def _rounded(value):
    """`value` with every float rounded to 9 decimals (nested dicts too)."""
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return round(value, 9) if isinstance(value, float) else value


def _messages(bag: Path) -> dict[str, list]:
    with open_bag_reader(bag) as reader:
        out: dict[str, list] = {}
        for message in reader.messages():
            out.setdefault(message.topic, []).append((message.timestamp_ns, plain(message.message)))
    return out


def test_two_lockstep_runs_record_identical_payloads(runs):
    a = _messages(runs['ros_a'] / 'bag')
    b = _messages(runs['ros_b'] / 'bag')
    # plant/outcome: one message at the end without a header, stamped at the bag's latest stamp
    # when it came: on the sim-time axis at the last tick (within a tick: the last tick's topics
    # come from several writers), not at the recorder's wall clock; the same payload in both runs
    outcome_a, outcome_b = a.pop('/plant/outcome'), b.pop('/plant/outcome')
    assert [m for _, m in outcome_a] == [m for _, m in outcome_b]
    clock = [t for t, _ in a['/clock']]
    for (stamp, _) in (outcome_a[0], outcome_b[0]):
        assert clock[-2] <= stamp <= clock[-1]
    assert set(a) == set(b) == set(TOPICS) | {'/plant/markers'}
    for topic in TOPICS:
        assert len(a[topic]) == len(b[topic]) == TICKS, topic
        assert a[topic] == b[topic], f'{topic}: payloads or timestamps differ'
    # the 3D markers too (20 Hz of sim time), ghost axes included: the same bag twice
    assert len(a['/plant/markers']) == MARKER_ARRAYS and a['/plant/markers'] == b['/plant/markers']


def test_bag_holds_every_topic_once_per_tick_without_gaps(runs):
    with open_bag_reader(runs['ros_a'] / 'bag') as reader:
        counts = dict(reader.message_counts)
        assert counts.pop('/plant/true_state', 0) == 0  # ideal sensor: plant/state is the truth
        assert counts.pop('/plant/outcome') == 1  # why the run ended, once
        assert counts.pop('/plant/markers') == MARKER_ARRAYS
        assert counts == {topic: TICKS for topic in TOPICS}
        stamps: dict[str, list[int]] = {}
        ticks: dict[str, list[int]] = {}
        for message in reader.messages(list(TOPICS)):
            msg = message.message
            if message.topic == '/plant/markers':
                continue  # no header of its own (each marker has one); counted above
            stamp = msg.clock if message.topic == '/clock' else msg.header.stamp
            stamps.setdefault(message.topic, []).append(stamp.sec * 1_000_000_000 + stamp.nanosec)
            if hasattr(msg, 'tick'):
                ticks.setdefault(message.topic, []).append(int(msg.tick))
    expected = [k * 10_000_000 for k in range(TICKS)]
    for topic in TOPICS:
        assert stamps[topic] == expected, topic
    for topic, seen in ticks.items():
        assert seen == list(range(TICKS)), topic
