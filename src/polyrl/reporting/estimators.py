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

Two additions make a tie of what is no difference (``docs/results.md``, "Failures are not
wins"); with neither, the estimate is rliable's:

- a tolerance: a pair whose scores differ by at most ``tolerance`` (a task's own, one per
  task) is a tie, one half;
- failures: where a task has a success threshold, a pair of runs that both failed to
  reach it is a tie, one half, whatever their returns (``fail_as_ties`` gives every failed
  run one common score, below every run that reached the goal, so that the bootstrap
  resamples the runs with their failures attached).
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


def improvement_probability(
    scores_x: np.ndarray, scores_y: np.ndarray, tolerance: float | np.ndarray = 0.0
) -> float:
    """P(X > Y) averaged over tasks, of (runs_x, tasks) and (runs_y, tasks) scores; a pair
    within ``tolerance`` (a number, or one per task) of each other counts one half. With
    ``tolerance`` 0, rliable's ``probability_of_improvement`` to the last bit."""
    n, m = scores_x.shape[0], scores_y.shape[0]
    tolerances = np.broadcast_to(np.asarray(tolerance, dtype=np.float64), scores_x.shape[1:])
    per_task = []
    for task in range(scores_x.shape[1]):
        x, y = scores_x[:, task], scores_y[:, task]
        if np.array_equal(x, y):
            per_task.append(0.5)
            continue
        above, tied = _above_and_tied(x, y, tolerances[task])
        per_task.append(np.float64(above + 0.5 * tied) / (n * m))
    return np.mean(per_task)


def _above_and_tied(x: np.ndarray, y: np.ndarray, tolerance: float) -> tuple[int, int]:
    """The pairs (x_i, y_j) with x_i above y_j by more than ``tolerance``, and those within
    it (equal, with 0)."""
    if tolerance == 0.0:  # rliable's comparisons, as they are
        return (
            np.count_nonzero(x[:, None] > y[None, :]),
            np.count_nonzero(x[:, None] == y[None, :]),
        )
    gap = x[:, None] - y[None, :]
    return np.count_nonzero(gap > tolerance), np.count_nonzero(np.abs(gap) <= tolerance)


def fail_as_ties(
    scores_x: np.ndarray, scores_y: np.ndarray, failed_x: np.ndarray, failed_y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(runs, tasks) scores of X and Y with every failed run's score set, task by task, to
    the lowest score of either method there: two failed runs then tie, and a failed run
    still ranks below every run that reached the goal (its score was below the threshold
    they reached), so every other pair compares as before."""
    x, y = np.array(scores_x, dtype=np.float64), np.array(scores_y, dtype=np.float64)
    fx, fy = np.asarray(failed_x, dtype=bool), np.asarray(failed_y, dtype=bool)
    floor = np.minimum(x.min(axis=0), y.min(axis=0))
    return np.where(fx, floor, x), np.where(fy, floor, y)


def pair_counts(
    scores_x: np.ndarray,
    scores_y: np.ndarray,
    failed_x: np.ndarray,
    failed_y: np.ndarray,
    tolerance: float | np.ndarray = 0.0,
) -> tuple[int, int, int]:
    """(pairs, both-fail pairs, tie pairs) of X's and Y's (runs, tasks) scores over every
    task: a both-fail pair is one whose two runs failed, a tie pair one of the others whose
    scores lie within the task's ``tolerance`` of each other."""
    x, y = np.asarray(scores_x, dtype=np.float64), np.asarray(scores_y, dtype=np.float64)
    fx, fy = np.asarray(failed_x, dtype=bool), np.asarray(failed_y, dtype=bool)
    tolerances = np.broadcast_to(np.asarray(tolerance, dtype=np.float64), x.shape[1:])
    both = ties = 0
    for task in range(x.shape[1]):
        failed = fx[:, task, None] & fy[None, :, task]
        tied = np.abs(x[:, task, None] - y[None, :, task]) <= tolerances[task]
        both += int(np.count_nonzero(failed))
        ties += int(np.count_nonzero(tied & ~failed))
    return x.shape[0] * y.shape[0] * x.shape[1], both, ties
