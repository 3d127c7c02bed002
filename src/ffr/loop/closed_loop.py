"""Sampled closed loop: sensor -> guidance -> control law -> saturation -> zero-order hold -> plant."""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np

from ffr.gnc.guidance import Guidance, Reference
from ffr.plant.interface import HubState, Plant
from ffr.gnc.saturation import Saturation
from ffr.plant.sensors import SensorModel
from ffr.errors import ClosedLoopError
from ffr.loop.criteria import SettlingCriterion, attitude_error_deg, judge, verdict
from ffr.loop.timeseries import TimeSeries, TimeSeriesBuilder


class AttitudeController(Protocol):
    """What the closed loop needs from a control law (PD, NDI, INDI, rate, mode switch)."""

    mode: str

    def compute(self, state: HubState, ref: Reference, t: float) -> np.ndarray: ...

    def reset(self) -> None: ...

    def record_applied(self, torque_applied_B: np.ndarray) -> None: ...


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
    """(N,) bool: every part the criterion asks for holds at the tick (``ffr.loop.criteria.judge``)."""
    return judge(ts, criterion)[1]


def summarise(ts: TimeSeries, criterion: SettlingCriterion | None = None) -> dict:
    """Scalar summary of a run, judged by ``criterion`` (``ffr.loop.criteria``).

    Keys: criteria (per part: pseudo_angles, attitude, appendages; see ``ffr.loop.criteria``),
    settled (bool: every asked part met), settle_time_s (start of the final interval in which every
    asked part holds; NaN when not settled), note (why a run did not settle, naming each part, or
    ""), final_rate_error_deg_s and final_angle_error_deg (the paper's pseudo-angle errors, largest
    axis at the last tick; angle NaN without an angle reference), final_attitude_error_deg (the
    rotation angle of q_R^-1 q at the last tick), peak_attitude_error_deg_last_hold (its largest
    value over the last hold_s of the run), peak_torque_nm (largest applied axis torque),
    saturation_fraction (ticks with any axis clipped / all ticks), peak_tip_deflection_m (largest
    tip deflection norm of any panel; 0 for a rigid plant), energy_drift_rel (largest
    |total - total(0)| over the largest of the kinetic, elastic and external-work magnitudes),
    sim_time_s, wall_time_s.
    """
    criterion = criterion or SettlingCriterion()
    criteria, together = judge(ts, criterion)
    settled, settle_time, note = verdict(criteria, together, ts.t, criterion.hold_s)
    sim_time = float(ts.t[-1] - ts.t[0])

    rate_err = np.rad2deg(np.abs(ts.omega[-1] - ts.omega_ref[-1]))
    angle_err = np.rad2deg(np.abs(ts.theta[-1] - ts.theta_ref[-1]))
    final_angle = float(np.nanmax(angle_err)) if np.any(np.isfinite(angle_err)) else float("nan")
    attitude = attitude_error_deg(ts)
    last_hold = ts.t >= ts.t[-1] - criterion.hold_s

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
        "criteria": criteria,
        "final_rate_error_deg_s": float(np.max(rate_err)),
        "final_angle_error_deg": final_angle,
        "final_attitude_error_deg": float(attitude[-1]),
        "peak_attitude_error_deg_last_hold": float(np.max(attitude[last_hold])),
        "peak_torque_nm": float(np.max(np.abs(ts.torque_applied))),
        "saturation_fraction": float(np.mean(np.any(ts.saturated, axis=1))),
        "peak_tip_deflection_m": peak_tip,
        "energy_drift_rel": drift,
        "sim_time_s": sim_time,
        "wall_time_s": float(ts.wall_time_s),
        "note": note,
    }
