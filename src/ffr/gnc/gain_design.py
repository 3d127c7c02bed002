"""Per-axis gains from a model inertia, a bandwidth and a damping ratio (pole placement).

Contract:

1. ``design_gains(J, omega_n, zeta, omega_r)`` returns the seven per-axis gain vectors of the
   laws (``pd_kp``, ``pd_kd``, ``ndi_kp``, ``ndi_kd``, ``indi_kp``, ``indi_kd``, ``rate_kr``) that
   put the rigid closed loop of every body axis at natural frequency omega_n and damping ratio
   zeta (full-state laws) and at bandwidth omega_r (rate law); the equations are in its docstring
   and in docs/control.md.
2. The per-axis inertia of the design is ``design_inertia(J)``: the diagonal of the tensor in
   body axes (not its eigenvalues), because the laws act per body axis (see there why).
3. ``GAIN_PRESETS`` holds the paper's two design points (chaser, stack); a scenario may instead
   design from the plant model's inertia (``gain_preset: model``, ``ffr.scenario.factory``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffr.errors import ControlLawError
from ffr.gnc.laws.pd import model_inertia_matrix

J_CHASER = np.array([1521.0, 1322.0, 560.0])      # kg m^2, Eq. (18)
J_STACK = np.array([130521.0, 27282.0, 134251.0])  # kg m^2, Eq. (20)

#: The law gain keys, in the order the docs list them.
GAIN_KEYS = ("pd_kp", "pd_kd", "ndi_kp", "ndi_kd", "indi_kp", "indi_kd", "rate_kr")


@dataclass(frozen=True)
class GainPreset:
    """Design point for one vehicle: model inertia and loop bandwidths (see docs/control.md).

    Attributes:
        inertia: principal moments, kg m^2.
        bandwidth: full-state natural frequency omega_n, rad/s.
        rate_bandwidth: rate-loop bandwidth omega_r (K_r = J omega_r), rad/s.
        damping: damping ratio zeta of the full-state loop.
        switch_threshold_deg_s, return_threshold_deg_s: mode-switch thresholds.
    """

    inertia: np.ndarray
    bandwidth: float
    rate_bandwidth: float
    damping: float
    switch_threshold_deg_s: float
    return_threshold_deg_s: float


# The chaser panel bends at about 0.5 Hz (3.1 rad/s), the stack's first panel mode at >= 0.05 Hz
# (0.31 rad/s): both presets put the loops a decade below their vehicle's first bending mode.
GAIN_PRESETS: dict[str, GainPreset] = {
    "chaser": GainPreset(J_CHASER, bandwidth=0.3, rate_bandwidth=0.3, damping=0.9,
                         switch_threshold_deg_s=2.0, return_threshold_deg_s=4.0),
    "stack": GainPreset(J_STACK, bandwidth=0.03, rate_bandwidth=0.03, damping=0.9,
                        switch_threshold_deg_s=0.2, return_threshold_deg_s=0.4),
}


def design_inertia(inertia: np.ndarray) -> np.ndarray:
    """The per-axis inertia (3,) the gains are designed with: the tensor's diagonal in body axes.

    The laws are per body axis: K_p, K_d, K_r are diagonal in body axes, and the rigid loop of a
    PD law is J e'' + K_d e' + K_p e = 0. With K = k D, D = diag(J_11, J_22, J_33), this is
    D^-1/2 J D^-1/2 u'' + 2 zeta omega_n u' + omega_n^2 u = 0 (u = D^1/2 e), whose modes have
    natural frequency omega_n / sqrt(mu_k) and damping zeta / sqrt(mu_k), mu_k the eigenvalues of
    the normalised tensor D^-1/2 J D^-1/2 (its diagonal is 1, so they average 1). For a diagonal
    tensor every mu_k is 1 and the poles are placed exactly; products of inertia move them by the
    spread of mu. The eigenvalues of J (principal moments) would be the right numbers only for
    gains acting about the principal axes: assigned to the body axes they pair each axis with
    another axis's moment. NDI and INDI gains do not depend on J (those laws use the full tensor).

    Raises:
        ControlLawError: if ``inertia`` is not 3 positive moments or a symmetric positive-definite
            3x3 tensor.
    """
    return np.diag(model_inertia_matrix(inertia, "inertia")).copy()


def design_gains(inertia: np.ndarray, bandwidth: float, damping: float, rate_bandwidth: float) -> dict[str, np.ndarray]:
    """Per-axis gains placing every law's closed-loop poles at omega_n, zeta on each body axis.

    With J the per-axis inertia (``design_inertia``: the diagonal of the tensor in body axes)
    and the rigid-body model:

    * PD (Eq. 27): K_p = J omega_n^2 (N m/rad), K_d = 2 zeta omega_n J (N m s/rad), so
      J s^2 + K_d s + K_p = J (s^2 + 2 zeta omega_n s + omega_n^2);
    * NDI (Eq. 28): K_p = omega_n^2 (1/s^2), K_d = 2 zeta omega_n (1/s);
    * INDI (Eqs. 33-35): K_d = 2 zeta omega_n (inner, 1/s), K_p = omega_n / (2 zeta) (outer,
      1/s), so K_d K_p = omega_n^2; the inner loop is 4 zeta^2 times faster than the outer;
    * rate (P): K_r = J omega_r (N m s/rad), a first-order rate loop s + omega_r.

    Raises:
        ControlLawError: if a bandwidth or the damping is not a finite positive number, or the
            inertia is not a valid tensor.
    """
    j = design_inertia(inertia)
    for name, value in (("bandwidth", bandwidth), ("damping", damping), ("rate_bandwidth", rate_bandwidth)):
        if not (np.isfinite(value) and value > 0.0):
            raise ControlLawError(f"{name} must be a finite positive number; got {value!r}")
    wn, zeta, wr = float(bandwidth), float(damping), float(rate_bandwidth)
    return {
        "pd_kp": j * wn**2,
        "pd_kd": 2.0 * zeta * wn * j,
        "ndi_kp": np.full(3, wn**2),
        "ndi_kd": np.full(3, 2.0 * zeta * wn),
        "indi_kp": np.full(3, wn / (2.0 * zeta)),
        "indi_kd": np.full(3, 2.0 * zeta * wn),
        "rate_kr": j * wr,
    }
