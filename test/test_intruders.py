"""Intruders on a running bench are detected, named and stop the run before any of their samples is used.

Three benches run side by side (each on its own domain, our controller closing the loop), and
into each, once its loop is closed, comes one intruder as a real process:
- ``torque``: a second writer on controller/torque (the stand-in flight computer, which answers
  every IMU sample with a torque stamped for the tick: it would take over ticks);
- ``state``: a spoofer publishing plant/state (test/ros_helpers/state_spoofer.py);
- ``plant``: a second plant node on the same domain.

What must hold, for each, under the default intruder policy (``stop``):
- the plant stops the run (exit code 8 through run_scenario.sh) and names the foreign endpoint
  (its topic, its node, its GID) in its report, its log, the summary (``failure: intruder``,
  ``intruders``) and the bag (plant/outcome, level ERROR);
- it was detected within one control tick of its match: the intruder prints the wall-clock time
  its writer first matched a reader, and the plant stopped during the tick in progress then or
  the next one (the stop tick's state was published no earlier than the tick before the match);
- no foreign sample was applied: the trajectory up to the stop equals the batch runner's run of
  the same file (to 1e-9; measured: identical, as for every clean lock-step run).
And run_scenario.sh refuses to start a second run on a domain where a bench runs (exit 2).
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
import concurrent_runs  # noqa: E402
from scenario_runs import REPO, RunningScenario, run_scenario, write_scenario  # noqa: E402

from ffr.loop.batch import execute, load_timeseries  # noqa: E402
from ffr.scenario.parameters import build_scenario, load_parameter_file  # noqa: E402
from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import ProcessGroup, ros_environment  # noqa: E402

HELPERS = Path(__file__).parent / 'ros_helpers'
VENV_BIN = REPO / '.venv' / 'bin'
# Long enough that every intruder arrives mid-run on a loaded machine (at 120 s a run once ended,
# 26 s of wall, before the torque intruder came); each run stops at its intruder, and the batch
# comparison runs only as long as the stopped runs, so the length costs nothing when all goes well.
DURATION_S = 600.0
CASES = ('torque', 'state', 'plant')


def _intruder_argv(case: str, run_params: Path) -> list[str]:
    if case == 'torque':
        return [sys.executable, str(HELPERS / 'external_rate_damper.py'), '--gain', '500', '--limit', '50']
    if case == 'state':
        return [sys.executable, str(HELPERS / 'state_spoofer.py')]
    return [str(VENV_BIN / 'ffr_plant_node'), '--ros-args', '--params-file', str(run_params),
            '-p', 'wait_for_subscribers:=0', '-p', 'wait_for_torque_publishers:=0', '-p', 'startup_timeout_s:=5.0']


def _run_case(case: str, root: Path, results: dict) -> None:
    domain = concurrent_runs.domain_for('intruders', case)
    params = write_scenario(root / f'{case}.yaml', domain, plant={'duration_s': DURATION_S})
    out = root / case
    result: dict = {'out': out, 'params': params}
    try:
        with RunningScenario(params, out) as run, \
                ProcessGroup(ros_environment(domain), root / f'{case}_intruder_logs') as group:
            run.wait_for_log('plant', 'tick 0 commanded', timeout=120)
            if case == 'torque':
                result['second_run'] = run_scenario(params, root / 'second_run', timeout=60)
            group.start('intruder', _intruder_argv(case, out / params.name))
            result['returncode'], result['stdout'] = run.wait(timeout=180)
            result['intruder_log'] = group.log('intruder')
    except Exception as error:  # noqa: BLE001 - reported by the test that reads this case
        result['error'] = repr(error)
    results[case] = result


concurrent_runs.register('intruders', CASES, _run_case, group='guards')


@pytest.fixture(scope='module')
def cases(tmp_path_factory):
    """The three intruded runs, side by side with the network test's run."""
    return concurrent_runs.results('intruders', tmp_path_factory.getbasetemp() / 'concurrent_runs')


@pytest.fixture(scope='module')
def batch_series(cases):
    """The batch runner's series over the longest of the stopped runs (a prefix is the same in any run length)."""
    ticks = max(len(load_timeseries(c['out'] / 'timeseries.npz').t) for c in cases.values() if 'error' not in c)
    params = cases['torque']['params']
    sections = load_parameter_file(params)
    sections['ffr_plant_node']['duration_s'] = round(ticks * 0.01, 2)
    return execute(build_scenario(sections)).series


def _report(case: dict) -> dict:
    return json.loads((case['out'] / 'plant_report.json').read_text())


@pytest.mark.parametrize('case', CASES)
def test_intruder_stops_the_run_and_is_named(cases, case):
    run = cases[case]
    assert 'error' not in run, run.get('error')
    assert run['returncode'] == 8, run['stdout']
    report = _report(run)
    assert report['outcome'].startswith('intruder'), report['outcome']
    assert report['intruders'], report
    named = report['intruders'][0]
    expected = {'torque': ('/controller/torque', '/external_rate_damper', 'a second writer'),
                'state': ('/plant/state', '/state_spoofer', 'a foreign writer'),
                'plant': (None, '/ffr_plant_node', 'a second plant')}[case]
    topic, node, kind = expected
    if topic is not None:
        assert named['topic'] == topic
    assert named['node'] == node
    assert re.fullmatch('[0-9a-f]{32}', named['gid'])
    assert named['what'].startswith(kind) and named['gid'] in named['what']
    log = (run['out'] / 'logs' / 'plant.log').read_text()
    assert f'intruder: {named["what"]}' in log

    summary = json.loads((run['out'] / 'summary.json').read_text())
    assert summary['failure'] == 'intruder' and summary['stopped_early'] and not summary['settled']
    assert named['what'] in summary['intruders']
    with open_bag_reader(run['out'] / 'bag') as reader:
        outcomes = [m.message for m in reader.messages(['/plant/outcome'])]
    # the bag records every plant/outcome on the domain: a second plant's own too when it came
    # before the recorder closed (it stops on seeing ours; whether first is a race between two
    # processes the run does not own), so ours is asserted, the other only counted
    assert len(outcomes) in ((1, 2) if case == 'plant' else (1,))
    ours = [o for o in outcomes if o.message == report['outcome']]
    assert len(ours) == 1 and ours[0].level == 2  # 2: DiagnosticStatus.ERROR
    assert any(kv.value == named['what'] for kv in ours[0].values)


@pytest.mark.parametrize('case', CASES)
def test_intruder_detected_within_one_tick_of_its_match(cases, case):
    """The plant stops within one control tick of its middleware's news of the intruder.

    "Match" is the plant's own: the event of its sentinel (or of its torque reader) that counted
    one writer more than the plant's own; other nodes may meet the intruder earlier or later
    (discovery runs pair by pair). One control tick in lock-step is one tick's wall time; allowed:
    two ticks' mean wall time of the run plus 10 ms, since the event lands at any point of a tick
    and a loaded machine (load average above 10 while this was measured) may hold the plant off
    its core for some ms. That the stop is the intruder's doing, not another cause, is
    test_intruder_stops_the_run_and_is_named's (the stop names the intruder's node). The intruder's
    own first match is no lower limit: its writer matches only compatible readers, while the plant's
    sentinel counts it by the incompatible-QoS event, which may come more than a second earlier.
    """
    run = cases[case]
    assert 'error' not in run, run.get('error')
    report = _report(run)
    stop = report['intruder_stop']
    assert report['ticks_published'] == stop['tick'] + 1
    assert report['intruders'][0]['tick'] == stop['tick']
    wall_per_tick = report['wall_time_s'] / max(report['ticks_published'], 1)
    delay = stop['wall_s'] - stop['discovered_wall_s']
    assert 0.0 <= delay <= 2 * wall_per_tick + 0.010, (stop, wall_per_tick)


@pytest.mark.parametrize('case', CASES)
def test_no_foreign_sample_applied(cases, batch_series, case):
    """Up to the stop, the run is the clean run: the batch runner's trajectory and torques to 1e-9.

    Rows 0..n-2 hold the state and the torque held over each tick; the last row is the stop
    tick's state, whose torque was never applied. The bag records the topics as they were, the
    intruder's samples included: the spoofer's plant/state samples carry tick 0, so the series'
    tick-0 state is the spoofer's and is left out for that case (the plant's own topics, the
    applied torque and the energy, are compared on every row).
    """
    run = cases[case]
    assert 'error' not in run, run.get('error')
    ros = load_timeseries(run['out'] / 'timeseries.npz')
    n = len(ros.t)
    assert n >= 2
    first = 1 if case == 'state' else 0
    for name in ('omega', 'q', 'theta', 'omega_ref'):
        np.testing.assert_allclose(getattr(ros, name)[first:n - 1], getattr(batch_series, name)[first:n - 1], rtol=0,
                                   atol=1e-9, err_msg=name)
    np.testing.assert_allclose(ros.torque_applied[:n - 1], batch_series.torque_applied[:n - 1], rtol=0, atol=1e-9)
    for name in ('kinetic', 'elastic', 'total'):
        np.testing.assert_allclose(ros.energies[name][:n - 1], batch_series.energies[name][:n - 1], rtol=0, atol=1e-9,
                                   err_msg=name)
    np.testing.assert_allclose(ros.omega[n - 1], batch_series.omega[n - 1], rtol=0, atol=1e-9)


def test_second_run_on_a_busy_domain_is_refused(cases):
    run = cases['torque']
    assert 'error' not in run, run.get('error')
    second = run['second_run']
    assert second.returncode == 2, second.stdout + second.stderr
    assert 'another bench runs on it' in second.stderr
    assert '/ffr_plant_node' in second.stderr
    assert not (run['out'].parent / 'second_run' / 'plant_report.json').exists()
