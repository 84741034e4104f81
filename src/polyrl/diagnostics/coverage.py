"""How much of a box a set of points visits: the fraction of occupied grid cells."""

from __future__ import annotations

import itertools

import numpy as np

from polyrl.checks import require_int_at_least

# The most 2-D projections coverage() averages over exactly (d = 91 has 4,095 pairs).
# Beyond, it averages over this many pairs drawn with a fixed seed: each fraction lies in
# [0, 1], so the estimate's standard error is at most 0.5 / sqrt(4096) ≈ 0.008.
MAX_PAIRS = 4096


def _cells(x: np.ndarray, low: np.ndarray, high: np.ndarray, bins: int) -> np.ndarray:
    scaled = (x - low) / (high - low) * bins
    return np.clip(np.floor(scaled), 0, bins - 1).astype(np.int64)


def occupied_fraction(
    points: np.ndarray, low: np.ndarray | float, high: np.ndarray | float, bins: int = 20
) -> float:
    """Fraction of the bins^d cells of the box [low, high] that hold at least one point.

    Points outside the box count in the nearest edge cell.

    Args:
        points: (n, d).
        low: the box's lower bounds, a scalar or (d,).
        high: its upper bounds, likewise.
        bins: cells per dimension.
    """
    x = np.asarray(points, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"points must have shape (n, d), got {x.shape}")
    bins = require_int_at_least("bins", bins, 1)
    d = x.shape[1]
    lo = np.broadcast_to(np.asarray(low, dtype=np.float64), (d,))
    hi = np.broadcast_to(np.asarray(high, dtype=np.float64), (d,))
    if np.any(lo >= hi):
        raise ValueError(f"low must be < high in every dimension, got low={low!r}, high={high!r}")
    cells = _cells(x, lo, hi, bins)
    flat = np.ravel_multi_index(cells.T, (bins,) * d) if d else np.zeros(len(x), dtype=np.int64)
    return float(np.unique(flat).size / bins**d)


def coverage(
    points: np.ndarray, low: np.ndarray | float, high: np.ndarray | float, bins: int = 20
) -> float:
    """Coverage of the box by ``points`` (n, d), in [0, 1].

    For d <= 3 it is the occupied fraction of the full grid of bins^d cells. For d > 3 a
    full grid is too fine to fill, so it is the mean occupied fraction over every 2-D
    projection (all pairs of dimensions), each with bins² cells. Where there are more
    than MAX_PAIRS pairs, the mean is estimated from MAX_PAIRS pairs drawn uniformly (with
    a fixed seed, so the result is reproducible), which keeps the cost O(n d) in d.
    """
    x = np.asarray(points, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"points must have shape (n, d), got {x.shape}")
    d = x.shape[1]
    if d <= 3:
        return occupied_fraction(x, low, high, bins)
    lo = np.broadcast_to(np.asarray(low, dtype=np.float64), (d,))
    hi = np.broadcast_to(np.asarray(high, dtype=np.float64), (d,))
    if d * (d - 1) // 2 <= MAX_PAIRS:
        pairs = list(itertools.combinations(range(d), 2))
    else:
        rng = np.random.default_rng(0)
        first = rng.integers(0, d, MAX_PAIRS)
        # A second dimension uniform over the other d - 1: an unordered pair uniform.
        second = (first + rng.integers(1, d, MAX_PAIRS)) % d
        pairs = list(zip(first.tolist(), second.tolist(), strict=True))
    return float(
        np.mean([occupied_fraction(x[:, list(p)], lo[list(p)], hi[list(p)], bins) for p in pairs])
    )
