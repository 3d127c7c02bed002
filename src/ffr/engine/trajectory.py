"""Sampled simulation output: record a `Simulation` every few steps and store it as ``.npz``.

Arrays written (nt samples, nn nodes):

- ``t`` (nt,) [s]
- ``node_names`` (nn,) str
- ``positions`` (nt, nn, 3) inertial node positions [m]
- ``quaternions`` (nt, nn, 4) node orientations, node frame to inertial, scalar last (x, y, z, w)
- ``velocities`` (nt, nn, 6) inertial velocity [m/s] then inertial angular velocity [rad/s]
- ``modal_coordinates`` (nt, k) and ``modal_velocities`` (nt, k): Craig-Bampton coordinates of all
  superelements, in body order
- ``kinetic``, ``elastic``, ``external_work``, ``dissipated``, ``total`` (nt,) [J]: the energy
  balance of Eqs. (12)-(16), total = kinetic + elastic + dissipated - external work
- ``track_node`` () index, ``track_body_rates`` (nt, 3) angular velocity of the tracked node in its
  own frame [rad/s], ``track_pseudo_angles`` (nt, 3) their time integral (Eq. 24) [rad]
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

from ffr.report.progress import DeferredProgress
from ffr.engine.simulation import Simulation

ENERGY_KEYS = ("kinetic", "elastic", "external_work", "dissipated", "total")


class TrajectoryRecorder:
    """Collects samples of a simulation's state; `arrays()` stacks them in the layout above."""

    def __init__(self, sim: Simulation) -> None:
        self.sim = sim
        self.node_names = [n.name for n in sim.model.system.nodes]
        self._rows: dict[str, list] = {k: [] for k in (
            "t", "positions", "quaternions", "velocities", "modal_coordinates", "modal_velocities",
            "track_body_rates", "track_pseudo_angles") + ENERGY_KEYS}

    def record(self) -> None:
        """Append the simulation's current state."""
        sim = self.sim
        m = sim.model
        rows = self._rows
        rows["t"].append(sim.t)
        rows["positions"].append(sim.x.copy())
        rows["quaternions"].append(Rotation.from_matrix(sim.R).as_quat())
        rows["velocities"].append(sim.w[m.dofs])
        rows["modal_coordinates"].append(sim.eta.copy())
        rows["modal_velocities"].append(sim.w[m.n_node_slots:].copy())
        for key, value in sim.energies().as_dict().items():
            rows[key].append(value)
        n = sim.track_node
        if n >= 0:
            rows["track_body_rates"].append(sim.R[n].T @ sim.w[m.dofs[n, 3:6]])
        else:
            rows["track_body_rates"].append(np.full(3, np.nan))
        rows["track_pseudo_angles"].append(sim.theta.copy())

    def __len__(self) -> int:
        return len(self._rows["t"])

    def arrays(self) -> dict[str, np.ndarray]:
        nn = len(self.node_names)
        k = self.sim.eta.shape[0]
        shapes = {"positions": (0, nn, 3), "quaternions": (0, nn, 4), "velocities": (0, nn, 6),
                  "modal_coordinates": (0, k), "modal_velocities": (0, k),
                  "track_body_rates": (0, 3), "track_pseudo_angles": (0, 3)}
        out: dict[str, np.ndarray] = {}
        for key, rows in self._rows.items():
            out[key] = np.array(rows, dtype=float) if rows else np.zeros(shapes.get(key, (0,)))
        out["node_names"] = np.array(self.node_names, dtype=str)
        out["track_node"] = np.array(self.sim.track_node, dtype=np.int64)
        return out

    def save(self, path: str | Path) -> Path:
        """Write the samples as an uncompressed ``.npz`` (readable without pickle)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, **self.arrays())
        return path


def load_trajectory(path: str | Path) -> dict[str, np.ndarray]:
    """The arrays of a trajectory file written by :meth:`TrajectoryRecorder.save`."""
    with np.load(Path(path), allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


@dataclass
class RunSummary:
    """What a recorded run did: step count, Newton statistics, wall time and energy drift."""

    steps: int
    samples: int
    wall_time_s: float
    newton_iterations: int
    newton_mean_per_step: float
    newton_max_per_step: int
    newton_failures: int
    initial_total_energy: float
    final_total_energy: float
    energy_drift_abs: float
    energy_drift_rel: float
    energy_scale: float

    def as_dict(self) -> dict:
        return dict(self.__dict__)


class EnergyDrift(NamedTuple):
    """How far a recorded run's total energy moved from its start."""

    absolute: float   #: J, max |total(t) - total(0)|
    relative: float   #: absolute / scale (0 when the scale is 0)
    scale: float      #: J, the largest kinetic + elastic + |external work| + |dissipated| seen


class RecordedRun(NamedTuple):
    """What run_recorded returns: the samples and the summary of the run."""

    recorder: TrajectoryRecorder
    summary: RunSummary


def energy_drift(arrays: dict[str, np.ndarray]) -> EnergyDrift:
    """(max |total(t) - total(0)|, that over the energy scale, the scale) of a recorded run.

    The scale is the largest kinetic + elastic + |external work| + |dissipated| seen, so the
    relative drift compares the integrator's error with the energy that actually moves around.
    """
    total = arrays["total"]
    if total.size == 0:
        return EnergyDrift(0.0, 0.0, 0.0)
    drift = float(np.max(np.abs(total - total[0])))
    scale = float(np.max(np.abs(arrays["kinetic"]) + np.abs(arrays["elastic"])
                         + np.abs(arrays["external_work"]) + np.abs(arrays["dissipated"])))
    return EnergyDrift(absolute=drift, relative=(drift / scale if scale > 0 else 0.0), scale=scale)


def run_recorded(sim: Simulation, t_end: float, record_every: int = 10,
                 progress: bool = True) -> RecordedRun:
    """Advance `sim` to `t_end`, sampling every `record_every` steps (and at the start and end).

    The stepper is called once per sample interval (`sim.step(record_every)`), not per step.
    """
    if int(record_every) < 1:
        raise ValueError(f"record_every={record_every!r} must be an integer >= 1")
    every = int(record_every)
    n_total = max(int(round((t_end - sim.t) / sim.settings.dt)), 0)
    rec = TrajectoryRecorder(sim)
    rec.record()
    start = sim.counters()
    wall_start = time.perf_counter()
    done = 0
    with DeferredProgress(n_total, enabled=progress) as bar:
        while done < n_total:
            n = min(every, n_total - done)
            sim.step(n)
            done += n
            rec.record()
            bar.update(n)
    wall = time.perf_counter() - wall_start
    end = sim.counters()
    arrays = rec.arrays()
    drift = energy_drift(arrays)
    steps = end.steps - start.steps
    iterations = end.newton_iterations - start.newton_iterations
    summary = RunSummary(
        steps=steps, samples=len(rec), wall_time_s=wall, newton_iterations=iterations,
        newton_mean_per_step=float(iterations) / steps if steps else 0.0,
        newton_max_per_step=end.newton_max_per_step, newton_failures=end.failures - start.failures,
        initial_total_energy=float(arrays["total"][0]), final_total_energy=float(arrays["total"][-1]),
        energy_drift_abs=drift.absolute, energy_drift_rel=drift.relative, energy_scale=drift.scale)
    return RecordedRun(recorder=rec, summary=summary)
