"""Banded LU factorisation for the integrator's iteration matrix (cost linear in model size).

The free coordinates are reordered once (reverse Cuthill-McKee on the coupling graph of the
bodies) so the matrix has a small half-bandwidth b; a chain of beam elements has b ~ 6-12 however
long it is. The matrix M + c Ct + c' Kt is dominated by its symmetric positive definite mass and
stiffness parts, so elimination without pivoting is stable; a vanishing pivot is reported.
"""
from __future__ import annotations

import numpy as np
from numba import njit
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import reverse_cuthill_mckee


def band_ordering(free: np.ndarray, couplings: list[np.ndarray]) -> tuple[np.ndarray, int]:
    """(order, half-bandwidth): order[k] is the position in `free` of the k-th banded unknown.

    couplings: for each element, the global slots it couples (all pairs are non-zero).
    """
    n = free.size
    if n == 0:
        return np.zeros(0, dtype=np.int64), 0
    pos = -np.ones(int(max(free.max(), max((c.max() for c in couplings if c.size), default=0))) + 1,
                   dtype=np.int64)
    pos[free] = np.arange(n)
    rows, cols = [np.arange(n)], [np.arange(n)]
    for c in couplings:
        p = pos[c[c < pos.size]]
        p = p[p >= 0]
        if p.size:
            rr, cc = np.meshgrid(p, p, indexing="ij")
            rows.append(rr.ravel())
            cols.append(cc.ravel())
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    graph = csr_matrix((np.ones(r.size), (r, c)), shape=(n, n))
    order = np.asarray(reverse_cuthill_mckee(graph, symmetric_mode=True), dtype=np.int64)
    inv = np.empty(n, dtype=np.int64)
    inv[order] = np.arange(n)
    bw = int(np.max(np.abs(inv[r] - inv[c]))) if r.size else 0
    return order, bw


@njit(cache=True)
def band_factor(S, free, order, bw, lu):
    """LU of S[free, free] (reordered by `order`) in band storage lu[i, bw + j - i]; True if ok."""
    n = order.shape[0]
    for i in range(n):
        fi = free[order[i]]
        for d in range(-bw, bw + 1):
            j = i + d
            if 0 <= j < n:
                lu[i, bw + d] = S[fi, free[order[j]]]
            else:
                lu[i, bw + d] = 0.0
    for k in range(n):
        piv = lu[k, bw]
        if abs(piv) < 1e-300:
            return False
        iend = min(n, k + bw + 1)
        for i in range(k + 1, iend):
            l = lu[i, bw + k - i] / piv
            lu[i, bw + k - i] = l
            if l != 0.0:
                for j in range(k + 1, iend):
                    lu[i, bw + j - i] -= l * lu[k, bw + j - k]
    return True


@njit(cache=True)
def band_solve(lu, bw, x):
    """Solve (LU) x = b in place (b given in x), factors from band_factor."""
    n = x.shape[0]
    for i in range(n):
        acc = x[i]
        for j in range(max(0, i - bw), i):
            acc -= lu[i, bw + j - i] * x[j]
        x[i] = acc
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for j in range(i + 1, min(n, i + bw + 1)):
            acc -= lu[i, bw + j - i] * x[j]
        x[i] = acc / lu[i, bw]
