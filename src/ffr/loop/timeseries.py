"""The record of one closed-loop run (``TimeSeries``) and the one place it is assembled.

``TimeSeriesBuilder`` takes one row per control tick and stacks the rows into a ``TimeSeries``;
the derived fields (the attitude error of q against q_ref) are computed in ``build``. Every
recorder of a run uses it: the sampled loop (``ffr.loop.closed_loop.run_closed_loop``), the
batch runner's record of a run that stopped early (``ffr.loop.batch``) and the ROS summary
that reads a run back from its bag (``ffr_plant_node.run_support.series_from_bag``), so a
batch run and a ROS run of the same ticks give the same series.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ffr.geometry.attitude import attitude_error_vector
from ffr.gnc.guidance import Reference
from ffr.plant.interface import HubState


@dataclass
class TimeSeries:
    """One closed-loop run, sampled at every control tick (true plant states, SI units)."""

    t: np.ndarray                 # (N,) s
    omega: np.ndarray             # (N, 3) rad/s, true body rates
    theta: np.ndarray             # (N, 3) rad, true pseudo Euler angles
    q: np.ndarray                 # (N, 4) scalar-last, true attitude
    omega_ref: np.ndarray         # (N, 3) rad/s
    theta_ref: np.ndarray         # (N, 3) rad (NaN where there is no angle reference)
    q_ref: np.ndarray             # (N, 4)
    attitude_error: np.ndarray    # (N, 3) rad, small-angle error of q against q_ref
    torque_cmd: np.ndarray        # (N, 3) N m, before saturation
    torque_applied: np.ndarray    # (N, 3) N m, held over the following control period
    saturated: np.ndarray         # (N, 3) bool
    mode: np.ndarray              # (N,) str, controller mode at each tick
    phase: np.ndarray             # (N,) str, guidance phase at each tick
    energies: dict[str, np.ndarray] = field(default_factory=dict)         # name -> (N,) J
    tip_deflections: dict[str, np.ndarray] = field(default_factory=dict)  # panel -> (N, 3) m
    control_dt: float = 0.01      # s
    wall_time_s: float = 0.0      # s

    def decimated(self, every: int) -> TimeSeries:
        """Every ``every``-th tick (the first included), as copies; control_dt stays the loop's period."""
        k = slice(None, None, int(every))
        return TimeSeries(
            t=self.t[k].copy(), omega=self.omega[k].copy(), theta=self.theta[k].copy(), q=self.q[k].copy(),
            omega_ref=self.omega_ref[k].copy(), theta_ref=self.theta_ref[k].copy(), q_ref=self.q_ref[k].copy(),
            attitude_error=self.attitude_error[k].copy(), torque_cmd=self.torque_cmd[k].copy(),
            torque_applied=self.torque_applied[k].copy(), saturated=self.saturated[k].copy(),
            mode=self.mode[k].copy(), phase=self.phase[k].copy(),
            energies={name: v[k].copy() for name, v in self.energies.items()},
            tip_deflections={name: v[k].copy() for name, v in self.tip_deflections.items()},
            control_dt=self.control_dt, wall_time_s=self.wall_time_s,
        )


#: (field, row width) of the float rows a builder keeps, in TimeSeries order.
_ROWS = (("omega", 3), ("theta", 3), ("q", 4), ("omega_ref", 3), ("theta_ref", 3), ("q_ref", 4),
         ("torque_cmd", 3), ("torque_applied", 3))


class TimeSeriesBuilder:
    """Collects the ticks of a run, one ``append`` per tick, and stacks them with ``build``.

    Energies and tip deflections are per-name: a name missing at some tick (a message that was
    not recorded, a name that appears later) is NaN there. Names keep the order in which they
    first appeared.
    """

    def __init__(self, control_dt: float) -> None:
        self.control_dt = float(control_dt)
        self._t: list[float] = []
        self._rows: dict[str, list[np.ndarray]] = {name: [] for name, _ in _ROWS}
        self._saturated: list[np.ndarray] = []
        self._mode: list[str] = []
        self._phase: list[str] = []
        self._energies: dict[str, dict[int, float]] = {}
        self._tips: dict[str, dict[int, np.ndarray]] = {}

    def __len__(self) -> int:
        return len(self._t)

    def append(self, t: float, state: HubState, reference: Reference, torque_cmd: np.ndarray,
               torque_applied: np.ndarray, saturated: np.ndarray, mode: str,
               energies: Mapping[str, float] | None = None,
               tips: Mapping[str, np.ndarray] | None = None) -> None:
        """Record tick at time ``t`` [s]: the true hub state, the reference it was paired with, the
        command before saturation and the applied torque [N m], the clip mask, the controller
        mode, and the plant's energies [J] and panel tip deflections [m] (None: not known)."""
        k = len(self._t)
        self._t.append(float(t))
        values = (state.omega_BN_B, state.theta_pseudo, state.q_BN, reference.omega_RN_R, reference.theta_R,
                  reference.q_RN, torque_cmd, torque_applied)
        for (name, width), value in zip(_ROWS, values):
            self._rows[name].append(np.array(value, dtype=float).reshape(width))
        self._saturated.append(np.array(saturated, dtype=bool).reshape(3))
        self._mode.append(str(mode))
        self._phase.append(str(reference.phase))
        for name, value in (energies or {}).items():
            self._energies.setdefault(name, {})[k] = float(value)
        for name, value in (tips or {}).items():
            self._tips.setdefault(name, {})[k] = np.array(value, dtype=float).reshape(3)

    def build(self, wall_time_s: float = 0.0) -> TimeSeries:
        """The ticks appended so far as a TimeSeries (the attitude error is computed here)."""
        n = len(self._t)
        rows = {name: np.array(self._rows[name], dtype=float).reshape(n, width) for name, width in _ROWS}
        attitude_error = np.array([attitude_error_vector(q, q_ref) for q, q_ref in zip(rows["q"], rows["q_ref"])],
                                  dtype=float).reshape(n, 3)
        energies = {}
        for name, by_tick in self._energies.items():
            values = np.full(n, np.nan)
            for k, value in by_tick.items():
                values[k] = value
            energies[name] = values
        tips = {}
        for name, by_tick in self._tips.items():
            values = np.full((n, 3), np.nan)
            for k, value in by_tick.items():
                values[k] = value
            tips[name] = values
        return TimeSeries(
            t=np.array(self._t, dtype=float), attitude_error=attitude_error,
            saturated=np.array(self._saturated, dtype=bool).reshape(n, 3),
            mode=np.array(self._mode, dtype=str), phase=np.array(self._phase, dtype=str),
            energies=energies, tip_deflections=tips, control_dt=self.control_dt, wall_time_s=float(wall_time_s),
            **rows,
        )
