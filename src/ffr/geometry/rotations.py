"""Rotation-group helpers for SO(3): hat map, exponential, logarithm and its Jacobian.

All functions are compiled with numba (set NUMBA_DISABLE_JIT=1 to run them as plain Python).
Rotation matrices map node/body components to inertial components (columns are the axes).
"""
from __future__ import annotations

import numpy as np
from numba import njit



@njit(cache=True)
def hat(v):
    """Skew-symmetric matrix of v, so that hat(v) @ w == cross(v, w)."""
    m = np.zeros((3, 3))
    m[0, 1] = -v[2]
    m[0, 2] = v[1]
    m[1, 0] = v[2]
    m[1, 2] = -v[0]
    m[2, 0] = -v[1]
    m[2, 1] = v[0]
    return m


@njit(cache=True)
def cross(a, b):
    """Cross product of two 3-vectors (compiled, allocation-light)."""
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(cache=True)
def expm_so3(phi):
    """Rodrigues' formula: the rotation matrix exp(hat(phi))."""
    th2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    if th2 < 1e-8:
        a = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        b = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
    else:
        th = np.sqrt(th2)
        a = np.sin(th) / th
        # 1 - cos(th) written as 2 sin^2(th/2): no cancellation for small angles
        sh = np.sin(0.5 * th)
        b = 2.0 * sh * sh / th2
    # I + a K + b K^2 with K^2 = phi phi^T - |phi|^2 I (no matrix product on the hot path)
    r = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            r[i, j] = b * phi[i] * phi[j]
        r[i, i] += 1.0 - b * th2
    r[0, 1] -= a * phi[2]
    r[0, 2] += a * phi[1]
    r[1, 0] += a * phi[2]
    r[1, 2] -= a * phi[0]
    r[2, 0] -= a * phi[1]
    r[2, 1] += a * phi[0]
    return r


@njit(cache=True)
def logm_so3(r):
    """Rotation vector phi with exp(hat(phi)) == r (angle in [0, pi])."""
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    c = 0.5 * (tr - 1.0)
    if c > 1.0:
        c = 1.0
    if c < -1.0:
        c = -1.0
    th = np.arccos(c)
    w = np.empty(3)
    w[0] = r[2, 1] - r[1, 2]
    w[1] = r[0, 2] - r[2, 0]
    w[2] = r[1, 0] - r[0, 1]
    if th < 1e-6:
        # sin(th)/th ~ 1 - th^2/6 near the identity
        return 0.5 * (1.0 + th * th / 6.0) * w
    if np.pi - th < 1e-6:
        # near a half turn the antisymmetric part vanishes: take the axis from the symmetric part
        # symmetric part = c I + (1 - c) n n^T: read the axis off its largest column
        b = 0.5 * (r + r.T)
        i = 0
        if b[1, 1] > b[i, i]:
            i = 1
        if b[2, 2] > b[i, i]:
            i = 2
        axis = b[:, i].copy()
        axis[i] -= c
        axis = axis / np.sqrt(axis @ axis)
        if axis @ w < 0.0:
            axis = -axis
        return th * axis
    return (0.5 * th / np.sin(th)) * w


@njit(cache=True)
def left_jacobian_inv(phi):
    """Inverse left Jacobian of SO(3): d(log R) = Jl^-1(phi) * (dR R^T)^vee, with R = exp(hat(phi))."""
    th2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    if th2 < 2.5e-3:
        # series of (1 - (th/2) cot(th/2)) / th^2: the closed form cancels catastrophically here
        coef = 1.0 / 12.0 + th2 / 720.0 + th2 * th2 / 30240.0
    else:
        th = np.sqrt(th2)
        coef = (1.0 - 0.5 * th / np.tan(0.5 * th)) / th2
    # I - K/2 + coef K^2, K^2 = phi phi^T - |phi|^2 I
    r = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            r[i, j] = coef * phi[i] * phi[j]
        r[i, i] += 1.0 - coef * th2
    r[0, 1] += 0.5 * phi[2]
    r[0, 2] -= 0.5 * phi[1]
    r[1, 0] -= 0.5 * phi[2]
    r[1, 2] += 0.5 * phi[0]
    r[2, 0] += 0.5 * phi[1]
    r[2, 1] -= 0.5 * phi[0]
    return r


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix for a right-handed turn of `angle` rad about the unit vector `axis`."""
    a = np.asarray(axis, dtype=float)
    return expm_so3(a / np.linalg.norm(a) * float(angle))
