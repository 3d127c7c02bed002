"""Decimation of a time series for display that never hides a peak (min/max per bucket).

A 600 s run at 1 kHz has 600 001 samples per curve; a plot a few hundred pixels wide shows at
most one value per pixel column, and plain subsampling (every n-th sample) drops a one-sample
spike with probability 1 - 1/n. Instead the samples are split into ``buckets`` runs of equal
length and each run gives its smallest and its largest sample, in their time order: every
extreme of the series is kept, so the envelope the eye sees is exact.
"""
from __future__ import annotations

import numpy as np

#: Buckets per curve in the HTML report: 2 points each, about two per pixel of a wide plot.
DEFAULT_BUCKETS = 2000


def minmax_indices(y: np.ndarray, buckets: int = DEFAULT_BUCKETS) -> np.ndarray:
    """Indices of the samples kept: all when ``len(y) <= 2 * buckets``, else the min and max of
    each of ``buckets`` equal runs, sorted (NaN samples are ignored; an all-NaN run keeps its first).
    """
    y = np.asarray(y, dtype=float)
    n = y.shape[0]
    if buckets < 1:
        raise ValueError(f"buckets = {buckets!r} is not allowed; allowed: an integer >= 1")
    if n <= 2 * buckets:
        return np.arange(n)
    edges = np.linspace(0, n, buckets + 1).astype(np.int64)
    width = int(np.max(np.diff(edges)))
    # pad every run to the same width so that argmin/argmax work on one 2-D array
    index = edges[:-1, None] + np.arange(width)[None, :]
    valid = index < edges[1:, None]
    values = y[np.minimum(index, n - 1)]
    low = np.where(valid & ~np.isnan(values), values, np.inf)
    high = np.where(valid & ~np.isnan(values), values, -np.inf)
    i_low = index[np.arange(buckets), np.argmin(low, axis=1)]
    i_high = index[np.arange(buckets), np.argmax(high, axis=1)]
    kept = np.unique(np.concatenate([i_low, i_high]))
    return kept


def minmax_decimate(t: np.ndarray, y: np.ndarray, buckets: int = DEFAULT_BUCKETS) -> tuple[np.ndarray, np.ndarray]:
    """``(t[kept], y[kept])`` with ``kept = minmax_indices(y, buckets)``."""
    kept = minmax_indices(y, buckets)
    return np.asarray(t)[kept], np.asarray(y)[kept]
