"""The report's fast IQM and probability of improvement give rliable's values to the last
bit, on scores with and without ties, so that every interval built from them is the one
rliable would give (and a rebuilt report its CSVs byte for byte)."""

from __future__ import annotations

import numpy as np
import pytest
from rliable import metrics

from polyrl.reporting.estimators import improvement_probability, iqm


def _scores(rng: np.random.Generator, runs: int, tasks: int, ties: bool) -> np.ndarray:
    if ties:  # few distinct values: many equal scores, as failed sparse runs give
        return rng.integers(0, 3, size=(runs, tasks)).astype(np.float64)
    return rng.normal(size=(runs, tasks)) * 10.0 ** rng.integers(-2, 4)


@pytest.mark.parametrize("ties", [False, True])
def test_iqm_is_rliables_to_the_last_bit(ties):
    rng = np.random.default_rng(0)
    for runs in range(1, 23):
        for tasks in (1, 3, 6):
            scores = _scores(rng, runs, tasks, ties)
            assert iqm(scores) == metrics.aggregate_iqm(scores)


@pytest.mark.parametrize("ties", [False, True])
def test_the_probability_of_improvement_is_rliables_to_the_last_bit(ties):
    rng = np.random.default_rng(1)
    for n, m in [(1, 1), (2, 5), (5, 5), (10, 7), (20, 20)]:
        for tasks in (1, 4, 11):
            x, y = _scores(rng, n, tasks, ties), _scores(rng, m, tasks, ties)
            assert improvement_probability(x, y) == metrics.probability_of_improvement(x, y)
    same = _scores(rng, 5, 2, ties)  # one method against itself: 0.5, as rliable says
    assert improvement_probability(same, same.copy()) == 0.5
