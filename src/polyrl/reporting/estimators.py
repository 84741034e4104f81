"""The report's two hot statistics, computed to the last bit as rliable computes them, at
a fraction of the cost: the interquartile mean and the probability of improvement.

A report's bootstrap intervals evaluate each statistic on 2,000 resamples of every method
on every task, and rliable's own versions spend nearly all of that time in scipy's
argument handling (``trim_mean``, ``mannwhitneyu``) rather than in the arithmetic. These
take the same steps on the same numbers, so the estimates, and every interval built from
them, are the ones rliable gives (``tests/test_report_estimators.py`` checks them equal):

- IQM: the mean of the middle half of all scores, the 25% cut on each side truncated to
  a whole number of scores, the kept scores found with ``np.partition`` at the two cut
  points (the order its mean sums them in), as ``scipy.stats.trim_mean`` does.
- P(X > Y) on a task: the Mann-Whitney U statistic of X over Y divided by n·m, that is
  the share of pairs (x, y) with x > y, ties counted one half, which is exact in float64
  for the sample sizes of a study; 0.5 where both methods' scores are equal run by run;
  averaged over the tasks.
"""

from __future__ import annotations

import numpy as np

IQM_CUT = 0.25


def iqm(scores: np.ndarray) -> float:
    """The interquartile mean of all of ``scores`` (runs x tasks), as rliable's
    ``aggregate_iqm``."""
    a = np.ravel(np.asarray(scores, dtype=np.float64))
    low = int(IQM_CUT * a.shape[0])
    high = a.shape[0] - low
    kept = np.partition(a, (low, high - 1))[low:high]
    return np.mean(kept)


def improvement_probability(scores_x: np.ndarray, scores_y: np.ndarray) -> float:
    """P(X > Y) averaged over tasks, of (runs_x, tasks) and (runs_y, tasks) scores, as
    rliable's ``probability_of_improvement``."""
    n, m = scores_x.shape[0], scores_y.shape[0]
    per_task = []
    for task in range(scores_x.shape[1]):
        x, y = scores_x[:, task], scores_y[:, task]
        if np.array_equal(x, y):
            per_task.append(0.5)
            continue
        above = np.count_nonzero(x[:, None] > y[None, :])
        tied = np.count_nonzero(x[:, None] == y[None, :])
        per_task.append(np.float64(above + 0.5 * tied) / (n * m))
    return np.mean(per_task)
