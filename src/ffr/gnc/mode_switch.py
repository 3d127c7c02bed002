"""Rate control first, then a full-state law: the paper's "rate + full state" strategy.

The paper's switch is one-way: once the rate error is small the full-state law runs to the end.
That is the default. The return path (back to rate control when the rate error grows past a
larger threshold) is an option; it cycles when the full-state law itself demands rates above the
return threshold (a large attitude error after braking, docs/control.md).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ffr.gnc.guidance import Reference
from ffr.gnc.laws.pd import ControlLawError, check_attitude_error, rate_error
from ffr.plant.interface import HubState

RATE_ERROR_METRICS = ("max_abs", "norm")
#: The switch's two behaviours: the paper's one-way switch, or with the return to rate control.
SWITCH_MODES = ("one_way", "with_return")


class _Law(Protocol):
    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray: ...

    def reset(self) -> None: ...

    def record_applied(self, torque_applied_B: np.ndarray) -> None: ...


def rate_error_size(rate_error: np.ndarray, metric: str) -> float:
    """Size of the rate error (rad/s): per-axis maximum |.| (``max_abs``) or Euclidean ``norm``."""
    if metric == "max_abs":
        return float(np.max(np.abs(rate_error)))
    if metric == "norm":
        return float(np.linalg.norm(rate_error))
    raise ControlLawError(f"metric must be one of {RATE_ERROR_METRICS}; got {metric!r}")


class ModeSwitchController:
    """Rate law until the rate error is small, then the full-state law; one-way unless told otherwise.

    The mode goes from ``rate`` to ``full_state`` when the rate error size (``metric``) drops
    below ``switch_threshold``. With ``one_way`` (the paper's switch, the default) it stays there.
    Otherwise it goes back only when the error exceeds ``return_threshold`` (larger, so the
    transient right after a switch does not chatter between the laws). The default metric is the
    per-axis maximum because the success criterion is per axis. The rate error is the one of the
    full-state law's error form (``attitude_error``; ``ffr.gnc.laws.pd.rate_error``). With
    ``full_state_from_start`` the full-state law runs from the first tick and never hands back
    (the paper's "full state control" strategy).

    Both laws are told every applied torque, so an incremental law (INDI) starts from the torque
    that the rate law applied last.

    Args:
        rate_law, full_state_law: the two control laws.
        switch_threshold: rad/s, > 0.
        return_threshold: rad/s, above ``switch_threshold``; needed only without ``one_way``.
        metric: ``max_abs`` or ``norm``.
        full_state_from_start: skip the rate phase.
        one_way: never return to rate control (default True).
        attitude_error: ``pseudo_angles`` or ``quaternion``: how the rate error is taken.
    """

    def __init__(
        self,
        rate_law: _Law,
        full_state_law: _Law,
        switch_threshold: float,
        return_threshold: float | None = None,
        metric: str = "max_abs",
        full_state_from_start: bool = False,
        one_way: bool = True,
        attitude_error: str = "pseudo_angles",
    ) -> None:
        if not (np.isfinite(switch_threshold) and switch_threshold > 0.0):
            raise ControlLawError(f"switch_threshold must be a positive rate in rad/s; got {switch_threshold!r}")
        if not one_way and not (return_threshold is not None and np.isfinite(return_threshold)
                                and return_threshold > switch_threshold):
            raise ControlLawError(
                f"return_threshold must be a finite rate above switch_threshold={switch_threshold!r} rad/s "
                f"when the switch may return; got {return_threshold!r}"
            )
        if metric not in RATE_ERROR_METRICS:
            raise ControlLawError(f"metric must be one of {RATE_ERROR_METRICS}; got {metric!r}")
        self.rate_law = rate_law
        self.full_state_law = full_state_law
        self.switch_threshold = float(switch_threshold)
        self.return_threshold = float("inf") if one_way else float(return_threshold)
        self.metric = metric
        self.full_state_from_start = bool(full_state_from_start)
        self.one_way = bool(one_way)
        self.attitude_error = check_attitude_error(attitude_error)
        self.reset()

    def reset(self) -> None:
        """Back to the initial mode; both laws reset; the switch log cleared."""
        self.mode = "full_state" if self.full_state_from_start else "rate"
        self.switch_log: list[tuple[float, str]] = []
        self.rate_law.reset()
        self.full_state_law.reset()

    def record_applied(self, torque_applied_B: np.ndarray) -> None:
        """Pass the applied torque to both laws."""
        self.rate_law.record_applied(torque_applied_B)
        self.full_state_law.record_applied(torque_applied_B)

    def update_mode(self, state: HubState, ref: Reference, t: float) -> str:
        """Apply the switching rule to this tick's rate error and return the mode."""
        if self.full_state_from_start or (self.one_way and self.mode == "full_state"):
            return self.mode
        size = rate_error_size(rate_error(state, ref, self.attitude_error), self.metric)
        if self.mode == "rate" and size < self.switch_threshold:
            self.mode = "full_state"
            self.switch_log.append((float(t), self.mode))
        elif self.mode == "full_state" and size > self.return_threshold:
            self.mode = "rate"
            self.switch_log.append((float(t), self.mode))
        return self.mode

    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray:
        """Commanded body torque (N m) of the law selected for this tick."""
        mode = self.update_mode(state, ref, t)
        law = self.full_state_law if mode == "full_state" else self.rate_law
        return law.compute(state, ref, t)
