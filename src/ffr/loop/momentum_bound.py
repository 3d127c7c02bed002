"""Lower bounds on the time to detumble a vehicle with per-axis torque limits.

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

**A tighter bound from the two gyroscopic invariants.** (2) lets the body put H anywhere, but
on a rigid body the gyroscopic term of Euler's equations, dH_B/dt = -(J^-1 H_B) x H_B + M_B, keeps
both |H|^2 and the kinetic energy 2E = H_B^T J^-1 H_B: only the torque changes them
(d|H|^2/dt = 2 H.M, d(2E)/dt = 2 omega.M). So for any alpha the quadratic form

    Q_a = H_B^T A H_B,   A = alpha I - J^-1     (alpha >= the largest eigenvalue of J^-1)
                                                (or A = J^-1 - alpha I, alpha <= the smallest)

is changed by the torque alone, dQ_a/dt = 2 (A H).M, and with A positive semi-definite
(A^1/2 H).(A^1/2 M) <= sqrt(Q_a) sqrt(M^T A M) gives d sqrt(Q_a)/dt >= -r_a,
r_a = max over the corners of the box of sqrt(M^T A M) (a convex form is largest at a vertex):

    t >= (sqrt(Q_a(H_0)) - sqrt(Q_a,end)) / r_a                    (3)

for every alpha; the bound takes the largest over a grid of alpha, and (2) is its limit
alpha -> infinity. With alpha = 1/J_min (the axis of least inertia, s) A has no s component:
that axis's torque cannot change Q, so the momentum the other two axes have to brake is counted
with their torque only. On the stack (J_y = 27 282 kg m^2 against about 130 000 about x and z)
that is the momentum of the x-z face braked at about sqrt(2) T: 161.8 s from 3.5 deg/s about all
axes at +/-50 N m instead of 133.0 s, and 581 s from 3.5 deg/s about z at +/-10 N m (more than the
540 s a 600 s run leaves before its 60 s hold: infeasible). Q_a,end is the largest Q_a with every
body rate within the tolerance (the corners of that box, omega^T J A J omega).

(3) is exact for a rigid vehicle (``--plant rigid``). On the flexible plant the panels also
exchange energy and momentum with the hub; this is neglected (on the stack the panel holds at
most about 0.35 J of elastic energy, the ring of the initial rotation, against 100-550 J of
rotation at the start of the Table 2 cells), so there (3) is the bound of
the rigid vehicle with the same inertia, which the runs are checked against (the bench and the
tests: no run settles faster).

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


def _box_corners(limits: np.ndarray) -> np.ndarray:
    """The 8 corners (+/-l_x, +/-l_y, +/-l_z) of a box, one a row."""
    signs = np.array([[sx, sy, sz] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0) for sz in (-1.0, 1.0)])
    return signs * np.asarray(limits, dtype=float).reshape(1, 3)


def invariant_time_bound(inertia: np.ndarray, initial_momentum_B: np.ndarray, torque_limit: np.ndarray,
                         rate_tol_rad_s: float = 0.0, alphas: int = 64) -> tuple[float, float]:
    """(bound (3) of the module docstring in s, the alpha that gives it in 1/(kg m^2)); >= 0.

    The largest of (3) over ``alphas`` values of alpha on each side (alpha = lambda_max(J^-1) (1 + x)
    and lambda_min(J^-1) (1 - x) for x on a geometric grid from 0 to 1e4, and x = 0 itself);
    (2) without tolerance is not part of it (``bound_record`` takes the larger of the two).

    Args:
        inertia: J, the rigid vehicle's inertia tensor in body axes (3x3, symmetric positive definite), kg m^2.
        initial_momentum_B: H_0 in body axes, N m s (the axes of the torque limits).
        torque_limit: per-axis limits T_i, N m (scalar or 3, finite, positive).
        rate_tol_rad_s: the per-axis rate tolerance at rest (Q_end: the largest Q in that box).

    Raises:
        ClosedLoopError: if J is not symmetric positive definite, or a limit or the momentum is bad.
    """
    j = np.asarray(inertia, dtype=float).reshape(3, 3)
    h0 = np.asarray(initial_momentum_B, dtype=float).reshape(3)
    limits = np.asarray(torque_limit, dtype=float)
    limits = np.full(3, float(limits)) if limits.ndim == 0 else limits.reshape(3)
    if not (np.all(np.isfinite(j)) and np.allclose(j, j.T) and np.all(np.linalg.eigvalsh(j) > 0.0)):
        raise ClosedLoopError(f"inertia must be a symmetric positive definite 3x3 tensor in kg m^2; got {inertia!r}")
    if not np.all(np.isfinite(h0)):
        raise ClosedLoopError(f"initial_momentum_B must be a finite 3-vector in N m s; got {initial_momentum_B!r}")
    if not (np.all(np.isfinite(limits)) and np.all(limits > 0.0)):
        raise ClosedLoopError(f"torque_limit must be finite and positive on every axis (N m); got {torque_limit!r}")
    j_inv = np.linalg.inv(j)
    eig = np.linalg.eigvalsh(j_inv)
    torque_corners = _box_corners(limits)
    rate_corners = _box_corners(np.full(3, float(rate_tol_rad_s)))
    grid = np.concatenate([[0.0], np.geomspace(1e-4, 1e4, int(alphas))])
    best, best_alpha = 0.0, float("inf")
    for side, base in ((1.0, eig[-1]), (-1.0, eig[0])):
        for x in grid:
            alpha = base * (1.0 + side * x)
            a = side * (alpha * np.eye(3) - j_inv)            # positive semi-definite on both sides
            rate = math.sqrt(max(float(np.max(np.einsum("ki,ij,kj->k", torque_corners, a, torque_corners))), 0.0))
            if rate <= 0.0:
                continue
            q0 = float(h0 @ a @ h0)
            q_end = float(np.max(np.einsum("ki,ij,kj->k", rate_corners, j @ a @ j, rate_corners)))
            value = max(0.0, math.sqrt(max(q0, 0.0)) - math.sqrt(max(q_end, 0.0))) / rate
            if value > best:
                best, best_alpha = value, float(alpha)
    return best, best_alpha


def residual_momentum(inertia: np.ndarray, rate_tol_rad_s: float) -> float:
    """The largest |J omega| with every |omega_i| <= tol: at most ||J||_2 sqrt(3) tol (N m s)."""
    return float(np.linalg.norm(np.asarray(inertia, dtype=float).reshape(3, 3), 2)) * math.sqrt(3.0) * float(rate_tol_rad_s)


def bound_record(inertia: np.ndarray, initial_rates_rad_s: np.ndarray, torque_limit: np.ndarray,
                 rate_tol_rad_s: float, duration_s: float, hold_s: float) -> dict[str, Any]:
    """The bound of one run with what it is made of.

    Keys: ``bound_s``, the larger of ``bound_box_s`` (2) and ``bound_invariant_s`` (3) (with
    ``bound_invariant_alpha`` and ``bound_kind``, which of the two it is), ``bound_no_tolerance_s``
    ((2) with |H_end| = 0), ``initial_momentum_nms``,
    ``residual_momentum_nms``, ``torque_norm_nm`` (||T||_2), ``initial_direction_time_s``
    (|H_0| / (T . |H_hat_B(0)|): the time if the initial direction held, for comparison only,
    not a bound), ``infeasible`` (bound_s + hold > run length: no controller settles in the run).
    """
    j = np.asarray(inertia, dtype=float).reshape(3, 3)
    h0 = j @ np.asarray(initial_rates_rad_s, dtype=float).reshape(3)
    limits = np.asarray(torque_limit, dtype=float)
    limits = np.full(3, float(limits)) if limits.ndim == 0 else limits.reshape(3)
    residual = residual_momentum(j, rate_tol_rad_s)
    box = detumble_time_bound(h0, limits, residual)
    invariant, alpha = invariant_time_bound(j, h0, limits, rate_tol_rad_s)
    bound = max(box, invariant)
    norm = float(np.linalg.norm(h0))
    initial_rate = float(limits @ np.abs(h0 / norm)) if norm > 0.0 else float("nan")
    return {
        "bound_s": bound,
        "bound_box_s": box,
        "bound_invariant_s": invariant,
        "bound_invariant_alpha": alpha,
        "bound_kind": "invariant" if invariant > box else "box",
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
