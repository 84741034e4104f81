"""What one env saw under pure exploration, and the measures reported from it.

The trace is made by ``polyrl.training.pure_exploration.explore_env``; ``polyrl explore``
and the coverage benchmark report ``summarise`` of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from polyrl.checks import require_positive
from polyrl.diagnostics import coverage, persistence_length, radius_of_gyration


@dataclass(frozen=True)
class ExplorationTrace:
    """What one env saw over n steps of pure exploration.

    Attributes:
        actions: (n, d) the actions taken, in the env's action units.
        states: (n, obs_dim) the observation each action was taken in.
        positions: (n, 2) the task's 2-D position at each of those observations (see
            ``polyrl.envs.position_xy``), in its units.
        episode_start: (n,) bool, whether step t began an episode.
    """

    actions: np.ndarray
    states: np.ndarray
    positions: np.ndarray
    episode_start: np.ndarray


def visited_area(points: np.ndarray, cell: float) -> float:
    """Area covered by ``points`` (n, 2): the number of distinct square cells of side
    ``cell`` they fall in, times the cell's area, in squared position units.

    Unlike a fraction of a fixed box, this needs no bound on how far a walk may go, so
    strategies that wander far and ones that stay put are measured on the same scale.
    """
    cell = require_positive("cell", cell)
    x = np.asarray(points, dtype=np.float64)
    cells = np.floor(x / cell).astype(np.int64)
    return float(np.unique(cells, axis=0).shape[0] * cell * cell)


def action_persistence_length(
    actions: np.ndarray, episode_start: np.ndarray, *, as_bonds: bool = False
) -> float | None:
    """The measured persistence length of the actions (n, d).

    With ``as_bonds`` False the actions are the positions of a walk (the first form's
    chain, whose bonds are action differences) and the result is in action units. With
    ``as_bonds`` True the actions are the bonds of a walk (the 2021 form's chain, which
    keeps the direction of the action itself) and the result is in steps: how many
    actions it takes for their direction to be forgotten.

    Measured within each episode (a chain restarts at an episode's end, and the jump to
    its new start is no bond of the walk), then the median over episodes. None when no
    episode has 12 or more bonds of non-zero length, where a persistence length has no
    meaning (a policy action that never changes, for example).
    """
    a = np.asarray(actions, dtype=np.float64)
    starts = np.flatnonzero(np.asarray(episode_start, dtype=bool))
    estimates = []
    for segment in np.split(a, starts[1:]):
        walk = np.cumsum(segment, axis=0) if as_bonds else segment
        if walk.shape[0] < 2:
            continue
        bonds = np.linalg.norm(np.diff(walk, axis=0), axis=1)
        if np.count_nonzero(bonds > 0) < 12:
            continue
        lp = persistence_length(walk)
        estimates.append(lp / np.mean(bonds[bonds > 0]) if as_bonds else lp)
    return float(np.median(estimates)) if estimates else None


def summarise(
    trace: ExplorationTrace, low: np.ndarray, high: np.ndarray, *, cell: float = 0.05
) -> dict[str, float | None]:
    """The numbers ``polyrl explore`` and the coverage benchmark report.

    Returns:
        action_coverage: fraction of the action box visited (20 cells per dimension;
            mean over 2-D projections when d > 3), in [0, 1].
        state_area: ``visited_area`` of the positions at side ``cell``.
        position_rg: radius of gyration of the positions, position units.
        state_rg: radius of gyration of the observation vectors, observation units.
        action_persistence_length: ``action_persistence_length``, action units.
        action_direction_persistence: the same with ``as_bonds``, steps.
    """
    return {
        "action_coverage": coverage(trace.actions, low, high),
        "state_area": visited_area(trace.positions, cell),
        "position_rg": radius_of_gyration(trace.positions),
        "state_rg": radius_of_gyration(trace.states),
        "action_persistence_length": action_persistence_length(trace.actions, trace.episode_start),
        "action_direction_persistence": action_persistence_length(
            trace.actions, trace.episode_start, as_bonds=True
        ),
    }
