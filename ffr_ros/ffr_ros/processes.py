"""Start bench processes on a private ROS domain on this host, and stop every one of them."""
from __future__ import annotations

import os
import signal
import subprocess
import zlib
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence
    from types import TracebackType

# Domain ids 1..100: 0 is everyone's default, and ids above 101 collide with the ephemeral
# port range on Linux.
DOMAIN_ID_COUNT = 100


class ProcessStopError(RuntimeError):
    """A process did not stop within its grace period after being asked to."""


def domain_id_for(name: str, pid: int | None = None) -> int:
    """Return a ROS_DOMAIN_ID in 1..100 derived from `name` and a process id.

    The same test run gives each name its own id, so processes left over from one test (or from
    a concurrent run with another pid) are unlikely to share a domain with the next.
    """
    pid = os.getpid() if pid is None else pid
    return 1 + (pid * 7919 + zlib.crc32(name.encode())) % DOMAIN_ID_COUNT


def ros_environment(domain_id: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """Return `base` (default os.environ) set up for the bench's nodes on `domain_id`.

    The same settings as scripts/ros_env.sh: discovery on this host only, float fields checked on
    assignment, Fast DDS.
    """
    if not 0 <= domain_id <= 101:
        raise ValueError(f'domain_id={domain_id}; allowed: 0..101')
    env = dict(os.environ if base is None else base)
    env.update({
        'ROS_DOMAIN_ID': str(domain_id),
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'ROS_PYTHON_CHECK_FIELDS': '1',
        'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp',
        'PYTHONUNBUFFERED': '1',
    })
    return env


class ProcessGroup:
    """Context manager that starts processes and, on exit, stops all still running.

    Each process gets its own session, so a signal sent to it reaches it alone, and its output
    goes to `<log_dir>/<name>.log`; the ROS log files go to `<log_dir>/ros` unless the
    environment names a ROS_LOG_DIR. On exit (also on an exception) running processes get
    SIGTERM, then SIGKILL after `grace_s`.
    """

    def __init__(self, env: Mapping[str, str], log_dir: Path, grace_s: float = 5.0) -> None:
        self.env = dict(env)
        self.log_dir = Path(log_dir)
        self.env.setdefault('ROS_LOG_DIR', str(self.log_dir / 'ros'))
        self.grace_s = grace_s
        self.processes: dict[str, subprocess.Popen[bytes]] = {}

    def start(self, name: str, argv: Sequence[str]) -> subprocess.Popen[bytes]:
        """Start `argv` as process `name`; its stdout and stderr go to the log file."""
        if name in self.processes:
            raise ValueError(f'process name {name!r} is already used in this group')
        self.log_dir.mkdir(parents=True, exist_ok=True)
        with open(self.log_path(name), 'wb') as log:
            process = subprocess.Popen(
                list(argv), env=self.env, stdout=log, stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL, start_new_session=True)
        self.processes[name] = process
        return process

    def log_path(self, name: str) -> Path:
        """Path of the log file of process `name`."""
        return self.log_dir / f'{name}.log'

    def log(self, name: str) -> str:
        """Text the process `name` has written so far."""
        return self.log_path(name).read_text(errors='replace')

    def stop(self, name: str, signum: int = signal.SIGTERM, timeout_s: float | None = None) -> int:
        """Send `signum` to process `name`, wait for it to end and return its exit code.

        Raises:
            ProcessStopError: it is still running after `timeout_s` (default: the grace period).
        """
        process = self.processes[name]
        if process.poll() is None:
            process.send_signal(signum)
        try:
            return process.wait(timeout=self.grace_s if timeout_s is None else timeout_s)
        except subprocess.TimeoutExpired as error:
            raise ProcessStopError(
                f'process {name!r} (pid {process.pid}) still runs {error.timeout} s after '
                f'{signal.Signals(signum).name}') from error

    def __enter__(self) -> ProcessGroup:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        running = [p for p in self.processes.values() if p.poll() is None]
        for process in running:
            process.send_signal(signal.SIGTERM)
        for process in running:
            try:
                process.wait(timeout=self.grace_s)
            except subprocess.TimeoutExpired:
                # Its own session: the group id is its pid, and holds only what it started.
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
