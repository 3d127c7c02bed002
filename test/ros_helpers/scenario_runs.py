"""Helpers for tests that run scenarios through scripts/run_scenario.sh as real processes."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[2]
RUN_SCENARIO = REPO / 'scripts' / 'run_scenario.sh'
REPLAY = REPO / 'scripts' / 'replay.sh'
DEFAULT_SCENARIO = REPO / 'params' / 'chaser_sync_indi.yaml'


def node_class(package: str, name: str, module: str | None = None) -> type:
    """The node class `name` of `package` (module `module`, default the package's name). Run from
    the repository root, the package's source folder shadows the installed package: its node
    module is then one level deeper."""
    import importlib

    module = module or package
    try:
        found = importlib.import_module(f'{package}.{package}.{module}')
    except ImportError:
        found = importlib.import_module(f'{package}.{module}')
    return getattr(found, name)


def write_scenario(path: Path, domain_id: int, plant: dict[str, Any] | None = None,
                   guidance: dict[str, Any] | None = None, controller: dict[str, Any] | None = None,
                   base: Path = DEFAULT_SCENARIO) -> Path:
    """A copy of the default scenario on `domain_id`, with the given keys of each section replaced."""
    content = yaml.safe_load(base.read_text())
    for node, overrides in (('ffr_plant_node', plant), ('guidance_node', guidance), ('controller_node', controller)):
        content.setdefault(node, {}).setdefault('ros__parameters', {}).update(overrides or {})
    content['ffr_plant_node']['ros__parameters']['domain_id'] = int(domain_id)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(content, sort_keys=False))
    return path


def script_environment() -> dict[str, str]:
    """The test's environment for the scripts (they set the ROS variables themselves)."""
    env = dict(os.environ)
    env['PYTHONUNBUFFERED'] = '1'
    return env


def kill_leftovers(out: Path) -> None:
    """SIGKILL every process named in OUT/logs/pids that still runs (the script's own cleanup
    stops them; this is for a test that failed with the script killed)."""
    pids = out / 'logs' / 'pids'
    if not pids.is_file():
        return
    for line in pids.read_text().split():
        pid = int(line.split('=')[1])
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def run_scenario(params: Path, out: Path, *args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    """Run scripts/run_scenario.sh to the end; always leaves no process behind."""
    try:
        return subprocess.run([str(RUN_SCENARIO), str(params), '--out', str(out), *args],
                              env=script_environment(), capture_output=True, text=True, timeout=timeout)
    finally:
        kill_leftovers(out)


def _terminal_signals() -> None:
    """In the child, before exec: SIGINT and SIGHUP back to their defaults (see RunningScenario)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)


class RunningScenario:
    """run_scenario.sh started in its own session; stopped (then killed) on exit."""

    def __init__(self, params: Path, out: Path, *args: str) -> None:
        self.out = out
        # SIGINT and SIGHUP as on a terminal even when pytest itself runs as a background job or
        # under nohup (a shell starts background jobs with SIGINT ignored, nohup ignores SIGHUP,
        # and bash cannot trap a signal that was ignored when it started)
        self.process = subprocess.Popen(
            [str(RUN_SCENARIO), str(params), '--out', str(out), *args], env=script_environment(),
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
            preexec_fn=_terminal_signals)

    def pid_of(self, name: str, timeout: float = 30.0) -> int:
        """Process id of node `name` (plant, guidance, controller, recorder)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            pids = self.out / 'logs' / 'pids'
            if pids.is_file():
                for line in pids.read_text().split():
                    key, value = line.split('=')
                    if key == name:
                        return int(value)
            time.sleep(0.05)
        raise TimeoutError(f'{name} not started within {timeout} s')

    def wait_for_log(self, name: str, text: str, timeout: float = 60.0) -> None:
        """Wait until the log of node `name` contains `text`."""
        path = self.out / 'logs' / f'{name}.log'
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if path.is_file() and text in path.read_text(errors='replace'):
                return
            if self.process.poll() is not None:
                raise RuntimeError(f'run_scenario.sh ended ({self.process.returncode}) before {name} logged {text!r}')
            time.sleep(0.05)
        raise TimeoutError(f'{name} did not log {text!r} within {timeout} s')

    def wait(self, timeout: float = 120.0) -> tuple[int, str]:
        out, _ = self.process.communicate(timeout=timeout)
        return self.process.returncode, out

    def __enter__(self) -> RunningScenario:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait()
        kill_leftovers(self.out)


TRAJECTORY_FIELDS = ('omega', 'theta', 'q', 'omega_ref', 'theta_ref', 'q_ref', 'attitude_error', 'torque_cmd',
                     'torque_applied')


def assert_same_series(ros: Any, batch: Any, ticks: int, atol: float = 1e-9) -> None:
    """A ROS run's TimeSeries equals the batch runner's: every tick, every series, to `atol`."""
    assert ros.t.shape == batch.t.shape == (ticks,)
    np.testing.assert_allclose(ros.t, batch.t, rtol=0, atol=atol)
    for name in TRAJECTORY_FIELDS:
        np.testing.assert_allclose(getattr(ros, name), getattr(batch, name), rtol=0, atol=atol, err_msg=name)
    assert list(ros.mode) == list(batch.mode)
    assert list(ros.phase) == list(batch.phase)
    np.testing.assert_array_equal(ros.saturated, batch.saturated)
    assert set(ros.energies) == set(batch.energies)
    for name in batch.energies:
        np.testing.assert_allclose(ros.energies[name], batch.energies[name], rtol=0, atol=atol, err_msg=name)
    assert set(ros.tip_deflections) == set(batch.tip_deflections)
    for name in batch.tip_deflections:
        np.testing.assert_allclose(ros.tip_deflections[name], batch.tip_deflections[name], rtol=0, atol=atol,
                                   err_msg=name)


def plain(value: Any) -> Any:
    """A decoded rosbags message as nested tuples of plain values; NaN as the string 'nan' so that
    two NaN fields compare equal."""
    if hasattr(value, '__dataclass_fields__'):
        return tuple((name, plain(getattr(value, name))) for name in value.__dataclass_fields__)
    if isinstance(value, np.ndarray):
        return tuple(plain(v) for v in value.tolist())
    if isinstance(value, (list, tuple)):
        return tuple(plain(v) for v in value)
    if isinstance(value, float) and math.isnan(value):
        return 'nan'
    return value
