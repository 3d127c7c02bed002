"""A test module's bench runs started together in threads, so that their waits overlap.

A run of the graph spends much of its wall time waiting (node start-up, the handshake, a
lock-step timeout, a fault the test provokes after a delay), and a fault test provokes its fault
from the test process while the run goes on. Registered with ``@runs.case``, each such run is a
function of pytest's ``tmp_path_factory`` returning what its tests read, behind a module fixture
of its name; the first fixture that asks for a result starts every case a selected test uses, at
most ``workers`` at a time, and waits for its own. An exception (``pytest.skip`` included) is raised again in the fixture that
asks for that case's result, so a failed run fails its own tests only.

Unlike ``concurrent_runs`` (cases of several modules, grouped across files), this keeps a
module's runs within the module; each case still picks its own ROS domain.
"""
from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, Callable


class SideBySide:
    """The runs of one test module, started together at the first request for any of them."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        # (fixture name, its parameter or None) -> the case
        self._cases: dict[tuple[str, Any], Callable[[Any], Any]] = {}
        self._futures: dict[tuple[str, Any], Future] | None = None

    def case(self, function: Callable[[Any], Any]) -> Callable[[Any], Any]:
        """Register `function(tmp_path_factory)` as the case of the module fixture named like the
        function without its ``_case`` suffix (``recorder_killed_case`` -> ``recorder_killed``)."""
        self._cases[(_fixture_name(function), None)] = function
        return function

    def cases(self, params: tuple[Any, ...]) -> Callable[[Callable[[Any, Any], Any]], Callable[[Any, Any], Any]]:
        """Register `function(tmp_path_factory, param)` for each of `params`: the cases of an
        indirectly parametrized fixture (``@pytest.mark.parametrize(name, params, indirect=True)``)."""
        def register(function: Callable[[Any, Any], Any]) -> Callable[[Any, Any], Any]:
            for param in params:
                self._cases[(_fixture_name(function), param)] = lambda factory, p=param: function(factory, p)
            return function
        return register

    def result(self, request: Any) -> Any:
        """The result of the case of the fixture asking (`request`: its pytest request).

        The first request starts the cases that a selected test uses (``-k`` picking one test
        starts its run only), then waits for its own.
        """
        own = (request.fixturename, getattr(request, 'param', None))
        if self._futures is None:
            used = {own}
            fixtures = {name for name, _ in self._cases}
            for item in request.session.items:
                params = getattr(getattr(item, 'callspec', None), 'params', {})
                used |= {(name, params.get(name)) for name in getattr(item, 'fixturenames', ()) if name in fixtures}
            factory = request.getfixturevalue('tmp_path_factory')
            factory.getbasetemp()  # made here, once: made by two threads at once, one removes the other's
            pool = ThreadPoolExecutor(max_workers=self.workers, thread_name_prefix='side-by-side')
            self._futures = {key: pool.submit(case, factory) for key, case in self._cases.items() if key in used}
            pool.shutdown(wait=False)
        return self._futures[own].result()


def _fixture_name(function: Callable[..., Any]) -> str:
    assert function.__name__.endswith('_case'), f'{function.__name__}: a case is named <fixture>_case'
    return function.__name__.removesuffix('_case')
