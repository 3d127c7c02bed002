"""ROS graph benchmarks: lock-step speed against the batch runner, real-time command latency.

Measures, each through scripts/run_scenario.sh (nodes and recorder as separate processes on a
private domain of this host), and writes bench/out/ros.json:

- lock-step wall time of 120 s of chaser synchronisation (params/chaser_sync_indi.yaml) and of
  600 s of stack detumbling (params/stack_detumbling_rate_p_rigid_hub.yaml) as a ratio to real
  time (targets: >= 10x and >= 5x), next to the batch runner's wall time for the same file;
  the plant's loop wall time is split into publishing, waiting for the command and integrating;
  once with plant, guidance and controller under SCHED_FIFO 50 (where this machine permits it:
  the figures the targets are judged on) and once with normal scheduling;
- real-time mode (100 Hz control, 1 kHz plant) on the chaser scenario for 600 s (``--quick``:
  30 s): command round-trip latency (plant/state published -> controller/torque of that tick
  received by the plant) median and p99 (target p99 < 2 ms), deadline misses (target 0) and plant
  step overruns; once with plant, guidance and controller under SCHED_FIFO 50
  (``run_scenario.sh --rt-priority 50``, where this machine permits it) and once with normal
  scheduling;
- the platform's own floor: how late a 1 kHz loop that does nothing wakes up on this machine
  under the same scheduling (bench/timer_jitter.py, 120 s; ``--quick``: 10 s).

- with ``--flight-computer``, only the real-time case once more, side by side: our controller and
  then a flight computer on Eclipse Cyclone DDS without ROS (test/ros_helpers/cyclone_rate_damper.py,
  ``--no-controller``; under SCHED_FIFO too where permitted), each ``--fc-duration`` s (default
  60), latency median and p99 and deadline misses of both, with the load average before and after
  each; written into bench/out/ros.json under ``realtime_flight_computer`` (the other figures kept).

Usage: python bench/bench_ros.py [--quick] | --flight-computer [--fc-duration S]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
REPO = HERE.parent

from ffr.loop.batch import run_from_params  # noqa: E402
from ffr_ros.processes import domain_id_for, ros_environment  # noqa: E402

CHASER = REPO / 'params' / 'chaser_sync_indi.yaml'
STACK = REPO / 'params' / 'stack_detumbling_rate_p_rigid_hub.yaml'


def scenario_copy(source: Path, folder: Path, domain_id: int, **plant: object) -> Path:
    """`source` with its own domain id (and plant keys replaced), written into `folder`."""
    content = yaml.safe_load(source.read_text())
    section = content['ffr_plant_node']['ros__parameters']
    section['domain_id'] = domain_id
    section.update(plant)
    path = folder / source.name
    path.write_text(yaml.safe_dump(content, sort_keys=False))
    return path


def ros_run(params: Path, out: Path, *args: str) -> dict:
    """Run run_scenario.sh; return its wall time and the plant's run report."""
    start = time.perf_counter()
    done = subprocess.run([str(REPO / 'scripts' / 'run_scenario.sh'), str(params), '--out', str(out), *args],
                          capture_output=True, text=True, env=dict(os.environ))
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f'run_scenario.sh {params.name} failed ({done.returncode}):\n{done.stdout}\n{done.stderr}')
    report = json.loads((out / 'plant_report.json').read_text())
    summary = json.loads((out / 'summary.json').read_text())
    return {'script_wall_s': wall, 'report': report, 'summary': summary}


def lockstep_case(name: str, source: Path, folder: Path, fifo: bool, batch: dict | None = None) -> dict:
    """One lock-step ROS run of `source` (under SCHED_FIFO when `fifo`) next to the batch runner's
    run of the same file (`batch`: a result of an earlier call to reuse, else run here)."""
    label = f'{name}_fifo' if fifo else f'{name}_normal'
    params = scenario_copy(source, folder, domain_id_for(f'bench_{label}'))
    extra = ('--rt-priority', str(RT_PRIORITY)) if fifo else ()
    ros = ros_run(params, folder / f'{label}_ros', *extra)
    if batch is None:
        batch_start = time.perf_counter()
        summary = run_from_params(params, folder / f'{name}_batch').summary
        batch = {'wall_time_s': float(summary['wall_time_s']), 'total_wall_s': time.perf_counter() - batch_start,
                 'settled': summary['settled']}
    sim = float(ros['report']['sim_time_s'])
    loop = float(ros['report']['wall_time_s'])
    return {
        'scenario': source.name,
        'scheduling': f'SCHED_FIFO {RT_PRIORITY} (plant, guidance, controller)' if fifo else 'normal',
        'sim_time_s': sim,
        'ros_loop_wall_s': loop,
        'ros_real_time_ratio': sim / loop,
        'ros_script_wall_s': ros['script_wall_s'],
        'ros_loop_wall_by_phase_s': ros['report'].get('wall_time_by_phase_s', {}),
        'ros_command_latency_ms': ros['report']['command_latency'],
        'batch_loop_wall_s': batch['wall_time_s'],
        'batch_real_time_ratio': sim / batch['wall_time_s'],
        'batch_total_wall_s': batch['total_wall_s'],
        'settled_ros': ros['summary']['settled'],
        'settled_batch': batch['settled'],
    }


def batch_of(case: dict) -> dict:
    """The batch runner's figures of a lock-step case, to reuse for the same file."""
    return {'wall_time_s': case['batch_loop_wall_s'], 'total_wall_s': case['batch_total_wall_s'],
            'settled': case['settled_batch']}


RT_PRIORITY = 50


def fifo_permitted() -> bool:
    """True when this process may start programs under SCHED_FIFO (root, CAP_SYS_NICE, rtprio)."""
    return subprocess.run(['chrt', '-f', str(RT_PRIORITY), 'true'], capture_output=True).returncode == 0


def realtime_case(duration: float, folder: Path, fifo: bool) -> dict:
    name = 'realtime_fifo' if fifo else 'realtime_normal'
    params = scenario_copy(CHASER, folder, domain_id_for(f'bench_{name}'), duration_s=duration)
    extra = ('--rt-priority', str(RT_PRIORITY)) if fifo else ()
    ros = ros_run(params, folder / name, '--mode', 'realtime', *extra)
    report = ros['report']
    return {
        'scenario': CHASER.name,
        'scheduling': f'SCHED_FIFO {RT_PRIORITY} (plant, guidance, controller)' if fifo else 'normal',
        'sim_time_s': float(report['sim_time_s']),
        'loop_wall_s': float(report['wall_time_s']),
        'control_rate_hz': 1.0 / float(report['control_dt_s']),
        'plant_rate_hz': 1000.0,
        'command_latency_ms': report['command_latency'],
        'ticks_published': report['ticks_published'],
        'ticks_commanded': report['ticks_commanded'],
        'deadline_misses': report['deadline_misses'],
        'deadline_missed_ticks': report.get('deadline_missed_ticks', []),
        'step_overruns': report['step_overruns'],
        'rejected_commands': report['rejected_commands'],
    }


CYCLONE_FC = REPO / 'test' / 'ros_helpers' / 'cyclone_rate_damper.py'
CYCLONE_CONFIG = REPO / 'config' / 'cyclonedds' / 'localhost.xml'


def realtime_flight_computer_case(duration: float, folder: Path, fifo: bool, computer: str) -> dict:
    """Real time on the chaser, commanded by our controller_node or by the Cyclone DDS flight computer."""
    name = f'rt_{computer}_{"fifo" if fifo else "normal"}'
    domain = domain_id_for(f'bench_{name}')
    params = scenario_copy(CHASER, folder, domain, duration_s=duration)
    extra = ('--rt-priority', str(RT_PRIORITY)) if fifo else ()
    load_before = os.getloadavg()
    fc = None
    if computer == 'cyclone':
        env = ros_environment(domain)
        env['CYCLONEDDS_URI'] = CYCLONE_CONFIG.as_uri()
        prefix = ['chrt', '-f', str(RT_PRIORITY)] if fifo else []
        # limit 50 N m and gain 500 N m s/rad: rate damping, the same work per tick as a law
        fc = subprocess.Popen([*prefix, sys.executable, str(CYCLONE_FC), '--domain', str(domain)], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        extra += ('--no-controller',)
    try:
        ros = ros_run(params, folder / name, '--mode', 'realtime', *extra)
    finally:
        if fc is not None:
            fc.terminate()
            fc.wait(timeout=20)
    report = ros['report']
    return {
        'commanded_by': 'controller_node (ours, rclpy, Fast DDS)' if computer == 'ours' else
                        'Cyclone DDS flight computer without ROS (cyclonedds 11.0.1, XCDR1, rate damping)',
        'scheduling': f'SCHED_FIFO {RT_PRIORITY} (plant, guidance, controller or flight computer)' if fifo
                      else 'normal',
        'sim_time_s': float(report['sim_time_s']),
        'command_latency_ms': report['command_latency'],
        'ticks_published': report['ticks_published'],
        'ticks_commanded': report['ticks_commanded'],
        'deadline_misses': report['deadline_misses'],
        'step_overruns': report['step_overruns'],
        'rejected_commands': report['rejected_commands'],
        'load_average_before': load_before,
        'load_average_after': os.getloadavg(),
    }


def flight_computer_benchmark(duration: float) -> dict:
    """Our controller and the Cyclone flight computer in real time, alternated in one session."""
    fifo = fifo_permitted()
    result: dict = {'measured_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()), 'duration_s': duration,
                    'cpu_count': os.cpu_count(), 'load_average_at_start': os.getloadavg(), 'cases': {}}
    with tempfile.TemporaryDirectory(prefix='bench_ros_fc_') as tmp:
        folder = Path(tmp)
        ros_run(scenario_copy(CHASER, folder, domain_id_for('bench_warmup'), duration_s=1.0), folder / 'warmup')
        for scheduling in ((True, False) if fifo else (False,)):
            for computer in ('ours', 'cyclone'):
                key = f'{computer}_{"fifo" if scheduling else "normal"}'
                result['cases'][key] = realtime_flight_computer_case(duration, folder, scheduling, computer)
                print(key, json.dumps(result['cases'][key], indent=2), flush=True)
    result['load_average_at_end'] = os.getloadavg()
    return result


def timer_jitter(seconds: float, fifo: bool) -> dict:
    """bench/timer_jitter.py under the given scheduling: the platform's own wake-up lateness."""
    prefix = ['chrt', '-f', str(RT_PRIORITY)] if fifo else []
    env = ros_environment(domain_id_for('bench_jitter'))
    done = subprocess.run([*prefix, sys.executable, str(HERE / 'timer_jitter.py'), str(seconds)],
                          capture_output=True, text=True, env=env, check=True)
    data = json.loads(done.stdout.strip().splitlines()[-1])
    data['scheduling'] = f'SCHED_FIFO {RT_PRIORITY}' if fifo else 'normal'
    return data


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--quick', action='store_true', help='30 s of real time instead of 600 s')
    parser.add_argument('--flight-computer', action='store_true',
                        help='only real time: our controller beside a Cyclone DDS flight computer')
    parser.add_argument('--fc-duration', type=float, default=60.0, help='s of real time per case (default 60)')
    args = parser.parse_args()
    out_dir = HERE / 'out'
    out_dir.mkdir(exist_ok=True)
    if args.flight_computer:
        path = out_dir / 'ros.json'
        previous = json.loads(path.read_text()) if path.is_file() else {}
        previous['realtime_flight_computer'] = flight_computer_benchmark(args.fc_duration)
        path.write_text(json.dumps(previous, indent=2) + '\n')
        return 0
    # Other work on the machine slows every process of the graph: record how busy it was.
    result: dict = {'quick': args.quick, 'cpu_count': os.cpu_count(), 'load_average_at_start': os.getloadavg()}
    with tempfile.TemporaryDirectory(prefix='bench_ros_') as tmp:
        folder = Path(tmp)
        # A short run first: numba's on-disk caches are filled before anything is timed.
        ros_run(scenario_copy(CHASER, folder, domain_id_for('bench_warmup'), duration_s=1.0), folder / 'warmup')
        fifo = fifo_permitted()
        # Lock-step as a HIL bench runs it (SCHED_FIFO where permitted), then with normal scheduling.
        for key, name, source in (('lockstep_chaser_sync_120s', 'chaser', CHASER),
                                  ('lockstep_stack_detumbling_600s', 'stack', STACK)):
            result[key] = lockstep_case(name, source, folder, fifo=fifo)
            print(json.dumps(result[key], indent=2), flush=True)
            if fifo:
                normal = f'{key}_normal_scheduling'
                result[normal] = lockstep_case(name, source, folder, fifo=False, batch=batch_of(result[key]))
                print(json.dumps(result[normal], indent=2), flush=True)
        duration = 30.0 if args.quick else 600.0
        if fifo:
            result['realtime_chaser_sync'] = realtime_case(duration, folder, fifo=True)
            print(json.dumps(result['realtime_chaser_sync'], indent=2), flush=True)
            result['timer_jitter_fifo'] = timer_jitter(10.0 if args.quick else 120.0, fifo=True)
            print(json.dumps(result['timer_jitter_fifo'], indent=2), flush=True)
        key = 'realtime_chaser_sync_normal_scheduling' if fifo else 'realtime_chaser_sync'
        result[key] = realtime_case(duration, folder, fifo=False)
        print(json.dumps(result[key], indent=2), flush=True)
        result['timer_jitter_normal'] = timer_jitter(10.0 if args.quick else 120.0, fifo=False)
        print(json.dumps(result['timer_jitter_normal'], indent=2), flush=True)
    result['load_average_at_end'] = os.getloadavg()
    chaser = result['lockstep_chaser_sync_120s']
    stack = result['lockstep_stack_detumbling_600s']
    realtime = result['realtime_chaser_sync']
    result['targets'] = {
        'chaser_lockstep_ratio >= 10': chaser['ros_real_time_ratio'] >= 10.0,
        'stack_lockstep_ratio >= 5': stack['ros_real_time_ratio'] >= 5.0,
        'realtime_latency_p99_ms < 2': realtime['command_latency_ms'].get('p99_ms', float('inf')) < 2.0,
        'realtime_deadline_misses == 0': realtime['deadline_misses'] == 0,
    }
    if fifo:
        result['targets_normal_scheduling'] = {
            'chaser_lockstep_ratio >= 10':
                result['lockstep_chaser_sync_120s_normal_scheduling']['ros_real_time_ratio'] >= 10.0,
            'stack_lockstep_ratio >= 5':
                result['lockstep_stack_detumbling_600s_normal_scheduling']['ros_real_time_ratio'] >= 5.0,
            'realtime_latency_p99_ms < 2': result['realtime_chaser_sync_normal_scheduling'][
                'command_latency_ms'].get('p99_ms', float('inf')) < 2.0,
            'realtime_deadline_misses == 0':
                result['realtime_chaser_sync_normal_scheduling']['deadline_misses'] == 0,
        }
    result['targets_met'] = result['targets']
    (out_dir / 'ros.json').write_text(json.dumps(result, indent=2) + '\n')
    print(json.dumps(result['targets'], indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
