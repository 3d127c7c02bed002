"""A 600 s lock-step stack run through the ROS graph loses no message, and the plant's memory stays
flat: its resident set at the end is within 5 MB of its value 10 s (wall) into the loop.

The plant's memory used to grow by about 160 bytes per tick (a dict of every tick's publication
time and a list of every command latency: about 100 MB per simulated day at 1 kHz); both are
bounded now (ffr_plant_node.plant_node.PUBLISHED_WALL_KEPT, RunReport.add_latency). The 5 MB
bound is the issue's; the old growth over this run's 60001 ticks was about 10 MB.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import REPO, RunningScenario, write_scenario  # noqa: E402

from ffr_ros.processes import domain_id_for  # noqa: E402

STACK = REPO / 'params' / 'stack_detumbling_rate_p_rigid_hub.yaml'


def _rss_bytes(pid: int) -> int | None:
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


@pytest.mark.timeout(1500)  # about 105 s on an idle machine; a loaded one takes several times that
def test_long_stack_run_loses_nothing_and_the_plant_memory_is_flat(tmp_path):
    params = write_scenario(tmp_path / 'stack.yaml', domain_id_for('long-stack'), base=STACK)
    out = tmp_path / 'run'
    samples: list[tuple[float, int]] = []
    with RunningScenario(params, out, '--no-plots') as run:
        run.wait_for_log('plant', 'tick 0 commanded', timeout=120)
        plant = run.pid_of('plant')
        start = time.monotonic()
        while run.process.poll() is None:
            rss = _rss_bytes(plant)
            if rss is None:
                break
            if not (out / 'plant_report.json').exists():  # still in the loop
                samples.append((time.monotonic() - start, rss))
            time.sleep(0.5)
        code, output = run.wait(timeout=600)
    assert code == 0, output
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['outcome'] == 'completed'
    record = summary['record']
    assert record['complete'] is True and record['incomplete_topics'] == {}, record
    assert record['recorded']['/plant/state'] == 60001
    after_10s = next(rss for t, rss in samples if t >= 10.0)
    final = samples[-1][1]
    assert samples[-1][0] > 40.0, 'too few samples: the run ended early'
    assert final - after_10s <= 5 * 1024 * 1024, (after_10s, final)
