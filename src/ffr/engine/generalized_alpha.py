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

from typing import NamedTuple

import numpy as np
from numba import njit

from ffr.engine.banded import band_factor, band_solve
from ffr.engine.compiled_model import BodyArrays, LoadArrays, MassArrays, PrescribedArrays, SlotLayout
from ffr.engine.kernels import assemble, make_work
from ffr.geometry.rotations import expm_so3
from ffr.engine.time_functions import ACCELERATION, RATE, VALUE, evaluate

# Entries of StepState.energy [J].
ENERGY_KINETIC = 0
ENERGY_ELASTIC = 1
ENERGY_EXTERNAL_WORK = 2
ENERGY_DISSIPATED = 3
N_ENERGIES = 4

# Entries of StepState.stats (running totals since the state was made).
STAT_STEPS = 0              # steps taken
STAT_ITERATIONS = 1         # Newton iterations
STAT_MAX_ITERATIONS = 2     # most Newton iterations in one step
STAT_FAILURES = 3           # steps that did not converge, or a singular iteration matrix
STAT_MATRIX_BUILDS = 4      # iteration matrices built and factorised
N_STATS = 5


class AlphaParameters(NamedTuple):
    """Chung-Hulbert generalised-alpha coefficients."""

    alpha_m: float
    alpha_f: float
    beta: float
    gamma: float


class StepSettings(NamedTuple):
    """What `advance` needs to know about the integration (constant over a call)."""

    h: float                #: s, step size
    alpha_m: float          #: generalised-alpha coefficients (AlphaParameters)
    alpha_f: float
    beta: float
    gamma: float
    tol: float              #: m/s or rad/s: a step is accepted when c_gamma |d wd| < tol
    max_iter: int           #: Newton iterations allowed per step
    jacobian_every: int     #: steps an iteration matrix is reused for
    track_node: int         #: node whose body-frame rate is integrated into theta (-1: none)


class StepState(NamedTuple):
    """The arrays `advance` updates in place (nn nodes, k modes, ndof slots, nfree free slots)."""

    x: np.ndarray           #: (nn, 3) m, inertial node positions
    R: np.ndarray           #: (nn, 3, 3) node -> inertial rotations
    eta: np.ndarray         #: (k,) modal coordinates
    w: np.ndarray           #: (ndof,) velocities: inertial v [m/s], inertial angular rate [rad/s], modal rates
    wd: np.ndarray          #: (ndof,) true accelerations
    a: np.ndarray           #: (ndof,) algorithmic accelerations of generalised-alpha
    energy: np.ndarray      #: (4,) J, indexed by ENERGY_*: kinetic, elastic, external work, dissipated
    theta: np.ndarray       #: (3,) rad, time integral of track_node's body-frame rate (Eq. 24)
    jac: np.ndarray         #: (nfree, 2 bw + 1) banded LU factors of the iteration matrix
    jac_age: np.ndarray     #: (1,) int64: steps since jac was built; < 0: no matrix yet
    stats: np.ndarray       #: (5,) int64, indexed by STAT_*


class StepCounters(NamedTuple):
    """StepState.stats as named integers."""

    steps: int
    newton_iterations: int
    newton_max_per_step: int
    failures: int
    matrix_builds: int

    @classmethod
    def of(cls, stats: np.ndarray) -> "StepCounters":
        return cls(steps=int(stats[STAT_STEPS]), newton_iterations=int(stats[STAT_ITERATIONS]),
                   newton_max_per_step=int(stats[STAT_MAX_ITERATIONS]), failures=int(stats[STAT_FAILURES]),
                   matrix_builds=int(stats[STAT_MATRIX_BUILDS]))


def alpha_parameters(rho_inf: float) -> AlphaParameters:
    """(alpha_m, alpha_f, beta, gamma) of Chung-Hulbert generalised-alpha for spectral radius rho_inf."""
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError(f"integrator 'rho_inf'={rho_inf!r} must be within [0, 1]")
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    return AlphaParameters(am, af, beta, gamma)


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
def _apply_prescribed(t, x1, R1, w1, wd1, dofs, prescribed):
    """Prescribed positions, velocities and accelerations at t (prescribed: PrescribedArrays)."""
    for p in range(prescribed.motion.shape[0]):
        f = _tf_value(prescribed.fn_kind[p], prescribed.fn_params[p], prescribed.fn_override[p], t)
        n = prescribed.node[p]
        if prescribed.motion[p] == 0:
            c = prescribed.component[p]
            s = dofs[n, c]
            w1[s] = f[RATE]
            wd1[s] = f[ACCELERATION]
            for m in range(x1.shape[0]):
                if dofs[m, c] == s:
                    x1[m, c] = prescribed.x0[p] + f[VALUE]
        else:
            ax = prescribed.axis[p]
            R1[n] = expm_so3(ax * f[VALUE]) @ prescribed.R0[p]
            for c in range(3):
                w1[dofs[n, 3 + c]] = ax[c] * f[RATE]
                wd1[dofs[n, 3 + c]] = ax[c] * f[ACCELERATION]


@njit(cache=True)
def _external_loads(t, R, dofs, ndof, loads, f_ext, fl_node, fl_val):
    """Inertial loads into f_ext; node-frame (follower) loads into (fl_node, fl_val); returns their count.

    loads: LoadArrays.
    """
    f_ext[:] = 0.0
    nf = 0
    for q in range(loads.node.shape[0]):
        if t < loads.window[q, 0] or t >= loads.window[q, 1]:
            scale = 0.0
        else:
            scale = _tf_value(loads.fn_kind[q], loads.fn_params[q], loads.fn_override[q], t)[VALUE]
        n = loads.node[q]
        if loads.frame[q] == 0:
            for c in range(6):
                f_ext[dofs[n, c]] += scale * loads.vector[q, c]
        else:
            fl_node[nf] = n
            for c in range(6):
                fl_val[nf, c] = scale * loads.vector[q, c]
            nf += 1
    return nf


@njit(cache=True)
def advance(nsteps, t, settings, state, slots, bodies, masses, loads, prescribed):
    """Advance `state` in place by nsteps steps of size settings.h from time t; returns the new time.

    settings: StepSettings; state: StepState; slots, bodies, masses, loads, prescribed: the
    model's SlotLayout, BodyArrays, MassArrays, LoadArrays and PrescribedArrays
    (ffr.engine.compiled_model).

    Newton's method uses the banded LU factors `state.jac` of the iteration matrix (free
    coordinates in the band order slots.band_order, half-bandwidth slots.bandwidth), kept between
    calls and rebuilt when it is older than `settings.jacobian_every` steps, when a step needs
    more than 4 iterations, or when state.jac_age[0] < 0 (no matrix yet). state.energy and
    state.stats are indexed by ENERGY_* and STAT_*; state.theta accumulates the body-frame rate
    of settings.track_node (trapezoidal; the pseudo Euler angles of Eq. 24).
    """
    h = settings.h
    am = settings.alpha_m
    af = settings.alpha_f
    beta = settings.beta
    gamma = settings.gamma
    tol = settings.tol
    max_iter = settings.max_iter
    jac_every = settings.jacobian_every
    track_node = settings.track_node
    x = state.x
    R = state.R
    eta = state.eta
    w = state.w
    wd = state.wd
    a = state.a
    energy = state.energy
    theta = state.theta
    jac = state.jac
    jac_age = state.jac_age
    stats = state.stats
    dofs = slots.dofs
    n_node_slots = slots.n_node_slots
    free = slots.free
    order = slots.band_order
    bw = slots.bandwidth
    presc_slots = slots.prescribed_slots

    ndof = w.shape[0]
    nfree = free.shape[0]
    work = make_work(slots.max_local_size, slots.max_element_nodes)
    r_int = np.zeros(ndof)
    f_fol = np.zeros(ndof)
    f_ext = np.zeros(ndof)
    S = np.zeros((ndof, ndof))
    rf = np.zeros(nfree)
    fl_node = np.zeros(loads.node.shape[0], dtype=np.int64)
    fl_val = np.zeros((loads.node.shape[0], 6))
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
    nfl = _external_loads(t, R, dofs, ndof, loads, f_ext, fl_node, fl_val)
    ev = assemble(x, R, eta, w, wd, slots, bodies, masses, fl_node[:nfl], fl_val[:nfl], False, 1.0, cg, cb,
                  r_int, f_fol, S, work)
    v_el = ev.elastic
    t_kin = ev.kinetic
    pd_old = ev.damping_power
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
        _apply_prescribed(t1, x1, R1, w1, wd1, dofs, prescribed)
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
            _apply_prescribed(t1, x1, R1, w1, wd1, dofs, prescribed)
            if converged or it >= max_iter:
                break
            nfl = _external_loads(t1, R1, dofs, ndof, loads, f_ext, fl_node, fl_val)
            build = jac_age[0] < 0 or jac_age[0] >= jac_every or (it >= 4 and not rebuilt)
            ev = assemble(x1, R1, eta1, w1, wd1, slots, bodies, masses, fl_node[:nfl], fl_val[:nfl], build,
                          1.0, cg, cb, r_int, f_fol, S, work)
            v_el = ev.elastic
            t_kin = ev.kinetic
            p_damp = ev.damping_power
            for i in range(ndof):
                r[i] = r_int[i] - f_ext[i] - f_fol[i]
            if build:
                if not band_factor(S, free, order, bw, jac):
                    stats[STAT_FAILURES] += 1
                    break
                jac_age[0] = 0
                rebuilt = True
                stats[STAT_MATRIX_BUILDS] += 1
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
        stats[STAT_ITERATIONS] += it
        if it > stats[STAT_MAX_ITERATIONS]:
            stats[STAT_MAX_ITERATIONS] = it
        if not converged:
            stats[STAT_FAILURES] += 1
        jac_age[0] += 1
        # accept (energies and powers from the last evaluation, one correction below tol earlier)
        p_new = 0.0
        for i in range(ndof):
            p_new += w1[i] * (f_ext[i] + f_fol[i])
        for s in presc_slots:
            p_new += w1[s] * r[s]
        energy[ENERGY_KINETIC] = t_kin
        energy[ENERGY_ELASTIC] = v_el
        energy[ENERGY_EXTERNAL_WORK] += 0.5 * h * (p_old + p_new)
        energy[ENERGY_DISSIPATED] += 0.5 * h * (pd_old + p_damp)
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
        stats[STAT_STEPS] += 1
    return t


@njit(cache=True)
def advance_fields(nsteps, t, settings, state, slots, bodies, masses, loads, prescribed):
    """`advance` with each structure given as the plain tuple of its fields, ``tuple(structure)``.

    The same computation (the NamedTuples are rebuilt inside the compiled code, at no cost);
    only the call from Python is cheaper. numba's dispatcher types a plain tuple of arrays several
    times faster than a NamedTuple (about 0.25 against 1.5 us per structure), and the closed loop
    calls the stepper once per control tick of 10 steps, so typing seven NamedTuples per call
    would cost about 8 % of the chaser's stepping time (measured; see docs/engine.md).
    """
    return advance(nsteps, t, StepSettings(*settings), StepState(*state), SlotLayout(*slots), BodyArrays(*bodies),
                   MassArrays(*masses), LoadArrays(*loads), PrescribedArrays(*prescribed))
