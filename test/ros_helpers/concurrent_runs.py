"""Bench runs of several test modules started together, so that their waits overlap.

A run of the graph spends much of its wall time waiting (start-up handshake, a flight computer
started 5 s later, the nodes' acknowledgement waits), so a few runs on separate domains side by
side take little longer than the longest of them; nine at once on the two cores took longer than
two groups one after the other (measured), so cases are grouped. Each test module registers its
cases at import under a group; pytest imports every module before the first test runs, so the
first module fixture that asks for its results starts the cases of every module of its group,
and each module then waits for its own. A case is ``function(name, root, results)``: it runs
one scenario into ``root`` and stores what its tests read in ``results[name]``, never raising.
"""
from __future__ import annotations

import threading
from pathlib import Path
from typing import Callable

_CASES: dict[str, tuple[tuple[str, ...], Callable[[str, Path, dict], None]]] = {}
_GROUPS: dict[str, str] = {}
_THREADS: dict[str, list[threading.Thread]] = {}
_RESULTS: dict[str, dict] = {}
_LOCK = threading.Lock()


def register(module: str, names: tuple[str, ...], case: Callable[[str, Path, dict], None], group: str) -> None:
    """Register the cases `names` of a test module (run by `case`), started with those of `group`."""
    _CASES[module] = (tuple(names), case)
    _GROUPS[module] = group


def results(module: str, root: Path) -> dict:
    """Start the cases of `module`'s group not yet started (into `root`), wait for `module`'s."""
    with _LOCK:
        for key, (names, case) in _CASES.items():
            if key in _THREADS or _GROUPS[key] != _GROUPS[module]:
                continue
            _RESULTS[key] = {}
            folder = root / key
            folder.mkdir(parents=True, exist_ok=True)
            _THREADS[key] = [threading.Thread(target=case, args=(name, folder, _RESULTS[key]), daemon=True)
                             for name in names]
            for thread in _THREADS[key]:
                thread.start()
    for thread in _THREADS[module]:
        thread.join()
    return _RESULTS[module]


_DOMAINS: dict[tuple[str, str], int] = {}


def domain_for(module: str, name: str) -> int:
    """A ROS domain id for case `name` of `module`, distinct from every other registered case's.

    ``domain_id_for`` hashes a name into 1..100, so nine runs side by side would share a domain
    about one time in three; here each next id is taken on a collision (the same assignment for
    the same registrations).
    """
    from ffr_ros.processes import DOMAIN_ID_COUNT, domain_id_for

    with _LOCK:
        if not _DOMAINS:
            used: set[int] = set()
            for key, (names, _) in _CASES.items():
                for case in names:
                    domain = domain_id_for(f'{key}_{case}')
                    while domain in used:
                        domain = domain % DOMAIN_ID_COUNT + 1
                    used.add(domain)
                    _DOMAINS[(key, case)] = domain
        if (module, name) not in _DOMAINS:  # a case run on its own, after its group: still a domain of its own
            used = set(_DOMAINS.values())
            domain = domain_id_for(f'{module}_{name}')
            while domain in used:
                domain = domain % DOMAIN_ID_COUNT + 1
            _DOMAINS[(module, name)] = domain
        return _DOMAINS[(module, name)]
