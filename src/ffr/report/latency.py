"""Histogram of command latencies for the run report (compact: edges and counts, not every sample)."""
from __future__ import annotations

import numpy as np

#: Bins of the latency histogram: 0.05 ms wide up to the largest latency (at most this many bins).
MAX_BINS = 400
BIN_MS = 0.05


def latency_histogram_ms(latencies_ms: np.ndarray) -> dict[str, list[float] | list[int]]:
    """``{"edges_ms": [...], "counts": [...]}`` of latencies in ms: bins of ``BIN_MS`` from 0 (wider
    when the largest latency needs more than ``MAX_BINS`` of them); empty lists without samples."""
    values = np.asarray(latencies_ms, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {"edges_ms": [], "counts": []}
    top = max(float(np.max(values)), BIN_MS)
    width = max(BIN_MS, top / MAX_BINS)
    edges = np.arange(0.0, top + width, width)
    if edges[-1] < top:
        edges = np.append(edges, edges[-1] + width)
    counts, edges = np.histogram(np.clip(values, 0.0, None), bins=edges)
    return {"edges_ms": [float(e) for e in edges], "counts": [int(c) for c in counts]}
