"""Where each strategy alone takes the agent: pure exploration, equal budgets, many seeds.

Each strategy drives the task with no learning, through the training loops' own env runner
(``polyrl.training.pure_exploration``), for the same number of steps per seed, with the
parameters a run of it would use. There is no policy, so noise strategies act around a
zero action (in training they act around the actor's action, which moves as it learns);
chain strategies follow their chain, as in their exploration phases.
"""

from __future__ import annotations

from typing import Any

import gymnasium

from polyrl.checks import require_int_at_least
from polyrl.explore import make_explorer
from polyrl.explore.trace import ExplorationTrace
from polyrl.training.pure_exploration import explore_env
from polyrl.training.seeding import Streams


def explore_strategies(
    env_id: str, strategies: dict[str, tuple[str, dict[str, Any]]], steps: int, seeds: int
) -> dict[str, list[ExplorationTrace]]:
    """Traces of ``seeds`` seeds (0 .. seeds-1) of each strategy alone on ``env_id``.

    Args:
        env_id: a task with a 2-D position (``polyrl.envs.position_xy``).
        strategies: label -> (strategy name, its parameters).
        steps: env steps per seed, >= 2.
        seeds: seeds per strategy, >= 1; seed k uses the streams ``polyrl explore --seed
            k`` uses.

    Returns:
        label -> one trace per seed, in seed order.
    """
    steps = require_int_at_least("steps", steps, 2)
    seeds = require_int_at_least("seeds", seeds, 1)
    out: dict[str, list[ExplorationTrace]] = {}
    for label, (name, params) in strategies.items():
        traces = [exploration_trace(env_id, name, params, steps, seed) for seed in range(seeds)]
        out[label] = traces
    return out


def exploration_trace(
    env_id: str, name: str, params: dict[str, Any], steps: int, seed: int
) -> ExplorationTrace:
    """``steps`` steps of strategy ``name`` alone on ``env_id``, on the streams of run seed
    ``seed`` (those ``polyrl explore --seed`` uses)."""
    env = gymnasium.make(env_id)
    try:
        streams = Streams(seed)
        explorer = make_explorer(
            name,
            low=env.action_space.low,
            high=env.action_space.high,
            dim=env.action_space.shape[0],
            seed=streams.generator("explorer"),
            **params,
        )
        explorer.reset()
        return explore_env(env, explorer, steps, rng=streams.generator("env"), progress=False)
    finally:
        env.close()
