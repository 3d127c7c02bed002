"""The 600 s lock-step stack run of test_long_run_memory, started in the background at the start of
the session (test/conftest.py, only when that test is selected) so that its two minutes of mostly
waiting wall time overlap the suite's other tests instead of adding to them.

`start(root)` runs the scenario in a thread, sampling the plant's resident set every 0.5 s while
its loop runs; `result()` waits for it and returns what the test asserts on (never raising: an
error is returned under 'error').
"""
from __future__ import annotations

import json
import signal
import tempfile
import threading
import time
import traceback
from pathlib import Path

from scenario_runs import REPO, RunningScenario, write_scenario

from ffr_ros.processes import domain_id_for

STACK = REPO / 'params' / 'stack_detumbling_rate_p_rigid_hub.yaml'
_THREAD: threading.Thread | None = None
_RUNNING: list = []  # the RunningScenario while it runs (stop() ends it)
_RESULT: dict = {}


def _rss_bytes(pid: int) -> int | None:
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _run(root: Path) -> None:
    try:
        root.mkdir(parents=True, exist_ok=True)
        params = write_scenario(root / 'stack.yaml', domain_id_for('long-stack'), base=STACK)
        out = root / 'run'
        samples: list[tuple[float, int]] = []
        with RunningScenario(params, out, '--no-plots') as run:
            _RUNNING.append(run)
            # building the stack plant took 40 s beside the suite, 121 s in a fresh clone (numba's cache empty)
            run.wait_for_log('plant', 'tick 0 commanded', timeout=600)
            plant = run.pid_of('plant')
            start = time.monotonic()
            while run.process.poll() is None:
                rss = _rss_bytes(plant)
                if rss is None:
                    break
                if not (out / 'plant_report.json').exists():  # still in the loop
                    samples.append((time.monotonic() - start, rss))
                time.sleep(0.5)
            code, output = run.wait(timeout=900)
        summary = json.loads((out / 'summary.json').read_text()) if (out / 'summary.json').is_file() else {}
        _RESULT.update(code=code, output=output, summary=summary, samples=samples)
    except Exception:  # noqa: BLE001 - handed to the test, which fails with it
        _RESULT['error'] = traceback.format_exc()


def start(root: Path) -> None:
    """Start the run in the background (once)."""
    global _THREAD
    if _THREAD is None:
        _THREAD = threading.Thread(target=_run, args=(root,), name='long-stack-run', daemon=True)
        _THREAD.start()


def result(root: Path | None) -> dict:
    """Wait for the run (starting it now, in `root` or a new temporary folder, if the session did
    not) and return its result."""
    if _THREAD is None:
        start(root or Path(tempfile.mkdtemp(prefix='ffr-long-stack-')))
    assert _THREAD is not None
    _THREAD.join()
    return _RESULT


def stop() -> None:
    """End the run if it still goes (the session ended before its test waited for it)."""
    if _THREAD is not None and _THREAD.is_alive():
        for run in _RUNNING:
            if run.process.poll() is None:
                run.process.send_signal(signal.SIGINT)  # the script stops its nodes and closes the bag
        _THREAD.join(timeout=60)
