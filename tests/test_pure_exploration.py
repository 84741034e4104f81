"""Pure exploration on a real task, and the measures reported from it."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from polyrl.chain import persistent_walk
from polyrl.explore import make_explorer
from polyrl.explore.trace import action_persistence_length, summarise, visited_area
from polyrl.training.pure_exploration import explore_env


def test_visited_area_counts_distinct_cells():
    points = np.array([[0.01, 0.01], [0.02, 0.04], [0.06, 0.0], [-0.01, 0.0]])
    # Cells of side 0.05: (0, 0) twice, (1, 0), (-1, 0).
    assert visited_area(points, 0.05) == pytest.approx(3 * 0.05**2)


def test_persistence_length_is_measured_within_episodes():
    walks = [
        persistent_walk(
            999, dim=2, persistence_length=0.08, step_size=0.0004, angle_std=0.05, seed=s
        )
        for s in range(4)
    ]
    actions = np.concatenate(walks)
    starts = np.zeros(len(actions), dtype=bool)
    starts[::1000] = True
    # Within episodes the chain's Lp = 0.08 is found; 25% covers the spread of one
    # estimate from 1000 bonds (12 persistence lengths).
    assert action_persistence_length(actions, starts) == pytest.approx(0.08, rel=0.25)
    # Across the jumps between episodes it would not be.
    one = np.zeros(len(actions), dtype=bool)
    one[0] = True
    assert action_persistence_length(actions, one) > 0.12


def test_actions_that_never_move_have_no_persistence_length():
    actions = np.zeros((100, 2))
    assert action_persistence_length(actions, np.eye(1, 100, dtype=bool)[0]) is None


def test_explore_env_drives_swimmer_and_restarts_at_episode_ends():
    env = gymnasium.make("Swimmer-v5", max_episode_steps=100)
    ex = make_explorer("polyrl", low=-1, high=1, dim=2, seed=0)
    ex.reset()
    trace = explore_env(env, ex, 250, rng=np.random.default_rng(0), progress=False)
    assert trace.actions.shape == (250, 2) and trace.states.shape == (250, 8)
    np.testing.assert_array_equal(np.flatnonzero(trace.episode_start), [0, 100, 200])
    jumps = np.linalg.norm(np.diff(trace.actions, axis=0), axis=1)
    # Inside an episode the chain moves by b0 = 0.0004 (or 0 on its first step).
    inside = np.delete(jumps, [99, 199])
    assert inside.max() <= 0.0004 + 1e-12
    summary = summarise(trace, -np.ones(2), np.ones(2))
    assert 0 < summary["action_coverage"] < 0.05
    assert summary["state_area"] > 0
