"""Replay of a recorded lock-step run drives a fresh controller_node to the recorded torques.

A 3 s lock-step run is recorded with run_scenario.sh; scripts/replay.sh then publishes the bag's
plant and guidance topics (and /clock) back while a new controller_node built from the run's
parameter file listens, and compares its controller/torque with the recorded one. The
controller is deterministic and gets the same inputs in the same order, so every one of the 301
recorded torques must be answered and equal to 1e-12 N m (measured: exactly equal). A replay
that names a topic the bag lacks is refused with exit code 2.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import REPLAY, run_scenario, script_environment, write_scenario  # noqa: E402

from ffr_ros.processes import ProcessGroup, domain_id_for, ros_environment  # noqa: E402

BIN = Path(sys.executable).parent


def test_replay_compare_reproduces_recorded_torques(tmp_path):
    domain = domain_id_for('replay')
    params = write_scenario(tmp_path / 'replayed.yaml', domain, plant={'duration_s': 3.0})
    done = run_scenario(params, tmp_path / 'run')
    assert done.returncode == 0, done.stdout + done.stderr
    run_params = tmp_path / 'run' / 'replayed.yaml'
    with ProcessGroup(ros_environment(domain), tmp_path / 'replay_logs') as group:
        group.start('controller', [str(BIN / 'controller_node'), '--ros-args', '--params-file', str(run_params)])
        replay = subprocess.run(
            [str(REPLAY), str(tmp_path / 'run' / 'bag'), '--rate', '0', '--compare', 'controller/torque',
             '--report', str(tmp_path / 'compare.json')],
            env=script_environment(), capture_output=True, text=True, timeout=90)
        assert replay.returncode == 0, replay.stdout + replay.stderr + group.log('controller')
    report = json.loads((tmp_path / 'compare.json').read_text())
    assert report['recorded'] == 301
    assert report['matched'] == 301 and report['missing'] == 0
    assert max(report['max_abs_diff']) <= 1e-12


def test_replay_refuses_a_topic_the_bag_lacks(tmp_path):
    domain = domain_id_for('replay_bad')
    params = write_scenario(tmp_path / 'short.yaml', domain, plant={'duration_s': 0.5})
    done = run_scenario(params, tmp_path / 'run')
    assert done.returncode == 0, done.stdout + done.stderr
    replay = subprocess.run([str(REPLAY), str(tmp_path / 'run' / 'bag'), '--topics', 'plant/nothing'],
                            env=script_environment(), capture_output=True, text=True, timeout=60)
    assert replay.returncode == 2
    assert "'/plant/nothing'" in replay.stderr and 'not in the bag' in replay.stderr
