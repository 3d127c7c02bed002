"""The lower bound on the time to detumble a vehicle with per-axis torque limits.

Derivation. The control torque M (body axes) is the only external torque, so the inertial
angular momentum H of the whole vehicle (hub and panels) obeys dH_N/dt = M_N, and

    d|H|/dt = H_hat . M = H_hat_B . M_B                           (1)

(the dot product does not depend on the frame). With per-axis limits |M_i| <= T_i, the most
negative value of (1) at one instant is -sum_i T_i |H_hat_B,i| (the torque at the corner
-T sign(H_B) of the box). Over all directions of H in the body,

    sum_i T_i |u_i| <= ||T||_2 ||u||_2 = ||T||_2   (Cauchy-Schwarz, equality for u parallel to T),

which is T sqrt(3) for equal limits T, the torque along the box diagonal (T ||H_hat_B||_1 <=
T sqrt(3)). H_hat_B turns during the tumble (and under the control), so the rate T ||H_hat_B||_1
at the initial direction is no bound: the bound uses the largest rate over every direction, which
holds along any trajectory whatever the controller. Integrating (1):

    t >= (|H_0| - |H_end|) / ||T||_2.                              (2)

``detumble_time_bound`` evaluates (2) with H_0 = J omega_0 (the run starts from a rigid rotation
at the initial body rates, J the model's inertia about the hub, panels included) and |H_end| the
largest momentum the rate tolerance admits at rest, ||J||_2 sqrt(3) tol (every axis within tol of
zero; the panels' own elastic momentum is not counted, since a settled run also has its panels
still). For the stack from 3.5 deg/s about all axes at +/-50 N m: |H_0| = 11 559 N m s, bound
133.0 s (133.5 s for |H_end| = 0).

A run is momentum-limited when its reference rate is zero (a detumbling profile), it starts
with a non-zero rate and its torque limits are finite: the settle time of such a run can be put
beside (2). A cell whose bound plus the criterion's hold time exceeds the run length cannot
settle within the run with any controller (``infeasible``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ffr.errors import ClosedLoopError

#: Guidance profiles whose reference rate is zero from the start: detumbling runs.
DETUMBLING_PROFILES = ("detumbling", "detumbling_reorientation")


def detumble_time_bound(initial_momentum: np.ndarray, torque_limit: np.ndarray, residual_momentum: float = 0.0) -> float:
    """(|H_0| - |H_end|) / ||T||_2 in s, the lower bound (2) of the module docstring (>= 0).

    Args:
        initial_momentum: H_0, 3-vector, N m s (any frame: only its norm is used).
        torque_limit: per-axis limits T_i, N m (scalar or 3, finite, positive).
        residual_momentum: |H_end|, the momentum still allowed when the run counts as at rest, N m s.

    Raises:
        ClosedLoopError: if a limit is not finite and positive, or the momentum is not finite.
    """
    h0 = np.asarray(initial_momentum, dtype=float).reshape(3)
    limits = np.asarray(torque_limit, dtype=float)
    limits = np.full(3, float(limits)) if limits.ndim == 0 else limits.reshape(3)
    if not np.all(np.isfinite(h0)):
        raise ClosedLoopError(f"initial_momentum must be a finite 3-vector in N m s; got {initial_momentum!r}")
    if not (np.all(np.isfinite(limits)) and np.all(limits > 0.0)):
        raise ClosedLoopError(f"torque_limit must be finite and positive on every axis (N m); got {torque_limit!r}")
    return max(0.0, float(np.linalg.norm(h0)) - float(residual_momentum)) / float(np.linalg.norm(limits))


def residual_momentum(inertia: np.ndarray, rate_tol_rad_s: float) -> float:
    """The largest |J omega| with every |omega_i| <= tol: at most ||J||_2 sqrt(3) tol (N m s)."""
    return float(np.linalg.norm(np.asarray(inertia, dtype=float).reshape(3, 3), 2)) * math.sqrt(3.0) * float(rate_tol_rad_s)


def bound_record(inertia: np.ndarray, initial_rates_rad_s: np.ndarray, torque_limit: np.ndarray,
                 rate_tol_rad_s: float, duration_s: float, hold_s: float) -> dict[str, Any]:
    """The bound of one run with what it is made of.

    Keys: ``bound_s`` (2), ``bound_no_tolerance_s`` (|H_end| = 0), ``initial_momentum_nms``,
    ``residual_momentum_nms``, ``torque_norm_nm`` (||T||_2), ``initial_direction_time_s``
    (|H_0| / (T . |H_hat_B(0)|): the time if the initial direction held, for comparison only,
    not a bound), ``infeasible`` (bound + hold > run length: no controller settles in the run).
    """
    j = np.asarray(inertia, dtype=float).reshape(3, 3)
    h0 = j @ np.asarray(initial_rates_rad_s, dtype=float).reshape(3)
    limits = np.asarray(torque_limit, dtype=float)
    limits = np.full(3, float(limits)) if limits.ndim == 0 else limits.reshape(3)
    residual = residual_momentum(j, rate_tol_rad_s)
    bound = detumble_time_bound(h0, limits, residual)
    norm = float(np.linalg.norm(h0))
    initial_rate = float(limits @ np.abs(h0 / norm)) if norm > 0.0 else float("nan")
    return {
        "bound_s": bound,
        "bound_no_tolerance_s": detumble_time_bound(h0, limits),
        "initial_momentum_nms": norm,
        "residual_momentum_nms": residual,
        "torque_norm_nm": float(np.linalg.norm(limits)),
        "initial_direction_time_s": norm / initial_rate if norm > 0.0 else 0.0,
        "infeasible": bool(bound + hold_s > duration_s),
    }


def momentum_limited(profile: str, initial_rates: np.ndarray, torque_limit: np.ndarray) -> bool:
    """A detumbling profile, a non-zero initial rate and finite torque limits (module docstring)."""
    limits = np.asarray(torque_limit, dtype=float)
    return (profile in DETUMBLING_PROFILES and bool(np.any(np.asarray(initial_rates, dtype=float) != 0.0))
            and bool(np.all(np.isfinite(limits))))


def add_detumble_bound(summary: dict[str, Any], scenario: Any) -> None:
    """Add ``detumble_bound_s`` and ``settle_to_bound_ratio`` to a run summary (in place).

    Both are NaN (null in summary.json) unless the run is momentum-limited; the ratio is NaN
    unless the run settled. ``detumble_bound`` holds ``bound_record`` of a momentum-limited run.
    ``scenario`` is the ``ffr.scenario.parameters.Scenario`` the run was built from; the inertia is
    the plant model's about the hub (``body_inertia``), the one the plant starts rotating.
    """
    from ffr.scenario.parameters import body_inertia

    config = scenario.plant_config
    guidance = scenario.parameters.get("guidance_node", {})
    guidance = guidance.get("ros__parameters", guidance) or {}
    profile = str(guidance.get("profile", "synchronisation"))
    rates = np.deg2rad(np.asarray(config.initial_rates_deg_s, dtype=float))
    limits = np.asarray(scenario.control.saturation.limit, dtype=float)
    summary["detumble_bound_s"] = float("nan")
    summary["settle_to_bound_ratio"] = float("nan")
    if not momentum_limited(profile, rates, limits):
        return
    record = bound_record(body_inertia(config), rates, limits, math.radians(config.criterion.rate_tol_deg_s),
                          config.duration_s, config.criterion.hold_s)
    summary["detumble_bound"] = record
    summary["detumble_bound_s"] = record["bound_s"]
    settle = summary.get("settle_time_s")
    if summary.get("settled") and settle is not None and math.isfinite(settle) and record["bound_s"] > 0.0:
        summary["settle_to_bound_ratio"] = float(settle) / record["bound_s"]
