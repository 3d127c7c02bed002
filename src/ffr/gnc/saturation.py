"""Per-axis actuator torque limit."""

from __future__ import annotations

import numpy as np
from ffr.errors import SaturationError



class Saturation:
    """Clip each body-axis torque to [-limit, +limit] (default +/-50 N m, the ESA figure).

    Args:
        limit: N m, a positive scalar (all axes) or per-axis 3-vector; ``inf`` disables a limit.
    """

    def __init__(self, limit: float | np.ndarray = 50.0) -> None:
        arr = np.asarray(limit, dtype=float)
        if arr.ndim == 0:
            arr = np.full(3, float(arr))
        if arr.shape != (3,) or np.any(np.isnan(arr)) or np.any(arr <= 0.0):
            raise SaturationError(f"limit must be a positive scalar or 3-vector in N m (inf allowed); got {limit!r}")
        self.limit = arr

    def apply(self, torque: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(clipped torque, boolean mask of the axes that were clipped).

        An axis counts as saturated when the demand exceeds the limit in magnitude; a demand
        exactly at the limit is passed through unclipped and not flagged.
        """
        demand = np.asarray(torque, dtype=float)
        if demand.shape != (3,) or not np.all(np.isfinite(demand)):
            raise SaturationError(f"torque must be a finite 3-vector in N m; got {torque!r}")
        mask = np.abs(demand) > self.limit
        return np.clip(demand, -self.limit, self.limit), mask
