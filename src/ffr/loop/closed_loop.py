"""Sampled closed loop: sensor -> guidance -> control law -> saturation -> zero-order hold -> plant."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ffr.gnc.guidance import Guidance, Reference
from ffr.plant.interface import HubState, Plant
from ffr.gnc.saturation import Saturation
from ffr.plant.sensors import SensorModel
from ffr.errors import ClosedLoopError
from ffr.loop.timeseries import TimeSeries, TimeSeriesBuilder


class AttitudeController(Protocol):
    """What the closed loop needs from a control law (PD, NDI, INDI, rate, mode switch)."""

    mode: str

    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray: ...

    def reset(self) -> None: ...

    def record_applied(self, torque_applied_B: np.ndarray) -> None: ...


@dataclass
class SettlingCriterion:
    """When a run counts as settled.

    Every axis must have |omega - omega_R| < ``rate_tol_deg_s`` and |theta - theta_R| <
    ``angle_tol_deg`` (axes without an angle reference are not judged on angle) at every
    recorded tick of a final interval that reaches the end of the run and lasts at least
    ``hold_s``.
    """

    rate_tol_deg_s: float = 0.01
    angle_tol_deg: float = 0.1
    hold_s: float = 60.0

    def __post_init__(self) -> None:
        for name in ("rate_tol_deg_s", "angle_tol_deg", "hold_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ClosedLoopError(f"{name} must be a finite positive number; got {value!r}")


def _tick_count(t_end: float, control_dt: float) -> int:
    if not (np.isfinite(control_dt) and control_dt > 0.0):
        raise ClosedLoopError(f"control_dt must be a positive time in s; got {control_dt!r}")
    if not (np.isfinite(t_end) and t_end > 0.0):
        raise ClosedLoopError(f"t_end must be a positive duration in s; got {t_end!r}")
    ratio = t_end / control_dt
    n_ticks = int(round(ratio))
    if n_ticks < 1 or abs(ratio - n_ticks) > 1e-9 * ratio:
        raise ClosedLoopError(
            f"t_end must be a whole number of control periods of {control_dt:g} s; got {t_end!r} s"
        )
    return n_ticks


def run_closed_loop(
    plant: Plant,
    guidance: Guidance,
    controller: AttitudeController,
    saturation: Saturation,
    sensor: SensorModel,
    t_end: float,
    control_dt: float = 0.01,
) -> TimeSeries:
    """Run the loop for ``t_end`` seconds of plant time and record every tick.

    At each tick k (time t0 + k control_dt, the first at the plant's current time): the true hub
    state is measured, the guidance observes the measurement and gives the reference, the law
    computes the command, the saturation clips it, the law is told the applied torque, and the
    plant holds that torque for one control period (zero-order hold over its own sub-steps).
    The last tick (at t_end) is recorded without advancing, so the series has
    t_end / control_dt + 1 samples. Guidance, law and sensor are reset first, so a run is
    reproducible.
    """
    n_ticks = _tick_count(t_end, control_dt)
    n = n_ticks + 1
    guidance.reset()
    controller.reset()
    sensor.reset()
    t0 = float(plant.hub_state().t)
    t_axis = t0 + control_dt * np.arange(n)
    record = TimeSeriesBuilder(control_dt)

    wall_start = time.perf_counter()
    for k in range(n):
        t_k = float(t_axis[k])
        true_state = plant.hub_state()
        measured = sensor.measure(true_state)
        guidance.observe(measured)
        ref = guidance.reference(t_k)
        command = np.asarray(controller.compute(measured, ref, t_k), dtype=float)
        applied, mask = saturation.apply(command)
        controller.record_applied(applied)
        record.append(t_k, true_state, ref, command, applied, mask, getattr(controller, "mode", ""),
                      plant.energy(), plant.panel_tips())
        if k < n_ticks:
            plant.advance(applied, control_dt)
    wall = time.perf_counter() - wall_start
    return record.build(wall_time_s=wall)


def settled_mask(ts: TimeSeries, criterion: SettlingCriterion) -> np.ndarray:
    """(N,) bool: the tick meets the rate and angle tolerances on every axis."""
    rate_ok = np.all(np.abs(ts.omega - ts.omega_ref) < np.deg2rad(criterion.rate_tol_deg_s), axis=1)
    angle_error = np.abs(ts.theta - ts.theta_ref)
    # Axes without an angle reference (NaN) are judged on rate only.
    angle_ok = np.all(np.where(np.isnan(angle_error), True, angle_error < np.deg2rad(criterion.angle_tol_deg)), axis=1)
    return rate_ok & angle_ok


def summarise(ts: TimeSeries, criterion: SettlingCriterion | None = None) -> dict:
    """Scalar summary of a run (see ``SettlingCriterion`` for when it is settled).

    Keys: settled (bool), settle_time_s (start of the final interval meeting the tolerances,
    NaN when not settled), final_rate_error_deg_s and final_angle_error_deg (largest axis at
    the last tick; angle NaN without an angle reference), peak_torque_nm (largest applied axis
    torque), saturation_fraction (ticks with any axis clipped / all ticks), peak_tip_deflection_m
    (largest tip deflection norm of any panel; 0 for a rigid plant), energy_drift_rel (largest
    |total - total(0)| over the largest of the kinetic, elastic and external-work magnitudes),
    sim_time_s, wall_time_s, and note (why a run did not settle, or "").
    """
    criterion = criterion or SettlingCriterion()
    ok = settled_mask(ts, criterion)
    sim_time = float(ts.t[-1] - ts.t[0])
    note = ""
    settle_time = float("nan")
    if ok[-1]:
        failing = np.flatnonzero(~ok)
        start = ts.t[failing[-1] + 1] if failing.size else ts.t[0]
        held = float(ts.t[-1] - start)
        if held >= criterion.hold_s:
            settle_time = float(start)
        elif sim_time < criterion.hold_s:
            note = f"run of {sim_time:g} s is shorter than the required hold of {criterion.hold_s:g} s"
        else:
            note = f"within tolerance only for the last {held:g} s (< {criterion.hold_s:g} s)"
    else:
        note = "outside tolerance at the end of the run"
    settled = bool(np.isfinite(settle_time))

    rate_err = np.rad2deg(np.abs(ts.omega[-1] - ts.omega_ref[-1]))
    angle_err = np.rad2deg(np.abs(ts.theta[-1] - ts.theta_ref[-1]))
    final_angle = float(np.nanmax(angle_err)) if np.any(np.isfinite(angle_err)) else float("nan")

    peak_tip = 0.0
    for series in ts.tip_deflections.values():
        peak_tip = max(peak_tip, float(np.nanmax(np.linalg.norm(series, axis=1))))

    drift = 0.0
    if "total" in ts.energies:
        total = ts.energies["total"]
        scale = max(float(np.nanmax(np.abs(ts.energies[key]))) for key in ("kinetic", "elastic", "external_work") if key in ts.energies)
        drift = float(np.nanmax(np.abs(total - total[0])) / scale) if scale > 0.0 else 0.0

    return {
        "settled": settled,
        "settle_time_s": settle_time,
        "final_rate_error_deg_s": float(np.max(rate_err)),
        "final_angle_error_deg": final_angle,
        "peak_torque_nm": float(np.max(np.abs(ts.torque_applied))),
        "saturation_fraction": float(np.mean(np.any(ts.saturated, axis=1))),
        "peak_tip_deflection_m": peak_tip,
        "energy_drift_rel": drift,
        "sim_time_s": sim_time,
        "wall_time_s": float(ts.wall_time_s),
        "note": note,
    }
