"""A pure-exploration run in its run directory: one strategy alone on one task, its trace
written as a training run's exploration is (``polyrl explore``; a study's coverage runs).

config.json holds the ``ExploreConfig`` and the task's action box, exploration.npz the
trace (actions, states, positions, episode starts) and status.json its summary
(``polyrl.explore.trace.summarise``), all written once the walk is done. The run is short
and keeps no checkpoint: interrupted, it starts over. ``explore_alone`` is the walk
alone, in memory (benchmarks and tests measure with it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from polyrl.envs import position_xy
from polyrl.envs.making import make_env
from polyrl.explore import build_explorer
from polyrl.explore.trace import ExplorationTrace, summarise
from polyrl.settings.explore_config import ExploreConfig
from polyrl.training.pure_exploration import explore_env
from polyrl.training.run_dir import RunDirectory
from polyrl.training.seeding import Streams


@dataclass(frozen=True)
class ExplorationResult:
    """What a pure-exploration run measured.

    Attributes:
        trace: what the env saw.
        summary: ``summarise`` of it (coverage, radius of gyration, persistence).
        low, high: the task's action box, (d,) each.
        wall_time: seconds the steps took.
    """

    trace: ExplorationTrace
    summary: dict[str, Any]
    low: np.ndarray
    high: np.ndarray
    wall_time: float


def explore_alone(config: ExploreConfig, *, progress: bool = False) -> ExplorationResult:
    """Drive ``config.env`` with its strategy alone for ``config.steps`` steps.

    The streams are those a training run of ``config.seed`` gives its strategy and its
    episodes, so a strategy is measured exactly as it trains. A task with no known 2-D
    position is refused (ValueError) before the first step.
    """
    streams = Streams(config.seed)
    env = make_env(config.env, config.env_kwargs, config.wrappers)
    try:
        low = np.asarray(env.action_space.low, dtype=np.float64)
        high = np.asarray(env.action_space.high, dtype=np.float64)
        explorer = build_explorer(
            config.explorer, config.params, low=low, high=high, dim=low.shape[0],
            seed=streams.generator("explorer"),
        )  # fmt: skip
        explorer.reset()
        env.reset(seed=0)
        position_xy(env)  # refuses a task with no known position
        started = time.perf_counter()
        trace = explore_env(
            env, explorer, config.steps, rng=streams.generator("env"), progress=progress
        )
        wall = time.perf_counter() - started
    finally:
        env.close()
    summary = summarise(trace, low, high, cell=config.state_cell)
    return ExplorationResult(trace, summary, low, high, wall)


def run_exploration(
    config: ExploreConfig, run_dir: RunDirectory, *, force: bool = False, progress: bool = True
) -> ExplorationResult:
    """``explore_alone`` into ``run_dir``: refused, nothing written, where it holds a run
    and ``force`` is not set, or where the task or the strategy is refused."""
    if run_dir.holds_run_files() and not force:
        raise ValueError(
            f"--out {str(run_dir.path)!r} holds a run already; choose another directory or "
            "pass --force to overwrite it"
        )
    result = explore_alone(config, progress=progress)
    if force:
        run_dir.clear()
    trace = result.trace
    run_dir.write_config({**config.to_dict(), "action_low": result.low, "action_high": result.high})
    run_dir.write_exploration(
        actions=trace.actions, states=trace.states, positions=trace.positions,
        episode_start=trace.episode_start,
    )  # fmt: skip
    run_dir.write_status(
        "completed", env_step=config.steps, episodes=int(trace.episode_start.sum()),
        wall_time=result.wall_time, sps=config.steps / max(result.wall_time, 1e-9),
        summary=result.summary,
    )  # fmt: skip
    return result
