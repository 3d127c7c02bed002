"""SIGKILL of run_scenario.sh mid-run: every node it started ends within seconds, and the bag is
closed and readable (issue: the recorder, guidance and controller kept running 80 s later and the
bag was never finalised).

The nodes ask the kernel for SIGTERM when the script dies (prctl PR_SET_PDEATHSIG, armed by
FFR_STOP_WITH_PARENT=1 that the script exports), and end the way they end on SIGTERM.
"""
from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import RunningScenario, write_scenario  # noqa: E402

from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import domain_id_for  # noqa: E402

NODES = ('recorder', 'guidance', 'controller', 'plant')


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie (exited, not yet reaped by its parent) is not running
    try:
        return Path(f'/proc/{pid}/stat').read_text().split(')')[-1].split()[0] != 'Z'
    except OSError:
        return False


def test_killed_script_leaves_no_node_and_a_readable_bag(tmp_path):
    params = write_scenario(tmp_path / 'long.yaml', domain_id_for('script-killed'), plant={'duration_s': 60.0})
    with RunningScenario(params, tmp_path / 'run') as run:
        pids = {name: run.pid_of(name) for name in NODES}
        run.wait_for_log('plant', 'tick 0')
        time.sleep(1.0)
        run.process.send_signal(signal.SIGKILL)
        run.process.wait(timeout=10)
        deadline = time.monotonic() + 15.0
        while time.monotonic() < deadline and any(_alive(pid) for pid in pids.values()):
            time.sleep(0.1)
        assert {name: _alive(pid) for name, pid in pids.items()} == {name: False for name in NODES}
    with open_bag_reader(tmp_path / 'run' / 'bag') as reader:
        counts = dict(reader.message_counts)
    assert counts.get('/plant/state', 0) > 50
    assert 'SIGTERM' in (tmp_path / 'run' / 'logs' / 'recorder.log').read_text(errors='replace')


def test_killed_plant_is_reported_as_stopped_early(tmp_path):
    """SIGKILL of the plant mid-run: the summary says the run stopped early and why (it said
    stopped_early: false), and the script's exit code is not 0."""
    import json

    params = write_scenario(tmp_path / 'long.yaml', domain_id_for('plant-killed'), plant={'duration_s': 60.0})
    with RunningScenario(params, tmp_path / 'run') as run:
        plant = run.pid_of('plant')
        run.wait_for_log('plant', 'tick 0')
        time.sleep(1.0)
        os.kill(plant, signal.SIGKILL)
        code, output = run.wait(timeout=120)
    assert code == 6, output  # a node of the run was lost (docs/faults.md)
    summary = json.loads((tmp_path / 'run' / 'summary.json').read_text())
    assert summary['stopped_early'] is True and summary['settled'] is False
    assert summary['failure'] == 'plant_lost'
    assert summary['sim_time_s'] < 30.0
