"""Lie-group generalised-alpha integrator (Chung & Hulbert 1993; Arnold & Bruls 2007).

Contract of the compiled stepper `advance`:
1. The state is (x, R, eta) on R^3 x SO(3) per node plus modal coordinates, velocities w (inertial
   v, inertial angular rate, modal rates), true accelerations wd and the algorithmic accelerations a.
2. One step of size h solves the equations of motion at t_{n+1},
       M(q) wd + g(q, w) + f_int(q) + f_damp(q, w) = f_ext(t) + f_fol(q, t)   on the free slots,
   with  q_{n+1} = q_n (+) h (w_n + h (1/2 - beta) a_n + h beta a_{n+1}),
         w_{n+1} = w_n + h ((1 - gamma) a_n + gamma a_{n+1}),
         (1 - alpha_m) a_{n+1} + alpha_m a_n = (1 - alpha_f) wd_{n+1} + alpha_f wd_n,
   where (+) adds translations and left-multiplies rotations by exp(hat(h Delta_psi)).
3. Newton's method on wd_{n+1} with the analytic iteration matrix
       S = M + c_gamma Ct + c_beta Kt,  c_gamma = h gamma (1-alpha_f)/(1-alpha_m),
       c_beta = h^2 beta (1-alpha_f)/(1-alpha_m),
   kept across steps while it still converges fast (modified Newton: the matrix changes only as the
   structure turns, and rebuilding it costs far more than a residual); the step is accepted when
   the largest velocity correction c_gamma |d wd| falls below `tol`.
4. Fixed slots stay at zero velocity; prescribed slots follow their time function exactly, and the
   driving reaction they need is booked as external work (Eq. 16).
5. Energies (Eqs. 12-16) are updated after every step: kinetic, elastic, external work (trapezoidal
   integral of the external power), dissipated (structural damping).
The spectral radius at infinity rho_inf in [0, 1] sets the numerical damping of unresolved
high-frequency modes (1 = none, energy conserving for linear systems; the default 0.9 removes the
stiff axial modes' step-to-step noise while leaving the slow bending modes untouched).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ffr.engine.banded import band_factor, band_solve
from ffr.engine.kernels import assemble, make_work
from ffr.geometry.rotations import expm_so3
from ffr.engine.time_functions import evaluate


def alpha_parameters(rho_inf: float) -> tuple[float, float, float, float]:
    """(alpha_m, alpha_f, beta, gamma) of Chung-Hulbert generalised-alpha for spectral radius rho_inf."""
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError(f"integrator 'rho_inf'={rho_inf!r} must be within [0, 1]")
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    return am, af, beta, gamma


@njit(cache=True)
def _tf_value(kind, par, override, t):
    if kind < 0:
        return override
    return evaluate(kind, par, t)


@njit(cache=True)
def _update_positions(x0, R0, eta0, delta, h, dofs, n_node_slots, x1, R1, eta1):
    nn = x0.shape[0]
    for n in range(nn):
        for c in range(3):
            x1[n, c] = x0[n, c] + h * delta[dofs[n, c]]
        phi = np.empty(3)
        for c in range(3):
            phi[c] = h * delta[dofs[n, 3 + c]]
        R1[n] = expm_so3(phi) @ R0[n]
    for i in range(eta0.shape[0]):
        eta1[i] = eta0[i] + h * delta[n_node_slots + i]


@njit(cache=True)
def _apply_prescribed(t, x1, R1, w1, wd1, dofs, pe_type, pe_node, pe_comp, pe_axis, pe_x0, pe_R0,
                      pe_kind, pe_par, pe_override):
    for p in range(pe_type.shape[0]):
        f = _tf_value(pe_kind[p], pe_par[p], pe_override[p], t)
        n = pe_node[p]
        if pe_type[p] == 0:
            c = pe_comp[p]
            s = dofs[n, c]
            w1[s] = f[1]
            wd1[s] = f[2]
            for m in range(x1.shape[0]):
                if dofs[m, c] == s:
                    x1[m, c] = pe_x0[p] + f[0]
        else:
            ax = pe_axis[p]
            R1[n] = expm_so3(ax * f[0]) @ pe_R0[p]
            for c in range(3):
                w1[dofs[n, 3 + c]] = ax[c] * f[1]
                wd1[dofs[n, 3 + c]] = ax[c] * f[2]


@njit(cache=True)
def _external_loads(t, R, dofs, ndof, ld_node, ld_frame, ld_vec, ld_kind, ld_par, ld_override, ld_win,
                    f_ext, fl_node, fl_val):
    """Inertial loads into f_ext; node-frame (follower) loads into (fl_node, fl_val)."""
    f_ext[:] = 0.0
    nf = 0
    for q in range(ld_node.shape[0]):
        if t < ld_win[q, 0] or t >= ld_win[q, 1]:
            scale = 0.0
        else:
            scale = _tf_value(ld_kind[q], ld_par[q], ld_override[q], t)[0]
        n = ld_node[q]
        if ld_frame[q] == 0:
            for c in range(6):
                f_ext[dofs[n, c]] += scale * ld_vec[q, c]
        else:
            fl_node[nf] = n
            for c in range(6):
                fl_val[nf, c] = scale * ld_vec[q, c]
            nf += 1
    return nf


@njit(cache=True)
def advance(nsteps, t, h, am, af, beta, gamma, tol, max_iter, jac_every,
            x, R, eta, w, wd, a, energy, theta, track_node, jac, jac_age, order, bw,
            dofs, n_node_slots, free,
            eb_nodes, eb_nn, eb_frame, eb_X, eb_S, eb_K, eb_D, eb_moff, eb_k, eb_damped,
            me_nodes, me_nn, me_frame, me_S, me_M, me_moff, me_k, me_quad,
            ld_node, ld_frame, ld_vec, ld_kind, ld_par, ld_override, ld_win,
            pe_type, pe_node, pe_comp, pe_axis, pe_x0, pe_R0, pe_kind, pe_par, pe_override,
            presc_slots, stats, DM, NM):
    """Advance the state in place by nsteps steps of size h from time t; returns the new time.

    Newton's method uses the banded LU factors `jac` of the iteration matrix (free coordinates in
    the band `order`, half-bandwidth bw), kept between calls and rebuilt when it is older than
    `jac_every` steps, when a step needs more than 4 iterations, or
    when jac_age[0] < 0 (no matrix yet). energy = [kinetic, elastic, external_work, dissipated];
    theta accumulates the body-frame rate of track_node (trapezoidal; the pseudo Euler angles of
    Eq. 24). stats = [steps, iterations, max iterations in a step, failures, matrix builds].
    """
    ndof = w.shape[0]
    nfree = free.shape[0]
    work = make_work(DM, NM)
    r_int = np.zeros(ndof)
    f_fol = np.zeros(ndof)
    f_ext = np.zeros(ndof)
    S = np.zeros((ndof, ndof))
    rf = np.zeros(nfree)
    fl_node = np.zeros(ld_node.shape[0], dtype=np.int64)
    fl_val = np.zeros((ld_node.shape[0], 6))
    x1 = x.copy()
    R1 = R.copy()
    eta1 = eta.copy()
    wd1 = wd.copy()
    w1 = np.empty(ndof)
    a1 = np.empty(ndof)
    delta = np.empty(ndof)
    r = np.empty(ndof)
    cg = h * gamma * (1.0 - af) / (1.0 - am)
    cb = h * h * beta * (1.0 - af) / (1.0 - am)
    ca = (1.0 - af) / (1.0 - am)

    # power at the start of the first step (trapezoidal external work and dissipation)
    nfl = _external_loads(t, R, dofs, ndof, ld_node, ld_frame, ld_vec, ld_kind, ld_par, ld_override,
                          ld_win, f_ext, fl_node, fl_val)
    v_el, t_kin, pd_old = assemble(x, R, eta, w, wd, dofs, n_node_slots, eb_nodes, eb_nn, eb_frame,
                                   eb_X, eb_S, eb_K, eb_D, eb_moff, eb_k, eb_damped, me_nodes, me_nn,
                                   me_frame, me_S, me_M, me_moff, me_k, me_quad, fl_node[:nfl],
                                   fl_val[:nfl], False, 1.0, cg, cb, r_int, f_fol, S, work)
    p_old = 0.0
    for i in range(ndof):
        p_old += w[i] * (f_ext[i] + f_fol[i])
    for s in presc_slots:
        p_old += w[s] * (r_int[s] - f_ext[s] - f_fol[s])
    om_old = np.zeros(3)
    if track_node >= 0:
        om_old = R[track_node].T @ w[dofs[track_node, 3:6]]

    for step in range(nsteps):
        t1 = t + h
        for i in range(ndof):
            wd1[i] = wd[i]
        # prescribed slot velocities/accelerations at t1 enter wd1 before the recurrences
        _apply_prescribed(t1, x1, R1, w1, wd1, dofs, pe_type, pe_node, pe_comp, pe_axis, pe_x0,
                          pe_R0, pe_kind, pe_par, pe_override)
        for i in range(ndof):
            a1[i] = ((1.0 - af) * wd1[i] + af * wd[i] - am * a[i]) / (1.0 - am)
        converged = False
        rebuilt = False
        it = 0
        while True:
            for i in range(ndof):
                delta[i] = w[i] + h * (0.5 - beta) * a[i] + h * beta * a1[i]
                w1[i] = w[i] + h * ((1.0 - gamma) * a[i] + gamma * a1[i])
            _update_positions(x, R, eta, delta, h, dofs, n_node_slots, x1, R1, eta1)
            _apply_prescribed(t1, x1, R1, w1, wd1, dofs, pe_type, pe_node, pe_comp, pe_axis, pe_x0,
                              pe_R0, pe_kind, pe_par, pe_override)
            if converged or it >= max_iter:
                break
            nfl = _external_loads(t1, R1, dofs, ndof, ld_node, ld_frame, ld_vec, ld_kind, ld_par,
                                  ld_override, ld_win, f_ext, fl_node, fl_val)
            build = jac_age[0] < 0 or jac_age[0] >= jac_every or (it >= 4 and not rebuilt)
            v_el, t_kin, p_damp = assemble(x1, R1, eta1, w1, wd1, dofs, n_node_slots, eb_nodes, eb_nn,
                                           eb_frame, eb_X, eb_S, eb_K, eb_D, eb_moff, eb_k, eb_damped,
                                           me_nodes, me_nn, me_frame, me_S, me_M, me_moff, me_k,
                                           me_quad, fl_node[:nfl], fl_val[:nfl], build, 1.0, cg, cb,
                                           r_int, f_fol, S, work)
            for i in range(ndof):
                r[i] = r_int[i] - f_ext[i] - f_fol[i]
            if build:
                if not band_factor(S, free, order, bw, jac):
                    stats[3] += 1
                    break
                jac_age[0] = 0
                rebuilt = True
                stats[4] += 1
            for i in range(nfree):
                rf[i] = -r[free[order[i]]]
            band_solve(jac, bw, rf)
            big = 0.0
            for i in range(nfree):
                acc_d = rf[i]
                fi = free[order[i]]
                wd1[fi] += acc_d
                a1[fi] += ca * acc_d
                inc = abs(cg * acc_d)
                if inc > big:
                    big = inc
            it += 1
            if big < tol:
                converged = True
        stats[1] += it
        if it > stats[2]:
            stats[2] = it
        if not converged:
            stats[3] += 1
        jac_age[0] += 1
        # accept (energies and powers from the last evaluation, one correction below tol earlier)
        p_new = 0.0
        for i in range(ndof):
            p_new += w1[i] * (f_ext[i] + f_fol[i])
        for s in presc_slots:
            p_new += w1[s] * r[s]
        energy[0] = t_kin
        energy[1] = v_el
        energy[2] += 0.5 * h * (p_old + p_new)
        energy[3] += 0.5 * h * (pd_old + p_damp)
        p_old = p_new
        pd_old = p_damp
        if track_node >= 0:
            om_new = R1[track_node].T @ w1[dofs[track_node, 3:6]]
            for c in range(3):
                theta[c] += 0.5 * h * (om_old[c] + om_new[c])
            om_old = om_new
        x[:, :] = x1
        R[:, :, :] = R1
        eta[:] = eta1
        w[:] = w1
        wd[:] = wd1
        a[:] = a1
        t = t1
        stats[0] += 1
    return t
