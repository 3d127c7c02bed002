"""Hub sensor model: ideal by default; white noise, constant bias and a whole-tick delay on demand."""

from __future__ import annotations

from collections import deque

import numpy as np

from ffr.geometry.attitude import quat_from_rotation_vector, quat_multiply, quat_normalise
from ffr.plant.interface import HubState
from ffr.errors import SensorModelError



def _std(value: float, name: str) -> float:
    if not (np.isfinite(value) and value >= 0.0):
        raise SensorModelError(f"{name} must be a finite standard deviation >= 0; got {value!r}")
    return float(value)


def _bias(value: float | np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise SensorModelError(f"{name} must be a finite scalar or 3-vector; got {value!r}")
    return arr


class SensorModel:
    """Turns the true hub state of each control tick into the measured one.

    The measurement at tick k is the true state of tick k - ``delay_ticks`` (the initial state
    while fewer ticks exist), plus constant biases, plus zero-mean Gaussian white noise drawn
    afresh per tick and axis from a ``numpy`` generator seeded with ``seed``, so a run is
    reproducible. The angle error (bias + noise) is added to the pseudo Euler angles and
    applied to the attitude quaternion as the same small body-frame rotation. The measured
    state keeps the stamp ``t`` of the sample it came from.

    Args:
        rate_noise_std: rad/s, per axis.
        angle_noise_std: rad, per axis.
        accel_noise_std: rad/s^2, per axis (the angular acceleration INDI uses).
        rate_bias: rad/s, scalar or (3,).
        angle_bias: rad, scalar or (3,).
        delay_ticks: whole control ticks, >= 0.
        seed: integer seed of the noise generator.
    """

    def __init__(
        self,
        rate_noise_std: float = 0.0,
        angle_noise_std: float = 0.0,
        accel_noise_std: float = 0.0,
        rate_bias: float | np.ndarray = 0.0,
        angle_bias: float | np.ndarray = 0.0,
        delay_ticks: int = 0,
        seed: int = 0,
    ) -> None:
        self.rate_noise_std = _std(rate_noise_std, "rate_noise_std")
        self.angle_noise_std = _std(angle_noise_std, "angle_noise_std")
        self.accel_noise_std = _std(accel_noise_std, "accel_noise_std")
        self.rate_bias = _bias(rate_bias, "rate_bias")
        self.angle_bias = _bias(angle_bias, "angle_bias")
        if isinstance(delay_ticks, bool) or int(delay_ticks) != delay_ticks or delay_ticks < 0:
            raise SensorModelError(f"delay_ticks must be a whole number of control ticks >= 0; got {delay_ticks!r}")
        self.delay_ticks = int(delay_ticks)
        if isinstance(seed, bool) or int(seed) != seed or seed < 0:
            raise SensorModelError(f"seed must be a non-negative integer; got {seed!r}")
        self.seed = int(seed)
        self.reset()

        self.is_ideal = (
            self.rate_noise_std == 0.0 and self.angle_noise_std == 0.0 and self.accel_noise_std == 0.0
            and not np.any(self.rate_bias) and not np.any(self.angle_bias) and self.delay_ticks == 0
        )  # True when the measurement is the true state unchanged

    def reset(self) -> None:
        """Empty the delay line and re-seed the noise generator."""
        self._rng = np.random.default_rng(self.seed)
        self._history: deque[HubState] = deque(maxlen=self.delay_ticks + 1)

    def measure(self, true_state: HubState) -> HubState:
        """The measured state for this control tick (call exactly once per tick)."""
        if self.is_ideal:
            return true_state.copy()
        self._history.append(true_state.copy())
        sample = self._history[0].copy()
        rate_error = self.rate_bias + self._rng.normal(0.0, 1.0, 3) * self.rate_noise_std
        angle_error = self.angle_bias + self._rng.normal(0.0, 1.0, 3) * self.angle_noise_std
        accel_error = self._rng.normal(0.0, 1.0, 3) * self.accel_noise_std
        sample.omega_BN_B = sample.omega_BN_B + rate_error
        sample.theta_pseudo = sample.theta_pseudo + angle_error
        sample.omega_dot_BN_B = sample.omega_dot_BN_B + accel_error
        sample.q_BN = quat_normalise(quat_multiply(sample.q_BN, quat_from_rotation_vector(angle_error)))
        return sample
