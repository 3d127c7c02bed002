"""Real-time mode through the ROS graph: the plant paces itself on the wall clock.

A 3 s real-time run of the default scenario (100 Hz control, 1 kHz plant). What must hold:
- pacing: the loop cannot finish before the simulated time has passed on the wall clock
  (wall >= 3 s; the lower bound is the pacing rule itself, not a performance figure);
- /clock and the tick topics are published at every control tick (301 stamps, 10 ms apart);
- every command is stamped with a tick the plant published, and the plant measured a latency for
  each command it took (count = commanded ticks > 0), counted deadline misses and overruns;
- the bag has the applied torque and the summary is made from it.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import run_scenario, write_scenario  # noqa: E402

from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import domain_id_for  # noqa: E402


def test_realtime_run_is_paced_and_reports_latency(tmp_path):
    params = write_scenario(tmp_path / 'rt.yaml', domain_id_for('realtime'), plant={'duration_s': 3.0})
    done = run_scenario(params, tmp_path / 'run', '--mode', 'realtime')
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads((tmp_path / 'run' / 'plant_report.json').read_text())
    assert report['mode'] == 'realtime' and report['outcome'] == 'completed'
    assert report['wall_time_s'] >= 3.0
    assert report['ticks_published'] == 301
    assert 0 < report['ticks_commanded'] <= 301
    assert report['command_latency']['count'] == report['ticks_commanded']
    assert report['deadline_misses'] >= 0 and report['step_overruns'] >= 0
    # which ticks missed: each once, in order, a tick whose successor was published
    missed = report['deadline_missed_ticks']
    assert len(missed) == report['deadline_misses'] and missed == sorted(set(missed))
    assert all(0 <= k < 300 for k in missed)
    with open_bag_reader(tmp_path / 'run' / 'bag') as reader:
        counts = reader.message_counts
        clock = [m.message.clock.sec * 1_000_000_000 + m.message.clock.nanosec for m in reader.messages(['/clock'])]
        torque_stamps = {m.message.header.stamp.sec * 1_000_000_000 + m.message.header.stamp.nanosec
                         for m in reader.messages(['/controller/torque'])}
    assert clock == [k * 10_000_000 for k in range(301)]
    assert counts['/plant/state'] == 301
    assert torque_stamps <= {k * 10_000_000 for k in range(301)}
    assert counts['/plant/applied_torque'] >= 1
    summary = json.loads((tmp_path / 'run' / 'summary.json').read_text())
    assert summary['ros']['mode'] == 'realtime'
