"""Process faults and bad inputs against the ROS graph: every run ends the documented way
(docs/faults.md, whose table is checked against FAULT_CASES here), its bag opens with rosbags and
with the mcap library, and per topic the bag holds what was published up to the fault (minus at
most a fraction of a second where a kill cut the recorder).

One run per fault, shared by its assertions (module-scoped fixtures), with short scenarios.
"""
from __future__ import annotations

import errno
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import REPO, RUN_SCENARIO, RunningScenario, script_environment, write_scenario  # noqa: E402
from side_by_side import SideBySide  # noqa: E402

from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import ProcessGroup, domain_id_for, ros_environment  # noqa: E402

FAULTS_DOC = REPO / 'docs' / 'faults.md'
PLANT_TOPICS = ('/clock', '/plant/state', '/plant/imu', '/plant/energy', '/plant/panels')
# The module's fault runs, three at a time side by side (ros_helpers/side_by_side.py): most of a
# fault run is waiting (start-up, the provoked fault's delay, a timeout), and each run checks its
# own record against what its own nodes published, so a loaded machine changes no verdict.
RUNS = SideBySide(workers=3)

# fault -> (the test that shows it, run_scenario.sh exit code, summary outcome prefix or '' for none).
# docs/faults.md holds the same table (test_faults_doc_matches_the_tests).
FAULT_CASES = {
    'recorder killed (SIGKILL)': ('test_recorder_killed', 5, 'record_lost'),
    'recorder stopped 5 s (SIGSTOP)': ('test_recorder_stopped', 5, 'incomplete_record'),
    'messages missing from the bag': ('test_incomplete_record_is_named_per_topic', 5, 'incomplete_record'),
    'random bytes and a negative stamp on controller/torque (intruder_policy warn)': ('test_garbage_on_the_torque_topic', 0, 'completed'),
    'a second writer on controller/torque, a plant/state spoofer, a second plant': ('test_intruder_stops_the_run_and_is_named', 8, 'intruder'),
    'a bench already running on the domain': ('test_second_run_on_a_busy_domain_is_refused', 2, ''),
    'disk fills during the run': ('test_disk_full_mid_run', 7, 'disk_full'),
    'too little free space at start': ('test_too_little_space_at_start', 7, ''),
    'disk fills with the output folder on it': ('test_disk_full_with_the_output_folder_on_it', 7, ''),
    'run_scenario.sh killed (SIGKILL)': ('test_killed_script_leaves_no_node_and_a_readable_bag', -9, ''),
    'SIGTERM during start-up': ('test_signal_during_startup', 143, ''),
    'plant killed (SIGKILL)': ('test_killed_plant_is_reported_as_stopped_early', 6, 'plant_lost'),
    'guidance killed (SIGKILL), hold_last': ('test_guidance_killed', 6, 'node_lost'),
    'controller killed (SIGKILL), zero_torque': ('test_controller_killed_mid_run', 6, 'node_lost'),
    'controller killed (SIGKILL), stop': ('test_controller_killed_mid_run', 6, 'fault_stop'),
    'SIGINT mid-run': ('test_signal_mid_run_leaves_a_finalised_bag', 130, 'stopped_by_signal'),
    'SIGTERM mid-run': ('test_signal_mid_run_leaves_a_finalised_bag', 143, 'stopped_by_signal'),
    'SIGHUP mid-run (the terminal closed)': ('test_signal_mid_run_leaves_a_finalised_bag', 129, 'stopped_by_signal'),
    'second Ctrl-C during the summary': ('test_second_ctrl_c_during_the_summary', 130, 'stopped_by_signal'),
    'bad parameter file or node parameter': ('test_bad_value_stops_the_run_at_start', 2, ''),
    'peers never come (startup timeout)': ('test_startup_timeout', 4, 'startup_timeout'),
}


def _summary(out: Path) -> dict:
    return json.loads((out / 'summary.json').read_text())


def _published(out: Path) -> dict[str, int]:
    counts: dict[str, int] = {}
    for path in (out / 'logs' / 'published').glob('*.json'):
        for topic, n in json.loads(path.read_text()).items():
            counts[topic] = counts.get(topic, 0) + n
    return counts


def _bag_counts_both_readers(bag: Path) -> dict[str, int]:
    """Per-topic counts read with rosbags' AnyReader and with the mcap library (they must agree),
    and checked against metadata.yaml."""
    from mcap.reader import make_reader

    with open_bag_reader(bag) as reader:
        counts = dict(reader.message_counts)
        for _ in reader.messages(['/plant/state']):
            pass
    [mcap_file] = bag.glob('*.mcap')
    seen: dict[str, int] = {}
    with open(mcap_file, 'rb') as handle:
        for _, channel, _ in make_reader(handle).iter_messages():
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
    assert {t: n for t, n in counts.items() if n} == seen
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert {t['topic_metadata']['name']: t['message_count'] for t in meta['topics_with_message_count']} == counts
    assert meta['ros_distro'] == 'jazzy'
    return counts


def _plant_rate(out: Path) -> float:
    """Plant ticks published per second of wall time, from its count file 1 s apart."""
    path = out / 'logs' / 'published' / 'ffr_plant_node.json'
    first = json.loads(path.read_text())['/plant/state']
    time.sleep(1.0)
    return float(json.loads(path.read_text())['/plant/state'] - first)


def _wait_for_file(path: Path, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.is_file():
        assert time.monotonic() < deadline, f'{path} did not appear'
        time.sleep(0.05)


# -- the recorder killed ----------------------------------------------------------------------------
@RUNS.case
def recorder_killed_case(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('recorder_killed')
    params = write_scenario(tmp / 'long.yaml', domain_id_for('recorder-killed'), plant={'duration_s': 60.0})
    out = tmp / 'run'
    with RunningScenario(params, out, '--no-plots') as run:
        run.wait_for_log('plant', 'tick 0 commanded')
        _wait_for_file(out / 'logs' / 'published' / 'ffr_plant_node.json')
        rate = _plant_rate(out)
        before = json.loads((out / 'logs' / 'published' / 'ffr_plant_node.json').read_text())
        os.kill(run.pid_of('recorder'), signal.SIGKILL)
        code, output = run.wait(timeout=120)
    return out, code, output, rate, before


@pytest.fixture(scope='module')
def recorder_killed(request):
    return RUNS.result(request)


def test_recorder_killed(recorder_killed):
    """SIGKILL of the recorder: the run stops, exit 5 naming the recorder, the bag is recovered and
    holds every plant topic up to half a second (at the loop's pace) before the kill."""
    out, code, output, rate, before = recorder_killed
    assert code == 5, output
    assert 'recorder' in output and 'SIGKILL' in output and 'recovering' in output
    counts = _bag_counts_both_readers(out / 'bag')
    # `before` is at most PUBLISHED_PERIOD_S (0.5 s) old and the recorder loses at most one chunk
    # (CHUNK_AGE_S 0.25 s): so the bag holds at least `before` minus half a second of messages,
    # which is the "published up to the kill minus at most one second", with room to spare.
    for topic in PLANT_TOPICS:
        assert counts[topic] >= before[topic] - 0.5 * rate, (topic, counts[topic], before[topic], rate)
    summary = _summary(out)
    assert summary['outcome'].startswith('record_lost') and summary['stopped_early'] is True
    assert summary['settled'] is False


# -- the recorder stopped for 5 s -------------------------------------------------------------------
@RUNS.case
def recorder_stopped_case(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('recorder_stopped')
    params = write_scenario(tmp / 'long.yaml', domain_id_for('recorder-stopped'), plant={'duration_s': 20.0})
    out = tmp / 'run'
    with RunningScenario(params, out, '--no-plots') as run:
        run.wait_for_log('plant', 'tick 0 commanded')
        recorder = run.pid_of('recorder')
        os.kill(recorder, signal.SIGSTOP)
        time.sleep(5.0)
        os.kill(recorder, signal.SIGCONT)
        code, output = run.wait(timeout=180)
    return out, code, output


@pytest.fixture(scope='module')
def recorder_stopped(request):
    return RUNS.result(request)


def test_recorder_stopped(recorder_stopped):
    """SIGSTOP of the recorder for 5 s (it used to lose 2450 messages silently): the summary's
    per-topic shortfall is exactly what the nodes published and the bag lacks, and the exit code
    follows it: 5 when anything is missing (measured every time: the loop runs on at ~300 ticks/s
    and the writers' keep-last 1000 histories overwrite what the stopped recorder has not taken;
    docs/faults.md), 0 were the queues to hold it all."""
    out, code, output = recorder_stopped
    summary = _summary(out)
    record = summary['record']
    published, counts = _published(out), _bag_counts_both_readers(out / 'bag')
    # every recorded topic, those the bag holds none of included (plant/outcome, written last)
    assert record['published'] == {t: published[t] for t in record['published']}
    missing = {t: n - counts.get(t, 0) for t, n in record['published'].items() if counts.get(t, 0) < n}
    assert record['incomplete_topics'] == missing
    assert set(PLANT_TOPICS) <= set(record['published'])
    # the recorder came back and closed its bag itself (a middleware loss event taken while Fast
    # DDS reported a loss used to deadlock it: see ffr_bag.recorder), so nothing is recovered
    assert record['recorder_state'] == 'closed', output
    if missing:
        assert code == 5, output
        assert 'incomplete' in output
        assert summary['outcome'].startswith('incomplete_record') and summary['stopped_early'] is True
    else:
        assert code == 0, output
        assert summary['outcome'] == 'completed' and record['complete'] is True


def test_incomplete_record_is_named_per_topic():
    """The summary's judgement, without processes: a bag short of what was published is an
    incomplete record naming each topic and how many messages it lacks; a full disk, a lost
    recorder and a lost node each name themselves; an interruption by the user stays one."""
    from ffr_bag.run_support import RunEvents, honest_outcome, record_check

    record = record_check({'/plant/state': 1000, '/plant/imu': 1000}, {'/plant/state': 870, '/plant/imu': 1000}, {})
    assert record['complete'] is False and record['incomplete_topics'] == {'/plant/state': 130}
    assert honest_outcome('completed', RunEvents(), record) == \
        'incomplete_record (missing from the bag: /plant/state 130)'
    whole = record_check({'/plant/state': 10}, {'/plant/state': 10}, {})
    assert honest_outcome('completed', RunEvents(), whole) == 'completed'
    full = RunEvents(recorder={'state': 'disk_full', 'error': 'No space left on device'})
    assert honest_outcome('stopped_by_signal', full, whole).startswith('disk_full')
    assert honest_outcome('stopped_by_signal', RunEvents(recorder_lost='killed by SIGKILL'), whole) == \
        'record_lost (the recorder killed by SIGKILL)'
    guidance = RunEvents(lost_nodes=['guidance killed by SIGKILL'])
    assert honest_outcome('completed', guidance, whole) == 'node_lost (guidance killed by SIGKILL)'
    assert honest_outcome('fault_stop (timeout at tick 9)', guidance, whole) == 'fault_stop (timeout at tick 9)'
    assert honest_outcome('stopped_by_signal', RunEvents(interrupted='SIGINT'), whole) == 'stopped_by_signal'


# -- garbage on controller/torque --------------------------------------------------------------------
GARBAGE = textwrap.dedent('''
    import random, sys, time
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from geometry_msgs.msg import Vector3Stamped
    rclpy.init()
    node = Node('garbage_writer')
    pub = node.create_publisher(Vector3Stamped, 'controller/torque',
                                QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    while pub.get_subscription_count() < 2:
        time.sleep(0.01)
    time.sleep(0.5)
    rng = random.Random(7)
    sent = 0
    for k in range(200):
        if k % 2:
            pub.publish(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 80))))
        else:
            msg = Vector3Stamped()
            msg.header.stamp.sec = -5 - k
            msg.header.frame_id = 'base_link'
            pub.publish(msg)
        sent += 1
        time.sleep(0.005)
    pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
    print('sent', sent, flush=True)
''')


@RUNS.case
def garbage_run_case(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('garbage')
    domain = domain_id_for('garbage-torque')
    # a foreign writer on controller/torque is an intruder: `warn` lets the run go on so that what
    # the recorder and the plant make of its samples is seen (under `stop` the run ends at its match)
    params = write_scenario(tmp / 'g.yaml', domain, plant={'duration_s': 20.0, 'fault_policy': 'hold_last',
                                                           'intruder_policy': 'warn'})
    script = tmp / 'garbage.py'
    script.write_text(GARBAGE)
    out = tmp / 'run'
    with ProcessGroup(ros_environment(domain), tmp / 'garbage_logs') as group:
        writer = group.start('garbage', [sys.executable, str(script)])
        with RunningScenario(params, out, '--no-plots') as run:
            code, output = run.wait(timeout=180)
        writer.wait(timeout=30)
        log = group.log('garbage')
    return out, code, output, log


@pytest.fixture(scope='module')
def garbage_run(request):
    return RUNS.result(request)


def test_garbage_on_the_torque_topic(garbage_run):
    """Random bytes and negative stamps on controller/torque: the recorder keeps every one of them
    as it arrived, next to the controller's torques, and the run ends normally."""
    out, code, output, log = garbage_run
    assert 'sent 200' in log, log
    assert code == 0, output
    counts = _bag_counts_both_readers(out / 'bag')
    published = _published(out)
    assert counts['/controller/torque'] == published['/controller/torque'] + 200
    for topic in PLANT_TOPICS:
        assert counts[topic] == published[topic]
    stats = json.loads((out / 'logs' / 'recorder_stats.json').read_text())
    assert stats['state'] == 'closed'
    assert stats['unreadable_stamps'].get('/controller/torque', 0) >= 100  # the negative stamps
    assert _summary(out)['record']['complete'] is True


# -- disk ------------------------------------------------------------------------------------------------
def _mount_tmpfs(folder: Path, size: str) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(['mount', '-t', 'tmpfs', '-o', f'size={size}', 'tmpfs', str(folder)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f'cannot mount a small tmpfs here: {done.stderr.strip()}')


def _fill(path: Path, size: int) -> None:
    """Write `size` bytes to `path`, or as many as fit: the recorder writes into the same small disk
    meanwhile and may fill it first (then the filler's own write meets ENOSPC: the disk is full,
    which is what the test wants)."""
    try:
        with open(path, 'wb') as filler:
            filler.write(b'\0' * max(0, size))
    except OSError as error:
        if error.errno != errno.ENOSPC:
            raise


def _run_filling_the_disk(params: Path, out: Path, disk: Path, *args: str) -> tuple[int, str]:
    """Run `params` into `out`, fill `disk` to within 64 kB once the loop is closed; (exit code, output)."""
    with RunningScenario(params, out, '--no-plots', *args) as run:
        run.wait_for_log('plant', 'tick 0 commanded')
        _fill(disk / 'filler', shutil.disk_usage(disk).free - 64 * 1024)
        return run.wait(timeout=120)


def _unmount(folder: Path) -> None:
    subprocess.run(['umount', '-l', str(folder)], capture_output=True)


@RUNS.case
def disk_full_run_case(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('disk_full')
    disk = tmp / 'disk'
    _mount_tmpfs(disk, '20m')
    try:
        params = write_scenario(tmp / 'long.yaml', domain_id_for('disk-full'), plant={'duration_s': 60.0})
        out = tmp / 'run'
        code, output = _run_filling_the_disk(params, out, disk, '--bag', str(disk / 'bag'))
        bag_copy = tmp / 'bag'
        shutil.copytree(disk / 'bag', bag_copy)
        plant_log = (out / 'logs' / 'plant.log').read_text()
    finally:
        _unmount(disk)
    return out, code, output, bag_copy, plant_log


@pytest.fixture(scope='module')
def disk_full_run(request):
    return RUNS.result(request)


def test_disk_full_mid_run(disk_full_run):
    """The disk fills mid-run: exit 7 with a message saying so, a readable bag up to that point."""
    out, code, output, bag, plant_log = disk_full_run
    assert code == 7, output
    assert 'disk' in output.lower()
    assert 'Traceback' not in plant_log
    counts = _bag_counts_both_readers(bag)
    assert counts['/plant/state'] > 0
    summary = _summary(out)
    assert summary['outcome'].startswith('disk_full') and summary['stopped_early'] is True


@RUNS.case
def output_disk_full_run_case(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('output_disk_full')
    disk = tmp / 'disk'
    _mount_tmpfs(disk, '20m')
    try:
        params = write_scenario(tmp / 'long.yaml', domain_id_for('output-disk-full'), plant={'duration_s': 60.0})
        out = disk / 'run'  # the output folder (logs, reports, summary) and the bag on the full disk
        code, output = _run_filling_the_disk(params, out, disk)
        (disk / 'filler').unlink()  # room again, to copy what the run left
        left = tmp / 'left'
        shutil.copytree(out, left)
    finally:
        _unmount(disk)
    return left, code, output


@pytest.fixture(scope='module')
def output_disk_full_run(request):
    return RUNS.result(request)


def test_disk_full_with_the_output_folder_on_it(output_disk_full_run):
    """The output folder is on the disk that fills too: no traceback from any process, exit 7 naming
    the disk, the bag up to that point opens with both readers, and the summary (in the room the
    recorder's reserve gave back) says disk_full."""
    left, code, output = output_disk_full_run
    assert code == 7, output
    assert 'disk' in output.lower()
    plant_log = (left / 'logs' / 'plant.log').read_text()
    assert 'Traceback' not in plant_log and 'Traceback' not in output, plant_log[-2000:]
    counts = _bag_counts_both_readers(left / 'bag')
    assert counts['/plant/state'] > 0
    # the recorder's reserve, given back at the fill, leaves room for the summary
    assert _summary(left)['outcome'].startswith('disk_full')


def test_too_little_space_at_start(tmp_path):
    """A bag that cannot fit: refused before any node starts, exit 7, sizes named."""
    disk = tmp_path / 'disk'
    _mount_tmpfs(disk, '2m')
    try:
        params = write_scenario(tmp_path / 'long.yaml', domain_id_for('no-space'), plant={'duration_s': 600.0})
        done = subprocess.run([str(RUN_SCENARIO), str(params), '--out', str(tmp_path / 'run'), '--bag', str(disk / 'bag')],
                              env=script_environment(), capture_output=True, text=True, timeout=60)
    finally:
        _unmount(disk)
    assert done.returncode == 7, done.stdout + done.stderr
    assert 'not enough disk space' in done.stderr and 'MB free' in done.stderr
    assert not (tmp_path / 'run' / 'logs' / 'plant.log').exists()


# -- signals ---------------------------------------------------------------------------------------------
def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
        return Path(f'/proc/{pid}/stat').read_text().split(')')[-1].split()[0] != 'Z'
    except (ProcessLookupError, OSError):
        return False


@pytest.mark.parametrize('delay_s', [0.3, 4.0])
def test_signal_during_startup(tmp_path, delay_s):
    """SIGTERM at any moment of start-up (before the nodes exist, while they import) ends the run
    at once with exit 143, and no node is left running; it used to run its full length."""
    params = write_scenario(tmp_path / 'long.yaml', domain_id_for(f'startup-{delay_s}'), plant={'duration_s': 60.0})
    out = tmp_path / 'run'
    with RunningScenario(params, out, '--no-plots') as run:
        time.sleep(delay_s)
        run.process.send_signal(signal.SIGTERM)
        start = time.monotonic()
        code, output = run.wait(timeout=60)
        took = time.monotonic() - start
        pids = [int(line.split('=')[1]) for line in (out / 'logs' / 'pids').read_text().split()] \
            if (out / 'logs' / 'pids').is_file() else []
    assert code == 143, output
    assert not any(_alive(pid) for pid in pids)
    assert took < 30.0, f'{took:.1f} s to stop'  # a 60 s run going its full length takes far longer
    report = out / 'plant_report.json'
    if report.is_file():
        assert json.loads(report.read_text())['outcome'] != 'completed'


def test_second_ctrl_c_during_the_summary(tmp_path):
    """SIGINT mid-run, then SIGINT twice more while the summary is being made: a complete summary."""
    params = write_scenario(tmp_path / 'long.yaml', domain_id_for('second-ctrl-c'), plant={'duration_s': 60.0})
    out = tmp_path / 'run'
    with RunningScenario(params, out) as run:
        run.wait_for_log('plant', 'tick 0 commanded')
        time.sleep(0.5)
        run.process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            stats = out / 'logs' / 'recorder_stats.json'
            if stats.is_file() and json.loads(stats.read_text() or '{}').get('state') == 'closed':
                break
            time.sleep(0.02)
        for _ in range(2):
            run.process.send_signal(signal.SIGINT)
            time.sleep(0.3)
        code, output = run.wait(timeout=120)
    assert code == 130, output
    assert 'during the summary' in output
    summary = _summary(out)
    assert summary['interrupted'] == 'SIGINT' and summary['stopped_early'] is True
    assert 'rates.png' in summary['files']
    assert not list(out.glob('.*.tmp'))


# -- the guidance killed -------------------------------------------------------------------------------
@RUNS.case
def guidance_killed_case(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('guidance_killed')
    params = write_scenario(tmp / 'g.yaml', domain_id_for('guidance-killed'), plant={
        'duration_s': 8.0, 'fault_policy': 'hold_last', 'lockstep_timeout_s': 0.5})
    out = tmp / 'run'
    with RunningScenario(params, out, '--no-plots') as run:
        run.wait_for_log('plant', 'tick 0 commanded')
        time.sleep(0.3)
        os.kill(run.pid_of('guidance'), signal.SIGKILL)
        code, output = run.wait(timeout=120)
    return out, code, output


@pytest.fixture(scope='module')
def guidance_killed(request):
    return RUNS.result(request)


def test_guidance_killed(guidance_killed):
    """SIGKILL of the guidance (hold_last): a summary that says the guidance was lost, exit 6."""
    out, code, output = guidance_killed
    assert code == 6, output
    assert 'guidance' in output and 'SIGKILL' in output
    summary = _summary(out)
    assert summary['outcome'].startswith('node_lost (guidance killed by SIGKILL')
    assert summary['stopped_early'] is True and summary['settled'] is False
    assert summary['bag_record']['ticks_without_reference'] > 0
    counts = _bag_counts_both_readers(out / 'bag')
    published = _published(out)
    for topic in PLANT_TOPICS:
        assert counts[topic] == published[topic]


@RUNS.case
def startup_timeout_case(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('startup_timeout')
    params = write_scenario(tmp / 's.yaml', domain_id_for('startup-timeout'), plant={'duration_s': 5.0})
    done = subprocess.run([str(RUN_SCENARIO), str(params), '--out', str(tmp / 'run'), '--no-controller',
                           '--startup-timeout', '2', '--no-plots'],
                          env=script_environment(), capture_output=True, text=True, timeout=90)
    return tmp / 'run', done


@pytest.fixture(scope='module')
def startup_timeout(request):
    return RUNS.result(request)


def test_startup_timeout(startup_timeout):
    """Peers that never come (a flight computer that is not there): exit 4, startup_timeout."""
    out, done = startup_timeout
    assert done.returncode == 4, done.stdout + done.stderr
    report = json.loads((out / 'plant_report.json').read_text())
    assert report['outcome'] == 'startup_timeout'


# -- the table of faults -------------------------------------------------------------------------------
def _doc_table() -> dict[str, tuple[str, int, str]]:
    rows = {}
    for line in FAULTS_DOC.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if len(cells) >= 5 and cells[-1].startswith('`test_'):
            fault, code, outcome, test = cells[0], cells[1], cells[2], cells[-1].strip('`')
            rows[fault] = (test, int(code.split()[0]), '' if outcome == '-' else outcome.strip('`'))
    return rows


def test_faults_doc_matches_the_tests():
    """docs/faults.md lists exactly FAULT_CASES (fault, exit code, outcome, test), and every test
    it names exists in the test suite."""
    assert _doc_table() == FAULT_CASES
    sources = ''.join(p.read_text() for p in Path(__file__).parent.glob('test_*.py'))
    for test, _, _ in FAULT_CASES.values():
        assert re.search(rf'^def {test}\(', sources, re.M), test


def test_exit_code_table_matches_the_script():
    """The exit codes in the header of run_scenario.sh are the table of docs/faults.md."""
    script = RUN_SCENARIO.read_text()
    header = dict(re.findall(r'^#\s+(\d+(?:/\d+)*)\s+(.+)$', script.split('set -u')[0], re.M))
    doc = FAULTS_DOC.read_text()
    codes = dict(re.findall(r'^\| (\d+(?:/\d+)*) \| (.+?) \|$', doc.split('## Exit codes')[1], re.M))
    assert set(header) == set(codes)
    assert {'0', '2', '3', '4', '5', '6', '7', '8', '129/130/143'} == set(codes)


# -- a flood on controller/torque, recorder side ------------------------------------------------------
FLOOD = textwrap.dedent('''
    import sys, time
    import rclpy
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from geometry_msgs.msg import Vector3Stamped
    from ffr_msgs.msg import PlantState
    from sensor_msgs.msg import Imu
    role, seconds = sys.argv[1], float(sys.argv[2])
    rclpy.init()
    node = Node('flood_' + role)
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    if role == 'flood':
        pubs = [node.create_publisher(Vector3Stamped, 'controller/torque', qos)]
        per_slice, data = 100, [bytes(serialize_message(Vector3Stamped()))]
    else:
        pubs = [node.create_publisher(PlantState, 'plant/state', qos), node.create_publisher(Imu, 'plant/imu', qos)]
        per_slice = 5
        data = [bytes(serialize_message(PlantState())),
                bytes(serialize_message(Imu()))]
    while min(p.get_subscription_count() for p in pubs) < 1:
        time.sleep(0.01)
    time.sleep(0.5)
    sent = 0
    start = time.monotonic()
    k = 0
    while time.monotonic() - start < seconds:
        k += 1
        for _ in range(per_slice):  # 10 000 per second for the flood, 500 per topic for the loop
            for pub, raw in zip(pubs, data):
                pub.publish(raw)
            sent += 1
        delay = start + k * 0.01 - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    elapsed = time.monotonic() - start
    for pub in pubs:
        pub.wait_for_all_acked(Duration(seconds=10))
    print(f'sent {sent} per topic in {elapsed:.2f} s', flush=True)
''')


def test_flood_on_the_torque_topic_costs_the_recorder_no_loop_message(tmp_path):
    """10 000 messages per second on controller/torque while the loop's topics stream at 500 Hz:
    the bag holds every loop message. Of the flood itself the reliable keep-last writer may
    overwrite samples the recorder had not yet taken (measured: 39 493 of 40 000 recorded); the
    middleware does not report those as lost, which is why a run compares the bag with what its
    nodes published (summary.json record)."""
    domain = domain_id_for('recorder-flood')
    script = tmp_path / 'flood.py'
    script.write_text(FLOOD)
    bin_dir = Path(sys.executable).parent
    with ProcessGroup(ros_environment(domain), tmp_path / 'logs') as group:
        group.start('recorder', [str(bin_dir / 'ffr_recorder'), '--ros-args', '-p', f'bag_path:={tmp_path / "bag"}',
                                 '-p', 'topics:=[plant/state, plant/imu, controller/torque]',
                                 '-p', 'topic_types:=[ffr_msgs/msg/PlantState, sensor_msgs/msg/Imu, '
                                       'geometry_msgs/msg/Vector3Stamped]',
                                 '-p', f'stats_file:={tmp_path / "stats.json"}'])
        flood = group.start('flood', [sys.executable, str(script), 'flood', '4'])
        loop = group.start('loop', [sys.executable, str(script), 'loop', '4'])
        assert loop.wait(timeout=120) == 0, group.log('loop')
        assert flood.wait(timeout=120) == 0, group.log('flood')
        assert group.stop('recorder', signal.SIGINT, timeout_s=30) == 0, group.log('recorder')
        flood_log, loop_log = group.log('flood'), group.log('loop')
    flood_sent = int(re.search(r'sent (\d+) per topic in ([\d.]+) s', flood_log).group(1))
    flood_s = float(re.search(r'sent (\d+) per topic in ([\d.]+) s', flood_log).group(2))
    loop_sent = int(re.search(r'sent (\d+) per topic', loop_log).group(1))
    counts = _bag_counts_both_readers(tmp_path / 'bag') if (tmp_path / 'bag' / 'metadata.yaml').is_file() else {}
    assert counts['/plant/state'] == loop_sent and counts['/plant/imu'] == loop_sent, (counts, loop_sent)
    assert 0 < counts['/controller/torque'] <= flood_sent
    assert json.loads((tmp_path / 'stats.json').read_text())['state'] == 'closed'
    assert flood_sent / flood_s > 5000, f'the flood reached only {flood_sent / flood_s:.0f} messages/s'
