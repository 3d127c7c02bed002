"""When a run counts as settled: the paper's pseudo-angle criterion, the true attitude, the appendages.

Every run is judged on three parts, each over the recorded ticks (true plant states):

* ``pseudo_angles`` (the paper's criterion, Eq. 24): on every axis |omega - omega_R| <
  ``rate_tol_deg_s`` and |theta - theta_R| < ``angle_tol_deg``; axes without an angle reference
  (NaN) are judged on rate only. The pseudo angles are integrals of the body rates, not an
  attitude: two bodies with equal pseudo angles can point differently (docs/control.md).
* ``attitude``: the rotation angle of q_R^-1 q (``attitude_error_deg``, the short way round, so
  q and -q are the same attitude) below ``attitude_tol_deg`` and the norm of the true rate error
  omega_BN_B - C_BR omega_RN_R (the reference rate in body axes, ``rate_error_B``) below
  ``attitude_rate_tol_deg_s``. A tick whose reference has no angle (NaN pseudo angles: rate
  control only) is judged on the rate.
* ``appendages``: the largest elastic tip deflection of any panel below
  ``tip_deflection_tol_m`` and the plant's elastic energy below ``elastic_energy_tol_j``.
  A plant without appendages (no tips reported, the rigid plant) is not judged on it.

A part holds at a tick when all its tolerances hold; it is met when it holds at every tick of a
final interval that reaches the end of the run and lasts at least ``hold_s``. A part is *asked*
when the scenario asks for it (``judge_*``, the ``settle_*`` keys of the plant section) and it
applies (appendages: the plant has some). A run is **settled** when every asked part is met; its
``settle_time_s`` is the start of the final interval in which all asked parts hold together.

``judge`` returns the summary's ``criteria`` record, one entry per part::

    {"asked": bool, "met": bool, "settle_time_s": float (NaN if not met), "hold_s": float,
     "tolerances": {name: value}, "final": {name: value at the last tick}, "note": str}

with the names ``rate_deg_s`` and ``angle_deg`` (pseudo angles: largest axis), ``angle_deg`` and
``rate_deg_s`` (attitude: rotation angle and rate-error norm), ``tip_deflection_m`` and
``elastic_energy_j`` (appendages). ``summarise`` (``ffr.loop.closed_loop``) puts it under
``summary["criteria"]`` and sets ``settled``, ``settle_time_s`` and ``note`` from it; the batch
runner and the ROS summary both call it, and ``mark_stopped`` when a run stopped early.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ffr.errors import ClosedLoopError
from ffr.loop.timeseries import TimeSeries

#: The three parts, in the order they are reported.
PARTS = ("pseudo_angles", "attitude", "appendages")
#: How a part is named in a note or a console line.
PART_LABELS = {"pseudo_angles": "pseudo angles", "attitude": "attitude", "appendages": "appendages"}


@dataclass(frozen=True)
class SettlingCriterion:
    """The tolerances and the parts a scenario asks for (see the module docstring).

    Defaults, and why a GNC engineer would accept them:

    * ``hold_s`` 60 s: longer than the slowest rigid-body time constant of the presets (the
      stack's 1/(zeta omega_n) = 37 s) and than three periods of the stack's 0.061 Hz panel mode,
      so neither a slow drift nor a ringing panel can pass by chance.
    * ``attitude_tol_deg`` 0.1 deg, ``attitude_rate_tol_deg_s`` 0.01 deg/s: docking with a
      tumbling target needs the chaser's docking axis within tenths of a degree of the target's
      (the issue's target: 0.1 deg held 60 s); 0.01 deg/s over the 60 s hold moves the attitude
      by at most 0.6 deg, so the rate tolerance keeps the attitude from walking out in the next
      minute.
    * ``rate_tol_deg_s`` 0.01 deg/s, ``angle_tol_deg`` 0.1 deg on the pseudo angles: the same
      numbers, for the paper's criterion (the paper gives none).
    * ``tip_deflection_tol_m`` 0.01 m: the first bending mode of the 14.2 m Envisat panel turns
      its tip by about 1.4 d / L, 0.06 deg for 10 mm, below the attitude tolerance; a panel
      ringing above 10 mm is a pointing and a load problem after docking. Following the tumbling
      target deflects the chaser panel by 0.15 mm quasi-statically (measured), far inside.
    * ``elastic_energy_tol_j`` 1e-3 J: a static 10 mm tip deflection of the Envisat panel stores
      1/2 (3 E I / L^3) d^2 = 6e-4 J (E I = 1.15e4 N m^2, L = 14.2 m); the energy also catches
      oscillation in modes the tip does not show (torsion, a user model's appendages). The chaser
      following the target stores 1.6e-5 J (measured).
    * ``judge_pseudo_angles`` False: the pseudo angles are reported, not asked, because they are
      not an attitude (a run can meet them 2 deg off the target, and a law on the true attitude
      meets the attitude while its pseudo angles keep the offset of the transient). A scenario
      that reproduces the paper asks for them.
    """

    rate_tol_deg_s: float = 0.01
    angle_tol_deg: float = 0.1
    hold_s: float = 60.0
    judge_pseudo_angles: bool = False
    judge_attitude: bool = True
    attitude_tol_deg: float = 0.1
    attitude_rate_tol_deg_s: float = 0.01
    judge_appendages: bool = True
    tip_deflection_tol_m: float = 0.01
    elastic_energy_tol_j: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("rate_tol_deg_s", "angle_tol_deg", "hold_s", "attitude_tol_deg", "attitude_rate_tol_deg_s",
                     "tip_deflection_tol_m", "elastic_energy_tol_j"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ClosedLoopError(f"{name} must be a finite positive number; got {value!r}")
        if not (self.judge_pseudo_angles or self.judge_attitude or self.judge_appendages):
            raise ClosedLoopError("a settling criterion must ask for at least one of pseudo angles, attitude and "
                                  "appendages; got none")


# --- the error series -----------------------------------------------------------------------

def _error_quaternions(q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """(N, 4) q_BR = conj(q_RN) ⊗ q_BN row by row (scalar last), both normalised first."""
    q = np.asarray(q, dtype=float).reshape(-1, 4)
    q_ref = np.asarray(q_ref, dtype=float).reshape(-1, 4)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    q_ref = q_ref / np.linalg.norm(q_ref, axis=1, keepdims=True)
    # p = conj(q_ref) = (-v_r, w_r); Hamilton product p ⊗ q (as ffr.geometry.attitude.quat_multiply)
    px, py, pz, pw = -q_ref[:, 0], -q_ref[:, 1], -q_ref[:, 2], q_ref[:, 3]
    qx, qy, qz, qw = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
        pw * qw - px * qx - py * qy - pz * qz,
    ], axis=1)


def attitude_error_angle_rad(q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """(N,) rotation angle of q_ref^-1 q in [0, pi] rad: 2 atan2(|v|, |w|) of the error quaternion.

    The absolute value of its scalar part takes the short way round, so q and -q (the same
    attitude) give the same angle, and an error of 350 deg about an axis is 10 deg.
    """
    e = _error_quaternions(q, q_ref)
    return 2.0 * np.arctan2(np.linalg.norm(e[:, :3], axis=1), np.abs(e[:, 3]))


def attitude_error_deg(ts: TimeSeries) -> np.ndarray:
    """(N,) true attitude error of a run in degrees: the rotation angle of q_ref^-1 q, shortest rotation."""
    return np.rad2deg(attitude_error_angle_rad(ts.q, ts.q_ref))


def rate_error_B(ts: TimeSeries) -> np.ndarray:
    """(N, 3) rad/s: omega_BN_B - C_BR omega_RN_R, the body rate relative to the reference frame in B.

    C_BR is the rotation of q_BR = q_RN^-1 q_BN, so the reference's rate is compared in the body's
    own axes; at zero attitude error this is the paper's omega - omega_R.
    """
    e = _error_quaternions(ts.q, ts.q_ref)
    x, y, z, w = e[:, 0], e[:, 1], e[:, 2], e[:, 3]
    # C_RB (v_R = C_RB v_B) of q_BR, as ffr.geometry.attitude.rotation_matrix; C_BR is its transpose
    c = np.empty((len(w), 3, 3))
    c[:, 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    c[:, 0, 1] = 2.0 * (x * y - z * w)
    c[:, 0, 2] = 2.0 * (x * z + y * w)
    c[:, 1, 0] = 2.0 * (x * y + z * w)
    c[:, 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    c[:, 1, 2] = 2.0 * (y * z - x * w)
    c[:, 2, 0] = 2.0 * (x * z - y * w)
    c[:, 2, 1] = 2.0 * (y * z + x * w)
    c[:, 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    omega_ref_B = np.einsum("nji,nj->ni", c, np.asarray(ts.omega_ref, dtype=float))
    return np.asarray(ts.omega, dtype=float) - omega_ref_B


def peak_tip_deflection_series(ts: TimeSeries) -> np.ndarray:
    """(N,) m: the largest elastic tip deflection norm of any panel at each tick (NaN: not recorded)."""
    if not ts.tip_deflections:
        return np.zeros(len(ts.t))
    norms = np.stack([np.linalg.norm(v, axis=1) for v in ts.tip_deflections.values()], axis=1)
    return np.max(norms, axis=1)


def has_appendages(ts: TimeSeries) -> bool:
    """Whether the plant reported any panel tip (a rigid plant reports none)."""
    return bool(ts.tip_deflections)


# --- the parts --------------------------------------------------------------------------------

def _pseudo_angle_part(ts: TimeSeries, c: SettlingCriterion) -> tuple[np.ndarray, dict[str, float], dict[str, float], str]:
    rate = np.abs(ts.omega - ts.omega_ref)
    angle = np.abs(ts.theta - ts.theta_ref)
    rate_ok = np.all(rate < math.radians(c.rate_tol_deg_s), axis=1)
    # axes without an angle reference (NaN) are judged on rate only
    angle_ok = np.all(np.where(np.isnan(angle), True, angle < math.radians(c.angle_tol_deg)), axis=1)
    final_angle = float(np.rad2deg(np.nanmax(angle[-1]))) if np.any(np.isfinite(angle[-1])) else float("nan")
    final = {"angle_deg": final_angle, "rate_deg_s": float(np.rad2deg(np.max(rate[-1])))}
    note = "" if np.any(np.isfinite(ts.theta_ref)) else "no angle reference: judged on rate only"
    return rate_ok & angle_ok, {"angle_deg": c.angle_tol_deg, "rate_deg_s": c.rate_tol_deg_s}, final, note


def _attitude_part(ts: TimeSeries, c: SettlingCriterion) -> tuple[np.ndarray, dict[str, float], dict[str, float], str]:
    angle = attitude_error_deg(ts)
    rate = np.rad2deg(np.linalg.norm(rate_error_B(ts), axis=1))
    # no angle reference at a tick (rate control only): the reference quaternion is not a command
    no_angle = np.any(np.isnan(ts.theta_ref), axis=1)
    ok = (rate < c.attitude_rate_tol_deg_s) & (no_angle | (angle < c.attitude_tol_deg))
    final = {"angle_deg": float("nan") if no_angle[-1] else float(angle[-1]), "rate_deg_s": float(rate[-1])}
    note = "no attitude reference: judged on rate only" if np.all(no_angle) else ""
    return ok, {"angle_deg": c.attitude_tol_deg, "rate_deg_s": c.attitude_rate_tol_deg_s}, final, note


def _appendage_part(ts: TimeSeries, c: SettlingCriterion) -> tuple[np.ndarray, dict[str, float], dict[str, float], str]:
    tip = peak_tip_deflection_series(ts)
    elastic = ts.energies.get("elastic", np.zeros(len(ts.t)))
    # a tick whose panels or energy were not recorded (NaN) does not count as inside
    ok = (tip < c.tip_deflection_tol_m) & (elastic < c.elastic_energy_tol_j)
    final = {"tip_deflection_m": float(tip[-1]), "elastic_energy_j": float(elastic[-1])}
    note = "" if has_appendages(ts) else "the plant has no appendages (rigid): not judged"
    return ok, {"tip_deflection_m": c.tip_deflection_tol_m, "elastic_energy_j": c.elastic_energy_tol_j}, final, note


def held_interval(t: np.ndarray, ok: np.ndarray, hold_s: float) -> tuple[float, str]:
    """(settle time, note) of a per-tick mask: the start of the final interval inside tolerance
    that reaches the end and lasts at least ``hold_s`` (NaN and why not, otherwise)."""
    sim_time = float(t[-1] - t[0])
    if not ok[-1]:
        return float("nan"), "outside tolerance at the end of the run"
    failing = np.flatnonzero(~ok)
    start = float(t[failing[-1] + 1]) if failing.size else float(t[0])
    held = float(t[-1] - start)
    if held >= hold_s:
        return start, ""
    if sim_time < hold_s:
        return float("nan"), f"run of {sim_time:g} s is shorter than the required hold of {hold_s:g} s"
    return float("nan"), f"within tolerance only for the last {held:g} s (< {hold_s:g} s)"


def _final_text(final: dict[str, float], tolerances: dict[str, float]) -> str:
    units = {"angle_deg": "deg", "rate_deg_s": "deg/s", "tip_deflection_m": "m", "elastic_energy_j": "J"}
    names = {"angle_deg": "angle", "rate_deg_s": "rate", "tip_deflection_m": "tip", "elastic_energy_j": "elastic energy"}
    over = [f"{names[k]} {final[k]:.3g} {units[k]} (tol {tolerances[k]:g})" for k in final
            if not math.isnan(final[k]) and not final[k] < tolerances[k]]
    return ", ".join(over)


def judge(ts: TimeSeries, criterion: SettlingCriterion | None = None) -> tuple[dict[str, dict[str, Any]], np.ndarray]:
    """The ``criteria`` record of a run (module docstring) and the (N,) mask of ticks at which every
    asked part holds."""
    c = criterion or SettlingCriterion()
    asked = {"pseudo_angles": c.judge_pseudo_angles, "attitude": c.judge_attitude,
             "appendages": c.judge_appendages and has_appendages(ts)}
    builders = {"pseudo_angles": _pseudo_angle_part, "attitude": _attitude_part, "appendages": _appendage_part}
    record: dict[str, dict[str, Any]] = {}
    together = np.ones(len(ts.t), dtype=bool)
    for part in PARTS:
        ok, tolerances, final, why = builders[part](ts, c)
        settle, note = held_interval(ts.t, ok, c.hold_s)
        if note and note.startswith("outside"):
            detail = _final_text(final, tolerances)
            note = f"{note}: {detail}" if detail else note
        if part == "appendages" and not has_appendages(ts):
            note = why
        else:
            if why:
                note = f"{why}; {note}" if note else why
            if not asked[part]:
                note = f"not asked by the scenario; {note}" if note else "not asked by the scenario"
        record[part] = {"asked": bool(asked[part]), "met": bool(math.isfinite(settle)), "settle_time_s": settle,
                        "hold_s": float(c.hold_s), "tolerances": dict(tolerances), "final": final, "note": note}
        if asked[part]:
            together &= ok
    return record, together


def verdict(criteria: dict[str, dict[str, Any]], together: np.ndarray, t: np.ndarray, hold_s: float) -> tuple[bool, float, str]:
    """(settled, settle_time_s, note) from the parts: settled when every asked part is met, the
    settle time the start of the final interval in which they all hold; the note names each asked
    part that is not met and why."""
    failed = [part for part in PARTS if criteria[part]["asked"] and not criteria[part]["met"]]
    if failed:
        return False, float("nan"), "; ".join(f"{PART_LABELS[p]} not met ({criteria[p]['note']})" for p in failed)
    settle, note = held_interval(t, together, hold_s)
    if not math.isfinite(settle):
        # each part holds for the hold time, but not together over one final interval
        return False, float("nan"), f"asked parts not held together: {note}"
    return True, settle, ""


def mark_stopped(summary: dict[str, Any], note: str) -> None:
    """A run that stopped early (diverged, integration failure, a ROS fault or a lost plant) is not
    settled whatever its record shows: ``settled`` False, ``settle_time_s`` NaN, ``note`` set, and
    every part not met, its note saying why."""
    summary["settled"] = False
    summary["settle_time_s"] = float("nan")
    summary["note"] = note
    for part in summary.get("criteria", {}).values():
        part["met"] = False
        part["settle_time_s"] = float("nan")
        part["note"] = "the run stopped early" + (f"; {part['note']}" if part.get("note") else "")


def parts_text(summary: dict[str, Any]) -> str:
    """One line of what each part says, for the console: ``attitude met at 31.2 s, appendages not met,
    pseudo angles (not asked) not met``."""
    items = []
    for part, entry in summary.get("criteria", {}).items():
        if part == "appendages" and not entry["asked"] and entry["note"].startswith("the plant has no"):
            continue
        label = PART_LABELS.get(part, part) + ("" if entry["asked"] else " (not asked)")
        state = f"met at {entry['settle_time_s']:.1f} s" if entry["met"] else "not met"
        items.append(f"{label} {state}")
    return ", ".join(items)


def describe(criterion: SettlingCriterion) -> str:
    """The criterion in one sentence, for tables (what "settled" means in them)."""
    parts = []
    if criterion.judge_attitude:
        parts.append(f"attitude error (rotation angle of q_R^-1 q) < {criterion.attitude_tol_deg:g} deg and rate "
                     f"error norm < {criterion.attitude_rate_tol_deg_s:g} deg/s")
    if criterion.judge_appendages:
        parts.append(f"every panel tip deflection < {criterion.tip_deflection_tol_m:g} m and elastic energy < "
                     f"{criterion.elastic_energy_tol_j:g} J (flexible plants)")
    if criterion.judge_pseudo_angles:
        parts.append(f"pseudo angles (the paper's) |omega - omega_R| < {criterion.rate_tol_deg_s:g} deg/s and "
                     f"|theta - theta_R| < {criterion.angle_tol_deg:g} deg per axis")
    return "; ".join(parts) + f"; all held together for the last {criterion.hold_s:g} s or more"


def unjudged(criterion: SettlingCriterion | None, note: str) -> dict[str, dict[str, Any]]:
    """The ``criteria`` record of a run with no recorded tick: every part not met, NaN finals."""
    c = criterion or SettlingCriterion()
    nan = float("nan")
    tolerances = {"pseudo_angles": {"angle_deg": c.angle_tol_deg, "rate_deg_s": c.rate_tol_deg_s},
                  "attitude": {"angle_deg": c.attitude_tol_deg, "rate_deg_s": c.attitude_rate_tol_deg_s},
                  "appendages": {"tip_deflection_m": c.tip_deflection_tol_m, "elastic_energy_j": c.elastic_energy_tol_j}}
    asked = {"pseudo_angles": c.judge_pseudo_angles, "attitude": c.judge_attitude, "appendages": c.judge_appendages}
    return {part: {"asked": bool(asked[part]), "met": False, "settle_time_s": nan, "hold_s": float(c.hold_s),
                   "tolerances": dict(tolerances[part]), "final": {k: nan for k in tolerances[part]}, "note": note}
            for part in PARTS}


def failure_text(summary: dict[str, Any]) -> str:
    """Why a run is not settled, short, for a table cell: each asked part not met with its final
    values over tolerance (``attitude 1.76 deg; appendages tip 0.025 m``), or the note's first words."""
    units = {"angle_deg": "deg", "rate_deg_s": "deg/s", "tip_deflection_m": "m", "elastic_energy_j": "J"}
    names = {"angle_deg": "", "rate_deg_s": "rate ", "tip_deflection_m": "tip ", "elastic_energy_j": "energy "}
    items = []
    for part, entry in summary.get("criteria", {}).items():
        if not entry.get("asked") or entry.get("met"):
            continue
        final, tol = entry.get("final", {}), entry.get("tolerances", {})
        over = [f"{names[k]}{final[k]:.3g} {units[k]}" for k in final
                if final[k] is not None and not math.isnan(final[k]) and not final[k] < tol[k]]
        if over:
            items.append(f"{PART_LABELS.get(part, part)} {', '.join(over)}")
        else:
            note = str(entry.get("note", ""))
            items.append(f"{PART_LABELS.get(part, part)}: {note.split(' (')[0]}" if note else PART_LABELS.get(part, part))
    return "; ".join(items)
