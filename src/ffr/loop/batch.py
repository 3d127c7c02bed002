"""Closed-loop batch runs of one scenario parameter file, without ROS.

``run_from_params(path, out_dir)`` (``ffr-sim run PARAMS.yaml --out DIR``) reads a scenario,
builds the plant and the control system, runs the sampled loop (zero-order hold over the
plant's 1e-3 s steps) and writes into ``DIR``:

* ``timeseries.npz``: the ``TimeSeries`` arrays (SI: s, rad, rad/s, N m, m, J), one row per
  control tick; energies as ``energy_<name>`` and tip deflections as ``tip_<panel>``;
* ``summary.json``: ``ffr.loop.closed_loop.summarise`` keys plus the model's inertia report, the
  criterion, the scenario's identity and, for a run that stopped early, the failure;
* a copy of the parameter file, and the PNG plots of ``ffr.report.plots``.

A run stops early, and is reported as not settled, when the integrator fails or a hub rate
exceeds ``divergence_rate_limit_deg_s``; the ticks recorded up to then are still written.
The functions that take a parsed parameter dict (``run_parameters``, ``execute``) are the API
the ROS plant node and the campaign use. Every run, batch or ROS, is handed on as one
``RunResult``: ``execute``, ``run_parameters`` and ``run_from_params`` (``ffr-sim run``) return
it, the campaign keeps one per run, and ``write_outputs`` writes it (the ROS summary builds one
from the bag).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ffr.loop.closed_loop import run_closed_loop, summarise
from ffr.loop.criteria import SettlingCriterion, mark_stopped, parts_text, unjudged
from ffr.loop.momentum_bound import add_detumble_bound
from ffr.loop.timeseries import TimeSeries, TimeSeriesBuilder
from ffr.gnc.guidance import Guidance, Reference
from ffr.plant.interface import HubState, Plant
from ffr.models.satellites import inertia_warnings
from ffr.gnc.saturation import Saturation
from ffr.scenario.parameters import Scenario, build_plant, build_scenario, load_parameter_file
from ffr.engine.simulation import IntegrationError
from ffr.errors import RunDivergedError

SUMMARY_KEYS = (
    "settled", "settle_time_s", "criteria", "final_rate_error_deg_s", "final_angle_error_deg",
    "final_attitude_error_deg", "peak_attitude_error_deg_last_hold", "peak_torque_nm", "saturation_fraction", "peak_tip_deflection_m", "energy_drift_rel", "sim_time_s", "wall_time_s",
)



class _TickLog:
    """What the loop saw at each tick, kept so a run that stops early still has its record."""

    def __init__(self) -> None:
        self.states: list[HubState] = []
        self.energies: list[dict[str, float]] = []
        self.tips: list[dict[str, np.ndarray]] = []
        self.refs: list[Reference] = []
        self.commands: list[np.ndarray] = []
        self.applied: list[np.ndarray] = []
        self.masks: list[np.ndarray] = []
        self.modes: list[str] = []


class _GuardedPlant:
    """The plant as the batch run sees it: safety clip, divergence check, tick log."""

    def __init__(self, plant: Plant, log: _TickLog, safety_limit_nm: float, rate_limit_deg_s: float) -> None:
        self.inner = plant
        self.log = log
        self.safety_limit = float(safety_limit_nm)
        self.rate_limit = math.radians(rate_limit_deg_s)
        self.safety_clips = 0
        self.stop_time = float("nan")
        self.stop_rate = np.full(3, np.nan)

    def hub_state(self) -> HubState:
        state = self.inner.hub_state()
        # the loop also reads the state once before its first tick: one entry per plant time
        if self.log.states and self.log.states[-1].t == state.t:
            self.log.states[-1] = state.copy()
        else:
            self.log.states.append(state.copy())
        return state

    def advance(self, torque_B: np.ndarray, duration: float) -> None:
        torque = np.asarray(torque_B, dtype=float)
        clipped = np.clip(torque, -self.safety_limit, self.safety_limit)
        if np.any(clipped != torque):
            self.safety_clips += 1
        self.inner.advance(clipped, duration)
        state = self.inner.hub_state()
        omega = state.omega_BN_B
        if not np.all(np.abs(omega) <= self.rate_limit):
            self.stop_time, self.stop_rate = float(state.t), np.array(omega, dtype=float)
            raise RunDivergedError(
                f"hub rate {np.round(np.rad2deg(omega), 3).tolist()} deg/s exceeds the divergence limit of "
                f"{math.degrees(self.rate_limit):g} deg/s"
            )

    def energy(self) -> dict[str, float]:
        energy = self.inner.energy()
        self.log.energies.append(dict(energy))
        return energy

    def panel_tips(self) -> dict[str, np.ndarray]:
        tips = self.inner.panel_tips()
        self.log.tips.append({k: np.array(v, dtype=float) for k, v in tips.items()})
        return tips


class _LoggedGuidance:
    def __init__(self, inner: Guidance, log: _TickLog) -> None:
        self.inner, self.log = inner, log

    def observe(self, state: HubState) -> None:
        self.inner.observe(state)

    def reference(self, t: float) -> Reference:
        ref = self.inner.reference(t)
        self.log.refs.append(ref)
        return ref

    def reset(self) -> None:
        self.inner.reset()


class _LoggedSaturation:
    """Logs command, applied torque, clip mask and the controller's mode at each tick."""

    def __init__(self, inner: Saturation, controller: Any, log: _TickLog) -> None:
        self.inner, self.controller, self.log = inner, controller, log

    @property
    def limit(self) -> np.ndarray:
        return self.inner.limit

    def apply(self, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        applied, mask = self.inner.apply(command)
        self.log.commands.append(np.array(command, dtype=float))
        self.log.applied.append(np.array(applied, dtype=float))
        self.log.masks.append(np.array(mask, dtype=bool))
        self.log.modes.append(str(getattr(self.controller, "mode", "")))
        return applied, mask


def _series_from_log(log: _TickLog, control_dt: float, wall: float) -> TimeSeries:
    """A TimeSeries of the ticks that completed (every step of the loop ran for them)."""
    n = min(len(log.states), len(log.refs), len(log.applied), len(log.energies), len(log.tips))
    record = TimeSeriesBuilder(control_dt)
    for k in range(n):
        state = log.states[k]
        record.append(state.t, state, log.refs[k], log.commands[k], log.applied[k], log.masks[k], log.modes[k],
                      log.energies[k], log.tips[k])
    return record.build(wall_time_s=wall)


@dataclass
class RunResult:
    """One finished (or stopped) closed-loop run: what it recorded and how it went.

    ``series`` holds every control tick that completed (``ffr.loop.timeseries.TimeSeries``).
    ``summary`` is what ``summary.json`` holds: the ``SUMMARY_KEYS`` of
    ``ffr.loop.closed_loop.summarise`` plus ``note``, ``stopped_early``, ``failure`` ("",
    "diverged", "integration_failed"; a ROS run also "fault_stop"), ``stop_time_s`` (stopped
    runs), ``switch_time_s``, ``peak_rate_deg_s``, ``safety_clip_ticks``, the ``scenario_keys``,
    ``inertia_report`` and ``warnings``; a batch run adds ``build_wall_time_s``, a ROS run
    ``ros``, ``bag`` and ``bag_record``; ``scenario`` and ``files`` once named and written.
    """

    series: TimeSeries
    summary: dict[str, Any]


def json_ready(value: Any) -> Any:
    """Plain JSON types; NaN and infinities become null (JSON has no NaN)."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    return value


def switch_time(series: TimeSeries) -> float:
    """Time of the first tick in ``full_state`` mode after a ``rate`` tick (NaN if none)."""
    modes = series.mode
    for k in range(1, len(modes)):
        if modes[k] == "full_state" and modes[k - 1] == "rate":
            return float(series.t[k])
    return float("nan")


def scenario_keys(scenario: Scenario) -> dict[str, Any]:
    """The summary keys that describe the scenario itself (the same for a batch and a ROS run)."""
    config = scenario.plant_config
    control = scenario.control
    return {
        "duration_s": config.duration_s,
        "criterion": asdict(config.criterion),
        "model": config.model,
        "plant": config.plant,
        "hub_model": config.hub_model if config.template_kind is not None else None,
        "initial_rates_deg_s": list(config.initial_rates_deg_s),
        # the gains the controller actually runs with (after the preset, the model's inertia and
        # any gain given in the file)
        "controller_gains": control.gains,
        "torque_limit_nm": np.asarray(control.saturation.limit, dtype=float).tolist(),
        "control_dt_s": control.control_dt,
        "plant_dt_s": config.dt,
    }


def execute(scenario: Scenario, plant: Plant | None = None) -> RunResult:
    """Run a built scenario in closed loop and summarise it.

    ``plant`` defaults to ``build_plant(scenario.plant_config)``. The controller runs at the
    scenario's control rate with a zero-order hold; the plant sub-steps at its own ``dt``.
    """
    config = scenario.plant_config
    control = scenario.control
    report: dict[str, Any] = {}
    build_start = time.perf_counter()
    if plant is None:
        plant, report = build_plant(config)
    build_wall = time.perf_counter() - build_start
    log = _TickLog()
    guarded = _GuardedPlant(plant, log, config.torque_safety_limit_nm, config.divergence_rate_limit_deg_s)
    start = time.perf_counter()
    failure = ""
    failure_kind = ""
    try:
        series = run_closed_loop(
            guarded, _LoggedGuidance(control.guidance, log), control.controller,
            _LoggedSaturation(control.saturation, control.controller, log), control.sensor,
            config.duration_s, control.control_dt,
        )
    except RunDivergedError as exc:
        failure, failure_kind = str(exc), "diverged"
    except IntegrationError as exc:
        failure, failure_kind = str(exc), "integration_failed"
    wall = time.perf_counter() - start
    if failure:
        series = _series_from_log(log, control.control_dt, wall)
    summary = summarise(series, config.criterion) if len(series.t) else _empty_summary(wall, config.criterion)
    if failure:
        t_stop = guarded.stop_time if math.isfinite(guarded.stop_time) else (float(series.t[-1]) if len(series.t) else 0.0)
        mark_stopped(summary, f"stopped at t = {t_stop:g} s ({failure_kind}): {failure}")
        summary["stop_time_s"] = t_stop
        summary["sim_time_s"] = t_stop - (float(series.t[0]) if len(series.t) else 0.0)
    summary["stopped_early"] = bool(failure)
    summary["failure"] = failure_kind
    summary["switch_time_s"] = switch_time(series)
    peak_rate = float(np.max(np.abs(series.omega))) if len(series.t) else 0.0
    if np.all(np.isfinite(guarded.stop_rate)):
        peak_rate = max(peak_rate, float(np.max(np.abs(guarded.stop_rate))))
    summary["peak_rate_deg_s"] = math.degrees(peak_rate)
    summary["safety_clip_ticks"] = guarded.safety_clips
    summary["build_wall_time_s"] = build_wall
    summary.update(scenario_keys(scenario))
    add_detumble_bound(summary, scenario)
    summary["inertia_report"] = report
    summary["warnings"] = inertia_warnings(report)
    return RunResult(series=series, summary=summary)


def _empty_summary(wall: float, criterion: SettlingCriterion) -> dict[str, Any]:
    nan = float("nan")
    return {"settled": False, "settle_time_s": nan, "criteria": unjudged(criterion, "no tick was recorded"),
            "final_rate_error_deg_s": nan, "final_angle_error_deg": nan,
            "final_attitude_error_deg": nan, "peak_attitude_error_deg_last_hold": nan,
            "peak_torque_nm": nan, "saturation_fraction": nan, "peak_tip_deflection_m": nan,
            "energy_drift_rel": nan, "sim_time_s": 0.0, "wall_time_s": wall, "note": ""}


def save_timeseries(path: Path, series: TimeSeries) -> None:
    """Write the series as ``.npz`` (SI units; energies ``energy_<name>``, tips ``tip_<panel>``)."""
    arrays: dict[str, np.ndarray] = {
        name: getattr(series, name)
        for name in ("t", "omega", "theta", "q", "omega_ref", "theta_ref", "q_ref", "attitude_error",
                     "torque_cmd", "torque_applied", "saturated", "mode", "phase")
    }
    for name, values in series.energies.items():
        arrays[f"energy_{name}"] = values
    for name, values in series.tip_deflections.items():
        arrays[f"tip_{name}"] = values
    arrays["control_dt"] = np.array(series.control_dt)
    np.savez_compressed(path, **arrays)


def load_timeseries(path: Path) -> TimeSeries:
    """Read back a ``timeseries.npz`` written by ``save_timeseries``."""
    with np.load(path) as data:
        fields = {name: data[name] for name in ("t", "omega", "theta", "q", "omega_ref", "theta_ref", "q_ref",
                                                 "attitude_error", "torque_cmd", "torque_applied", "saturated",
                                                 "mode", "phase")}
        energies = {k[len("energy_"):]: data[k] for k in data.files if k.startswith("energy_")}
        tips = {k[len("tip_"):]: data[k] for k in data.files if k.startswith("tip_")}
        return TimeSeries(**fields, energies=energies, tip_deflections=tips, control_dt=float(data["control_dt"]))


def write_outputs(result: RunResult, out_dir: Path, params_path: Path | None = None, plots: bool = True) -> dict[str, Any]:
    """Write timeseries.npz, summary.json, the parameter file copy and the plots into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    save_timeseries(out_dir / "timeseries.npz", result.series)
    files = ["timeseries.npz", "summary.json"]
    if params_path is not None:
        shutil.copyfile(params_path, out_dir / params_path.name)
        files.append(params_path.name)
    if plots:
        from ffr.report.plots import plot_run

        limit = np.asarray(result.summary.get("torque_limit_nm", [np.inf] * 3), dtype=float)
        files += plot_run(result.series, out_dir, torque_limit=limit, title=result.summary.get("scenario", ""),
                          summary=json_ready(result.summary))
        from ffr.report.html_report import write_run_page

        files.append(write_run_page(result.series, result.summary, out_dir / "report.html", out_dir).name)
    if "bag" in result.summary:
        # the Foxglove layout for this run's bag, with its own actuator limit and panels
        from ffr.report.foxglove_layout import layout

        limit = float(np.max(np.asarray(result.summary.get("torque_limit_nm") or [50.0], dtype=float)))
        (out_dir / "foxglove_layout.json").write_text(
            json.dumps(layout(limit, max(1, len(result.series.tip_deflections))), indent=2) + "\n")
        files.append("foxglove_layout.json")
    result.summary["files"] = files
    # a complete file or none: a temporary file renamed over it (an interrupted write leaves no half file)
    tmp = out_dir / ".summary.json.tmp"
    tmp.write_text(json.dumps(json_ready(result.summary), indent=2) + "\n")
    os.replace(tmp, out_dir / "summary.json")
    return result.summary


def run_parameters(parameters: dict[str, Any], out_dir: Path | None = None, name: str = "",
                   params_path: Path | None = None, plots: bool = True) -> RunResult:
    """Check, build and run a parsed parameter file (node name -> section); return the run.

    With ``out_dir`` the outputs of ``write_outputs`` are written there.
    """
    scenario = build_scenario(parameters)
    result = execute(scenario)
    result.summary["scenario"] = name
    if out_dir is not None:
        write_outputs(result, Path(out_dir), params_path, plots)
    return result


def run_from_params(path: str | Path, out_dir: str | Path) -> RunResult:
    """``ffr-sim run PARAMS.yaml --out DIR``: run one scenario file and write its outputs into DIR."""
    path = Path(path)
    parameters = load_parameter_file(path)
    result = run_parameters(parameters, Path(out_dir), name=path.stem, params_path=path)
    summary = result.summary
    for warning in summary.get("warnings", []):
        print(f"{path.stem}: warning: {warning}", file=sys.stderr)
    state = "settled" if summary["settled"] else "not settled"
    when = f" at {summary['settle_time_s']:.1f} s" if summary["settled"] else f" ({summary['note']})"
    parts = parts_text(summary)
    print(f"{path.stem}: {state}{when}{f' [{parts}]' if parts else ''}; "
          f"attitude error {summary.get('final_attitude_error_deg', float('nan')):.3g} deg; "
          f"peak torque {summary['peak_torque_nm']:.1f} N m, "
          f"peak tip deflection {summary['peak_tip_deflection_m']:.4f} m, "
          f"{summary['sim_time_s']:g} s simulated in {summary['wall_time_s']:.1f} s; outputs in {out_dir}")
    return result
