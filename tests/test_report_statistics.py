"""A report's bootstrap intervals depend on their data and seed alone."""

from __future__ import annotations

import numpy as np

from polyrl.reporting.statistics import aggregate, interval_estimates, probability_of_improvement

# Twenty runs with distinct values, so that different resamples give different IQM bounds
# (with five, the bounds take few values and two seeds can agree by chance).
SCORES = np.random.default_rng(3).normal(size=20)


def _draw_from_numpy_global_state() -> None:
    np.random.seed(12345)
    np.random.choice(10, 1000)


def test_an_aggregate_is_the_same_on_every_call_whatever_ran_before_it():
    first = aggregate(SCORES)
    _draw_from_numpy_global_state()
    second = aggregate(SCORES)
    third = aggregate(SCORES)
    assert first == second == third
    assert first.iqm_low < first.iqm < first.iqm_high
    assert aggregate(SCORES, seed=1) != first  # the seed, not a constant, fixes it


def test_a_probability_of_improvement_is_the_same_on_every_call():
    other = np.random.default_rng(4).normal(size=20)
    first = probability_of_improvement(SCORES, other)
    _draw_from_numpy_global_state()
    assert probability_of_improvement(SCORES, other) == first


def test_interval_estimates_leave_numpy_global_state_where_it_was():
    np.random.seed(7)
    expected = np.random.rand(3)
    np.random.seed(7)
    interval_estimates({"m": np.random.default_rng(0).random((5, 3))}, np.mean)
    assert np.array_equal(np.random.rand(3), expected)


def test_several_tasks_resample_the_same_way_on_every_call():
    scores = {
        "a": np.random.default_rng(0).random((5, 4)),
        "b": np.random.default_rng(1).random((5, 4)),
    }
    point, ci = interval_estimates(scores, np.mean)
    _draw_from_numpy_global_state()
    point2, ci2 = interval_estimates(scores, np.mean)
    assert point == point2
    for key in scores:
        assert np.array_equal(ci[key], ci2[key])
        assert ci[key][0] < point[key] < ci[key][1]
