"""The paper's integration path as a cross-check: the same equations as a first-order ODE for
scipy's variable-order BDF (VODE-like, the paper's Ref. 19) or any solve_ivp method.

State: node positions, node orientations as unit quaternions (scalar last), modal coordinates and
all velocity slots. Accelerations solve M_ff dw_f/dt = (f_ext + f_fol - r_int)_f on the free
slots; fixed and prescribed slots follow their definitions exactly. Slow (Python per evaluation),
so it is meant for short runs that check the generalised-alpha stepper.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ffr.engine.generalized_alpha import _apply_prescribed
from ffr.engine.simulation import Simulation


def _quat_from_matrix(R: np.ndarray) -> np.ndarray:
    from ffr.geometry.attitude import quat_from_rotation_matrix
    return quat_from_rotation_matrix(R)


def _matrix_from_quat(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def integrate(sim: Simulation, t_end: float, method: str = "BDF", rtol: float = 1e-8, atol: float = 1e-10,
              t_eval: np.ndarray | None = None):
    """Integrate sim's model from its current state to t_end with solve_ivp; returns the solution.

    `sim` is left at the final state (positions, rotations, modes, velocities, time).
    """
    m = sim.model
    nn = m.n_nodes
    nm = sim.eta.size
    ndof = m.ndof
    fr = m.free

    def unpack(y):
        x = y[:3 * nn].reshape(nn, 3)
        q = y[3 * nn:7 * nn].reshape(nn, 4)
        eta = y[7 * nn:7 * nn + nm]
        w = y[7 * nn + nm:].copy()
        return x, q, eta, w

    def rhs(t, y):
        x, q, eta, w = unpack(y)
        sim.t = t
        sim.x = x.copy()
        sim.R = np.array([_matrix_from_quat(qq) for qq in q])
        sim.eta = eta.copy()
        wd = np.zeros(ndof)
        _apply_prescribed(t, sim.x, sim.R, w, wd, m.dofs, m.presc_arrays)
        w[m.fixed_slots] = 0.0
        sim.w = w
        sim.wd = wd
        ev = sim._evaluate()
        rhs_f = (ev.f_ext + ev.terms.f_fol - ev.terms.r_int)[fr]
        wd[fr] = np.linalg.solve(ev.terms.M[np.ix_(fr, fr)], rhs_f)
        dy = np.zeros_like(y)
        dx = dy[:3 * nn].reshape(nn, 3)
        dq = dy[3 * nn:7 * nn].reshape(nn, 4)
        for n in range(nn):
            d = m.dofs[n]
            dx[n] = w[d[:3]]
            om = w[d[3:]]
            qv, qw = q[n, :3], q[n, 3]
            dq[n, :3] = 0.5 * (qw * om + np.cross(om, qv))
            dq[n, 3] = -0.5 * om @ qv
        dy[7 * nn:7 * nn + nm] = w[m.n_node_slots:]
        dy[7 * nn + nm:] = wd
        return dy

    y0 = np.concatenate([sim.x.ravel(), np.concatenate([_quat_from_matrix(R) for R in sim.R]),
                         sim.eta, sim.w])
    sol = solve_ivp(rhs, (sim.t, t_end), y0, method=method, rtol=rtol, atol=atol, t_eval=t_eval)
    if not sol.success:
        raise RuntimeError(f"solve_ivp({method}) failed: {sol.message}")
    rhs(sol.t[-1], sol.y[:, -1])
    return sol
