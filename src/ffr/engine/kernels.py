"""Compiled per-step kernels: elastic forces, inertia, quadratic velocity terms and tangents.

Generalised coordinates are absolute interface coordinates: every node n has an inertial position
x_n and an orientation R_n (node -> inertial); its velocity slots are the inertial velocity v_n and
the inertial (spatial) angular velocity w_n, with dR_n/dt = hat(w_n) R_n. Bodies also carry modal
coordinates eta.

Floating frame (exactly invariant under rigid motion): body b's frame is attached to one of its
interface nodes, the frame node a: origin r_b = x_a and axes C_b = R_a S_a^T with the constant offset
S_a = C_b0^T R_a0. A rigid motion (Q, t) of all nodes maps C_b to Q C_b and leaves every local
deformation below unchanged, so no strain and no force can arise from rigid motion.

Local deformations of interface node j in body axes (the position-level form of Eqs. 2-3):
    u_j     = C^T (x_j - x_a) - (X_j - X_a)
    theta_j = log(C^T R_j S_j^T)
and e_b = [u_0, theta_0, ..., u_N-1, theta_N-1, eta_b], with u_a = theta_a = 0 by construction. The
elastic energy is V_b = 1/2 e_b^T K_CB e_b (Eq. 13) and the elastic generalised force is its exact
gradient B_b^T K_CB e_b (the T^T K_CB q term of Eq. 11), with the variations
    d u_j     = C^T (dx_j - dx_a) + hat(d_j) C^T dpsi_a,          d_j = C^T (x_j - x_a)
    d theta_j = Jl^-1(theta_j) C^T (dpsi_j - dpsi_a)
(dpsi: inertial rotation increments, dR = hat(dpsi) R). With s = K_CB e the forces are
    f_xj = C s_uj,  f_psij = C Jl^-T s_thj,  f_xa = -sum f_xj,  f_psia = -sum (x_j - x_a) x f_xj + f_psij.

Inertia: a "mass element" is a constant matrix M_loc on some nodes' velocity blocks (and modes),
expressed in a frame C = R_f S^T that follows one node f. Its kinetic energy is
T = 1/2 w^T Rb M_loc Rb^T w with Rb = blockdiag(C, ..., C, I_k). Lagrange's equations in the
inertial quasi-velocities give
    M_g dw/dt + g = forces,  M_g = Rb M_loc Rb^T,  p = M_g w,
    g_i    = w_f x p_i - (M_g (w_f x w))_i        (from dM_g/dt, 3-blocks i)
    g_rotj += p_rotj x w_j                         (Hamel term of spatial angular velocities)
    g_rotf -= sum_i p_i x w_i                      (-dT/dpsi_f)
For a single rigid node this is exactly Euler's equation J_N dw/dt + w x J_N w = tau; for a
superelement it is its consistent Craig-Bampton mass carried by the floating frame. The paper's
faithful option drops g (undeformed lumped mass, no quadratic velocity terms).

The residual pass works on vectors only (cost linear in the number of elements); matrices are
formed only when the integrator asks for a new iteration matrix.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ffr.geometry.rotations import hat, left_jacobian_inv, logm_so3


class Workspace(NamedTuple):
    """Scratch arrays of assemble for one element (DM = largest local size, NM = most nodes)."""

    e: np.ndarray      #: (DM,) local deformations e_b
    s: np.ndarray      #: (DM,) K e (stress-like local forces)
    wl: np.ndarray     #: (DM,) local velocities
    al: np.ndarray     #: (DM,) local accelerations
    t1: np.ndarray     #: (DM,) scratch vector
    t2: np.ndarray     #: (DM,) scratch vector
    B: np.ndarray      #: (DM, DM) de/dq of a body
    T1: np.ndarray     #: (DM, DM) scratch matrix
    Mg: np.ndarray     #: (DM, DM) mass matrix in inertial axes
    idx: np.ndarray    #: (DM,) int64 global slots of the local rows
    Jw: np.ndarray     #: (NM, 3, 3) Jl^-1(theta_j) per interface node


class Assembled(NamedTuple):
    """The scalars of one evaluation of the equations of motion."""

    elastic: float         #: J, sum of V_b
    kinetic: float         #: J
    damping_power: float   #: W, power dissipated by structural damping


class BodyDeformation(NamedTuple):
    """Local deformations of one superelement and its floating frame."""

    e: np.ndarray          #: (6 nn + k,) interface blocks [u_j (m), theta_j (rad)] then modes
    C: np.ndarray          #: (3, 3) frame axes, body -> inertial


@njit(cache=True)
def make_work(DM, NM):
    """Scratch arrays for assemble (allocated once per stepper call, not per evaluation)."""
    return Workspace(np.zeros(DM), np.zeros(DM), np.zeros(DM), np.zeros(DM), np.zeros(DM), np.zeros(DM),
                     np.zeros((DM, DM)), np.zeros((DM, DM)), np.zeros((DM, DM)), np.zeros(DM, dtype=np.int64),
                     np.zeros((NM, 3, 3)))


@njit(cache=True)
def _mm(A, B, out):
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@njit(cache=True)
def _mmt(A, B, out):
    """out = A B^T."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[j, 0] + A[i, 1] * B[j, 1] + A[i, 2] * B[j, 2]


@njit(cache=True)
def _tmm(A, B, out):
    """out = A^T B."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[0, i] * B[0, j] + A[1, i] * B[1, j] + A[2, i] * B[2, j]


@njit(cache=True)
def _mv(A, v, out, o):
    for i in range(3):
        out[o + i] = A[i, 0] * v[0] + A[i, 1] * v[1] + A[i, 2] * v[2]


@njit(cache=True)
def _tmv(A, v, out, o):
    for i in range(3):
        out[o + i] = A[0, i] * v[0] + A[1, i] * v[1] + A[2, i] * v[2]


@njit(cache=True)
def _matvec(A, v, out, D):
    for i in range(D):
        acc = 0.0
        for j in range(D):
            acc += A[i, j] * v[j]
        out[i] = acc


@njit(cache=True)
def _deformation(x, R, eta, nodes, nn, a, X, S, moff, k, C, e, Jw):
    """Fill C (frame axes), e (local deformations, Eq. 2) and Jw (Jl^-1 of each theta_j)."""
    na = nodes[a]
    _mmt(R[na], S[a], C)
    Q = np.empty((3, 3))
    T = np.empty((3, 3))
    xr = np.empty(3)
    for i in range(6 * nn + k):
        e[i] = 0.0
    for j in range(nn):
        if j == a:
            continue
        nj = nodes[j]
        for c in range(3):
            xr[c] = x[nj, c] - x[na, c]
        _tmv(C, xr, e, 6 * j)
        for c in range(3):
            e[6 * j + c] -= X[j, c] - X[a, c]
        _tmm(C, R[nj], T)
        _mmt(T, S[j], Q)
        th = logm_so3(Q)
        for c in range(3):
            e[6 * j + 3 + c] = th[c]
        Jw[j] = left_jacobian_inv(th)
    for i in range(k):
        e[6 * nn + i] = eta[moff + i]


@njit(cache=True)
def body_deformation(x, R, eta, nodes, nn, frame, X, S, moff, k):
    """Local deformation vector e_b (6 nn + k) and the frame axes C of one superelement."""
    C = np.empty((3, 3))
    e = np.zeros(6 * nn + k)
    Jw = np.zeros((nn, 3, 3))
    _deformation(x, R, eta, nodes, nn, frame, X, S, moff, k, C, e, Jw)
    return BodyDeformation(e, C)


@njit(cache=True)
def _slots(dofs, nodes, nn, n_node_slots, moff, k, idx):
    for j in range(nn):
        for c in range(6):
            idx[6 * j + c] = dofs[nodes[j], c]
    for i in range(k):
        idx[6 * nn + i] = n_node_slots + moff + i


@njit(cache=True)
def _node_force(C, s, Jw, j, fx, fp, tmp):
    """Interface node j's force f_xj = C s_uj and moment f_psij = C Jl^-T s_thj (inertial axes)."""
    _mv(C, s[6 * j:6 * j + 3], fx, 0)
    for c in range(3):
        tmp[c] = Jw[j, 0, c] * s[6 * j + 3] + Jw[j, 1, c] * s[6 * j + 4] + Jw[j, 2, c] * s[6 * j + 5]
    _mv(C, tmp, fp, 0)


@njit(cache=True)
def _body_forces(C, x, nodes, nn, a, k, s, Jw, idx, r):
    """Scatter B^T s into r (s: a stress-like vector in local rows)."""
    na = nodes[a]
    fx = np.empty(3)
    fp = np.empty(3)
    tmp = np.empty(3)
    for j in range(nn):
        if j == a:
            continue
        nj = nodes[j]
        _node_force(C, s, Jw, j, fx, fp, tmp)
        ax = x[nj, 0] - x[na, 0]
        ay = x[nj, 1] - x[na, 1]
        az = x[nj, 2] - x[na, 2]
        mx = ay * fx[2] - az * fx[1]
        my = az * fx[0] - ax * fx[2]
        mz = ax * fx[1] - ay * fx[0]
        for c in range(3):
            r[idx[6 * j + c]] += fx[c]
            r[idx[6 * a + c]] -= fx[c]
            r[idx[6 * j + 3 + c]] += fp[c]
        r[idx[6 * a + 3]] -= fp[0] + mx
        r[idx[6 * a + 4]] -= fp[1] + my
        r[idx[6 * a + 5]] -= fp[2] + mz
    for i in range(k):
        r[idx[6 * nn + i]] += s[6 * nn + i]


@njit(cache=True)
def _body_b(C, x, nodes, nn, a, k, Jw, B):
    """B = de/dq of one body: local rows, local columns (see the module docstring)."""
    D = 6 * nn + k
    for i in range(D):
        for j in range(D):
            B[i, j] = 0.0
    na = nodes[a]
    d = np.empty(3)
    xr = np.empty(3)
    for j in range(nn):
        if j == a:
            continue
        for c in range(3):
            xr[c] = x[nodes[j], c] - x[na, c]
        _tmv(C, xr, d, 0)
        hd = hat(d)
        for r in range(3):
            for c in range(3):
                hdc = hd[r, 0] * C[c, 0] + hd[r, 1] * C[c, 1] + hd[r, 2] * C[c, 2]
                jc = Jw[j, r, 0] * C[c, 0] + Jw[j, r, 1] * C[c, 1] + Jw[j, r, 2] * C[c, 2]
                B[6 * j + r, 6 * j + c] = C[c, r]
                B[6 * j + r, 6 * a + c] = -C[c, r]
                B[6 * j + r, 6 * a + 3 + c] = hdc
                B[6 * j + 3 + r, 6 * j + 3 + c] = jc
                B[6 * j + 3 + r, 6 * a + 3 + c] = -jc
    for i in range(k):
        B[6 * nn + i, 6 * nn + i] = 1.0


@njit(cache=True, inline="always")
def _add_congruence(A, B, coeff, idx, D, T1, S):
    """S[idx, idx] += coeff * B^T A B for a body's D x D local matrix A (T1: D x D scratch)."""
    for i in range(D):
        for j in range(D):
            acc_m = 0.0
            for q in range(D):
                acc_m += A[i, q] * B[q, j]
            T1[i, j] = acc_m
    for i in range(D):
        for j in range(D):
            acc_m = 0.0
            for q in range(D):
                acc_m += B[q, i] * T1[q, j]
            S[idx[i], idx[j]] += coeff * acc_m


@njit(cache=True)
def _rot_blocks(C, v, out, nblk, k, transpose):
    """out = Rb^T v (transpose) or Rb v: rotate each 3-block by C, copy the modal tail."""
    for b in range(nblk):
        o = 3 * b
        v0, v1, v2 = v[o], v[o + 1], v[o + 2]
        for i in range(3):
            if transpose:
                out[o + i] = C[0, i] * v0 + C[1, i] * v1 + C[2, i] * v2
            else:
                out[o + i] = C[i, 0] * v0 + C[i, 1] * v1 + C[i, 2] * v2
    for i in range(k):
        out[3 * nblk + i] = v[3 * nblk + i]


@njit(cache=True)
def assemble(x, R, eta, w, acc, slots, bodies, masses, fl_node, fl_val, want_matrix, cm, cc, ck,
             r_int, f_fol, S, work):
    """One evaluation of the equations of motion at (x, R, eta, w) with accelerations acc.

    slots, bodies, masses: the model's SlotLayout, BodyArrays and MassArrays
    (ffr.engine.compiled_model); work: a Workspace from make_work.

    Fills r_int = M acc + g + f_int + f_damp (inertial, quadratic velocity, elastic and damping
    forces) and f_fol (follower loads: node-frame force/torque fl_val[q] on node fl_node[q] in
    inertial components). If want_matrix, also S = cm M + cc d(r_int)/dw + ck d(r_int - f_fol)/dq
    (the generalised-alpha iteration matrix for cm = 1). Returns an Assembled (elastic energy,
    kinetic energy, damping power).
    """
    e, s, wl, al, t1, t2, B, T1, Mg, idx, Jw = (work.e, work.s, work.wl, work.al, work.t1, work.t2,
                                                work.B, work.T1, work.Mg, work.idx, work.Jw)
    dofs = slots.dofs
    n_node_slots = slots.n_node_slots
    for i in range(r_int.shape[0]):
        r_int[i] = 0.0
        f_fol[i] = 0.0
    if want_matrix:
        S[:, :] = 0.0
    v_el = 0.0
    t_kin = 0.0
    p_damp = 0.0
    C = np.empty((3, 3))
    xr = np.empty(3)

    # ---- superelements: elastic and damping forces --------------------------------------
    for b in range(bodies.n_nodes.shape[0]):
        nn = bodies.n_nodes[b]
        k = bodies.n_modes[b]
        D = 6 * nn + k
        nodes = bodies.nodes[b]
        a = bodies.frame[b]
        na = nodes[a]
        _deformation(x, R, eta, nodes, nn, a, bodies.X[b], bodies.S[b], bodies.modal_offset[b], k, C, e, Jw)
        Kb = bodies.K[b]
        _matvec(Kb, e, s, D)
        acc_v = 0.0
        for i in range(D):
            acc_v += e[i] * s[i]
        v_el += 0.5 * acc_v
        _slots(dofs, nodes, nn, n_node_slots, bodies.modal_offset[b], k, idx)
        _body_forces(C, x, nodes, nn, a, k, s, Jw, idx, r_int)
        if bodies.damped[b]:
            # e_dot = B w: u_dot_j = C^T (v_j - v_a - w_a x (x_j - x_a)), th_dot_j = Jl^-1 C^T (w_j - w_a)
            for i in range(D):
                t1[i] = 0.0
            for j in range(nn):
                if j == a:
                    continue
                nj = nodes[j]
                wa = w[dofs[na, 3:6]]
                for c in range(3):
                    xr[c] = x[nj, c] - x[na, c]
                rel = np.empty(3)
                rel[0] = w[dofs[nj, 0]] - w[dofs[na, 0]] - (wa[1] * xr[2] - wa[2] * xr[1])
                rel[1] = w[dofs[nj, 1]] - w[dofs[na, 1]] - (wa[2] * xr[0] - wa[0] * xr[2])
                rel[2] = w[dofs[nj, 2]] - w[dofs[na, 2]] - (wa[0] * xr[1] - wa[1] * xr[0])
                _tmv(C, rel, t1, 6 * j)
                rw = np.empty(3)
                for c in range(3):
                    rw[c] = w[dofs[nj, 3 + c]] - wa[c]
                tmp = np.empty(3)
                _tmv(C, rw, tmp, 0)
                _mv(Jw[j], tmp, t1, 6 * j + 3)
            for i in range(k):
                t1[6 * nn + i] = w[idx[6 * nn + i]]
            _matvec(bodies.D[b], t1, t2, D)
            for i in range(D):
                p_damp += t1[i] * t2[i]
            _body_forces(C, x, nodes, nn, a, k, t2, Jw, idx, r_int)
        if want_matrix:
            _body_b(C, x, nodes, nn, a, k, Jw, B)
            # B^T K B (and B^T D B) in local indices
            _add_congruence(Kb, B, ck, idx, D, T1, S)
            if bodies.damped[b]:
                _add_congruence(bodies.D[b], B, cc, idx, D, T1, S)
            # geometric part: force directions turn with the frame (dC/dpsi_a), moment arms change;
            # the derivative of Jl^-1 is neglected (second order in the local rotations)
            fx = np.empty(3)
            fp = np.empty(3)
            tmp = np.empty(3)
            for j in range(nn):
                if j == a:
                    continue
                nj = nodes[j]
                _node_force(C, s, Jw, j, fx, fp, tmp)
                hx = hat(fx)
                hp = hat(fp)
                for c in range(3):
                    xr[c] = x[nj, c] - x[na, c]
                ah = hat(xr) @ hx
                for r in range(3):
                    for c in range(3):
                        S[idx[6 * j + r], idx[6 * a + 3 + c]] -= ck * hx[r, c]
                        S[idx[6 * a + r], idx[6 * a + 3 + c]] += ck * hx[r, c]
                        S[idx[6 * j + 3 + r], idx[6 * a + 3 + c]] -= ck * hp[r, c]
                        S[idx[6 * a + 3 + r], idx[6 * j + c]] += ck * hx[r, c]
                        S[idx[6 * a + 3 + r], idx[6 * a + c]] -= ck * hx[r, c]
                        S[idx[6 * a + 3 + r], idx[6 * a + 3 + c]] += ck * (ah[r, c] + hp[r, c])

    # ---- mass elements: inertial and quadratic velocity forces --------------------------
    for m in range(masses.n_nodes.shape[0]):
        nn = masses.n_nodes[m]
        k = masses.n_modes[m]
        D = 6 * nn + k
        nblk = 2 * nn
        nodes = masses.nodes[m]
        nf = nodes[masses.frame[m]]
        _mmt(R[nf], masses.S[m], C)
        _slots(dofs, nodes, nn, n_node_slots, masses.modal_offset[m], k, idx)
        Ml = masses.M[m]
        for i in range(D):
            wl[i] = w[idx[i]]
            al[i] = acc[idx[i]]
        # p = Rb Ml Rb^T w; inertial force Rb Ml Rb^T acc
        _rot_blocks(C, wl, t1, nblk, k, True)
        _matvec(Ml, t1, t2, D)
        tk = 0.0
        for i in range(D):
            tk += t1[i] * t2[i]
        t_kin += 0.5 * tk
        p = np.empty(D)
        _rot_blocks(C, t2, p, nblk, k, False)
        _rot_blocks(C, al, t1, nblk, k, True)
        _matvec(Ml, t1, t2, D)
        _rot_blocks(C, t2, t1, nblk, k, False)
        for i in range(D):
            r_int[idx[i]] += t1[i]
        fr = 6 * masses.frame[m] + 3
        if masses.quadratic[m]:
            wf0, wf1, wf2 = wl[fr], wl[fr + 1], wl[fr + 2]
            # (w_f x w) block by block, then M_g of it
            for blk in range(nblk):
                o = 3 * blk
                al[o] = wf1 * wl[o + 2] - wf2 * wl[o + 1]
                al[o + 1] = wf2 * wl[o] - wf0 * wl[o + 2]
                al[o + 2] = wf0 * wl[o + 1] - wf1 * wl[o]
            for i in range(k):
                al[3 * nblk + i] = 0.0
            _rot_blocks(C, al, t1, nblk, k, True)
            _matvec(Ml, t1, t2, D)
            _rot_blocks(C, t2, t1, nblk, k, False)
            s0 = 0.0
            s1 = 0.0
            s2 = 0.0
            for i in range(D):
                r_int[idx[i]] -= t1[i]
            for blk in range(nblk):
                o = 3 * blk
                p0, p1, p2 = p[o], p[o + 1], p[o + 2]
                w0, w1, w2 = wl[o], wl[o + 1], wl[o + 2]
                # w_f x p_i
                r_int[idx[o]] += wf1 * p2 - wf2 * p1
                r_int[idx[o + 1]] += wf2 * p0 - wf0 * p2
                r_int[idx[o + 2]] += wf0 * p1 - wf1 * p0
                c0 = p1 * w2 - p2 * w1
                c1 = p2 * w0 - p0 * w2
                c2 = p0 * w1 - p1 * w0
                s0 += c0
                s1 += c1
                s2 += c2
                if blk % 2 == 1:
                    r_int[idx[o]] += c0
                    r_int[idx[o + 1]] += c1
                    r_int[idx[o + 2]] += c2
            r_int[idx[fr]] -= s0
            r_int[idx[fr + 1]] -= s1
            r_int[idx[fr + 2]] -= s2
        if want_matrix:
            # M_g explicitly: blocks C Ml C^T
            for i in range(D):
                for j in range(D):
                    T1[i, j] = Ml[i, j]
            for bi in range(nblk):
                for j in range(D):
                    v0, v1, v2 = T1[3 * bi, j], T1[3 * bi + 1, j], T1[3 * bi + 2, j]
                    for r in range(3):
                        Mg[3 * bi + r, j] = C[r, 0] * v0 + C[r, 1] * v1 + C[r, 2] * v2
            for i in range(3 * nblk, D):
                for j in range(D):
                    Mg[i, j] = T1[i, j]
            for bj in range(nblk):
                for i in range(D):
                    v0, v1, v2 = Mg[i, 3 * bj], Mg[i, 3 * bj + 1], Mg[i, 3 * bj + 2]
                    for r in range(3):
                        T1[i, 3 * bj + r] = v0 * C[r, 0] + v1 * C[r, 1] + v2 * C[r, 2]
            for i in range(D):
                for j in range(3 * nblk, D):
                    T1[i, j] = Mg[i, j]
            for i in range(D):
                for j in range(D):
                    Mg[i, j] = T1[i, j]
            for i in range(D):
                for j in range(D):
                    S[idx[i], idx[j]] += cm * Mg[i, j]
            for i in range(D):
                al[i] = acc[idx[i]]
            ma = np.empty(D)
            _matvec(Mg, al, ma, D)
            # d(M_g acc)/dpsi_f = -hat((M_g acc)_b) + M_g hat(acc_b) stacked
            for blk in range(nblk):
                hm = hat(ma[3 * blk:3 * blk + 3])
                for r in range(3):
                    for c in range(3):
                        S[idx[3 * blk + r], idx[fr + c]] -= ck * hm[r, c]
            for bi in range(nblk):
                ha = hat(al[3 * bi:3 * bi + 3])
                for r in range(D):
                    for c in range(3):
                        v = Mg[r, 3 * bi] * ha[0, c] + Mg[r, 3 * bi + 1] * ha[1, c] + Mg[r, 3 * bi + 2] * ha[2, c]
                        S[idx[r], idx[fr + c]] += ck * v
            if masses.quadratic[m] and cc != 0.0:
                pv = np.empty(D)
                _matvec(Mg, wl, pv, D)
                # exact d g / d w (g is quadratic in w); T1 holds the local matrix
                hw = hat(wl[fr:fr + 3])
                for i in range(D):
                    for j in range(D):
                        T1[i, j] = 0.0
                for bi in range(nblk):
                    for j in range(D):
                        for r in range(3):
                            T1[3 * bi + r, j] += hw[r, 0] * Mg[3 * bi, j] + hw[r, 1] * Mg[3 * bi + 1, j] + hw[r, 2] * Mg[3 * bi + 2, j]
                    for i in range(D):
                        for c in range(3):
                            T1[i, 3 * bi + c] -= Mg[i, 3 * bi] * hw[0, c] + Mg[i, 3 * bi + 1] * hw[1, c] + Mg[i, 3 * bi + 2] * hw[2, c]
                for bi in range(nblk):
                    hp = hat(pv[3 * bi:3 * bi + 3])
                    hb = hat(wl[3 * bi:3 * bi + 3])
                    for r in range(3):
                        for c in range(3):
                            T1[3 * bi + r, fr + c] -= hp[r, c]
                            T1[fr + r, 3 * bi + c] -= hp[r, c]
                        for c in range(D):
                            T1[fr + r, c] += hb[r, 0] * Mg[3 * bi, c] + hb[r, 1] * Mg[3 * bi + 1, c] + hb[r, 2] * Mg[3 * bi + 2, c]
                    for rr in range(D):
                        for c in range(3):
                            T1[rr, fr + c] += Mg[rr, 3 * bi] * hb[0, c] + Mg[rr, 3 * bi + 1] * hb[1, c] + Mg[rr, 3 * bi + 2] * hb[2, c]
                    if bi % 2 == 1:
                        for r in range(3):
                            for c in range(D):
                                T1[3 * bi + r, c] -= hb[r, 0] * Mg[3 * bi, c] + hb[r, 1] * Mg[3 * bi + 1, c] + hb[r, 2] * Mg[3 * bi + 2, c]
                            for c in range(3):
                                T1[3 * bi + r, 3 * bi + c] += hp[r, c]
                for i in range(D):
                    for j in range(D):
                        S[idx[i], idx[j]] += cc * T1[i, j]

    # ---- follower loads -----------------------------------------------------------------
    F = np.empty(3)
    Tq = np.empty(3)
    for q in range(fl_node.shape[0]):
        n = fl_node[q]
        _mv(R[n], fl_val[q, 0:3], F, 0)
        _mv(R[n], fl_val[q, 3:6], Tq, 0)
        for c in range(3):
            f_fol[dofs[n, c]] += F[c]
            f_fol[dofs[n, 3 + c]] += Tq[c]
        if want_matrix:
            # d(R f)/dpsi = -hat(R f): the load turns with its node (enters with a minus sign)
            hF = hat(F)
            hT = hat(Tq)
            for r in range(3):
                for c in range(3):
                    S[dofs[n, r], dofs[n, 3 + c]] += ck * hF[r, c]
                    S[dofs[n, 3 + r], dofs[n, 3 + c]] += ck * hT[r, c]
    return Assembled(v_el, t_kin, p_damp)
