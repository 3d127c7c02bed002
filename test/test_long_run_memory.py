"""A 600 s lock-step stack run through the ROS graph loses no message, and the plant's memory stays
flat: its resident set at the end is within 5 MB of its value 10 s (wall) into the loop.

The plant's memory used to grow by about 160 bytes per tick (a dict of every tick's publication
time and a list of every command latency: about 100 MB per simulated day at 1 kHz); both are
bounded now (ffr_plant_node.plant_node.PUBLISHED_WALL_KEPT, RunReport.add_latency). The 5 MB
bound is the issue's; the old growth over this run's 60001 ticks was about 10 MB.

The run starts in the background when the session starts (test/ros_helpers/long_stack_run.py).
"""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
import long_stack_run  # noqa: E402


@pytest.mark.timeout(1500)  # about 105 s on an idle machine; a loaded one takes several times that
def test_long_stack_run_loses_nothing_and_the_plant_memory_is_flat():
    run = long_stack_run.result(None)  # started by the session (conftest), else now
    assert 'error' not in run, run['error']
    code, output, summary, samples = run['code'], run['output'], run['summary'], run['samples']
    assert code == 0, output
    assert summary['outcome'] == 'completed'
    record = summary['record']
    assert record['complete'] is True and record['incomplete_topics'] == {}, record
    assert record['recorded']['/plant/state'] == 60001
    after_10s = next(rss for t, rss in samples if t >= 10.0)
    final = samples[-1][1]
    assert samples[-1][0] > 40.0, 'too few samples: the run ended early'
    assert final - after_10s <= 5 * 1024 * 1024, (after_10s, final)
