"""Aggregate statistics across seeds, computed with rliable.

Interval estimates are percentile bootstrap confidence intervals; rliable's stratified
bootstrap resamples runs within each task. Every estimate draws its resamples from its own
seed, so a report is the same every time it is built from the same runs.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from polyrl.reporting.estimators import fail_as_ties, improvement_probability, iqm

BOOTSTRAP_REPS = 2000
CONFIDENCE = 0.95


def _rliable():
    # rliable imports arch and pandas: slow, and only reports need them.
    from rliable import library as rly
    from rliable import metrics

    return rly, metrics


@dataclass(frozen=True)
class Aggregate:
    """Final-return statistics of one method on one task."""

    n_runs: int
    iqm: float
    iqm_low: float
    iqm_high: float
    median: float
    mean: float


def aggregate(scores: np.ndarray, seed: int = 0) -> Aggregate:
    """IQM with a 95% stratified bootstrap CI, plus median and mean, of (n_runs,) scores."""
    _, metrics = _rliable()
    x = np.asarray(scores, dtype=np.float64).reshape(-1, 1)
    funcs = {
        "iqm": iqm,  # rliable's aggregate_iqm, to the last bit (reporting.estimators)
        # rliable's aggregate_median is the median over tasks of per-task means; within
        # one task the median over runs is wanted.
        "median": np.median,
        "mean": metrics.aggregate_mean,
    }
    point, ci = interval_estimates(
        {"m": x},
        lambda s: np.array([f(s) for f in funcs.values()]),
        seed,
    )
    p, c = point["m"], ci["m"]
    return Aggregate(
        n_runs=x.shape[0],
        iqm=float(p[0]),
        iqm_low=float(c[0, 0]),
        iqm_high=float(c[1, 0]),
        median=float(p[1]),
        mean=float(p[2]),
    )


def probability_of_improvement(
    x: np.ndarray,
    y: np.ndarray,
    seed: int = 0,
    *,
    failed_x: np.ndarray | None = None,
    failed_y: np.ndarray | None = None,
    tolerance: float | np.ndarray = 0.0,
) -> tuple[float, float, float]:
    """P(X > Y) of method X's runs over Y's runs, with its 95% stratified bootstrap CI.

    ``x`` is (n,) or (n, tasks) and ``y`` (m,) or (m, tasks); with several tasks, P is
    averaged over them and runs are resampled within each. ``failed_x`` and ``failed_y``
    (shaped as ``x`` and ``y``), where given, mark the runs that did not reach their task's
    success threshold: a pair of two such runs is a tie. A pair within ``tolerance`` (a
    number, or one per task) is a tie too. With neither, the estimate is rliable's.
    """
    a = np.asarray(x, dtype=np.float64)
    b = np.asarray(y, dtype=np.float64)
    a, b = a.reshape(a.shape[0], -1), b.reshape(b.shape[0], -1)
    if failed_x is not None and failed_y is not None:
        # Failures travel in the scores themselves, so every resample keeps each run's.
        a, b = fail_as_ties(
            a, b,
            np.asarray(failed_x, dtype=bool).reshape(a.shape),
            np.asarray(failed_y, dtype=bool).reshape(b.shape),
        )  # fmt: skip
    tolerances = np.asarray(tolerance, dtype=np.float64)
    if not np.any(tolerances):
        estimate = improvement_probability  # rliable's, to the last bit (reporting.estimators)
    else:

        def estimate(s_x: np.ndarray, s_y: np.ndarray) -> float:
            return improvement_probability(s_x, s_y, tolerances)

    point, ci = interval_estimates({"p": [a, b]}, estimate, seed)
    low, high = np.ravel(ci["p"])
    return float(np.ravel(point["p"])[0]), float(low), float(high)


def mean_band(curves: np.ndarray, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over runs of (n_runs, n_points) curves and its pointwise 95% bootstrap CI."""
    x = np.asarray(curves, dtype=np.float64)
    point, ci = interval_estimates(
        {"c": x},
        lambda s: np.mean(s, axis=0),
        seed,
    )
    return point["c"], ci["c"][0], ci["c"][1]


@contextmanager
def _numpy_global_seed(seed: int) -> Iterator[None]:
    # rliable's stratified bootstraps (1.2) draw their resamples with np.random.choice, from
    # numpy's global state, and never read the RandomState they are handed. Seeding the
    # global state for the call, and restoring it after, makes an interval depend on its
    # data and seed alone, not on what ran before it in the process.
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def interval_estimates(scores: dict, func: Callable, seed: int = 0) -> tuple[dict, dict]:
    """rliable's point estimates and 95% percentile bootstrap CIs of ``func`` on ``scores``.

    ``scores`` maps a key to a (runs, tasks) array, or to a list of such arrays for a
    function of several methods (probability of improvement). Returns (point, interval)
    dicts by key, as rliable's ``get_interval_estimates``; the same scores and seed give the
    same intervals wherever and whenever it is called.
    """
    rly, _ = _rliable()
    with warnings.catch_warnings(), _numpy_global_seed(seed):
        # arch warns that RandomState is deprecated; rliable passes one on.
        warnings.simplefilter("ignore", FutureWarning)
        return rly.get_interval_estimates(
            scores,
            func,
            reps=BOOTSTRAP_REPS,
            confidence_interval_size=CONFIDENCE,
            random_state=np.random.RandomState(seed),
        )
