"""Evaluation: the deterministic actor on its own envs, K episodes, their returns."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from polyrl.training.environment import flat_obs
from polyrl.training.seeding import next_reset_seed


class Evaluator:
    """K evaluation envs stepped in lockstep, one batched actor call per step.

    The envs are separate from the training env, and each episode starts from a reset
    seeded from the evaluation stream passed to ``evaluate``, so evaluating never changes
    the training run's randomness.

    Args:
        make_env: builds one env (called K times).
        episodes: K >= 1.
        max_steps: steps per episode at most (the paper's 1000); an episode also ends
            when the env terminates or truncates it.
    """

    def __init__(self, make_env: Callable[[], gym.Env], episodes: int, max_steps: int) -> None:
        self.envs = [make_env() for _ in range(episodes)]
        self.max_steps = max_steps

    def evaluate(
        self, act: Callable[[Any, np.ndarray], Any], state: Any, rng: np.random.Generator
    ) -> np.ndarray:
        """The undiscounted returns (K,) of K episodes of ``act(state, obs (K, obs_dim))``,
        their resets seeded from ``rng`` (the evaluation stream)."""
        k = len(self.envs)
        obs = np.stack([flat_obs(env.reset(seed=next_reset_seed(rng))[0]) for env in self.envs])
        returns = np.zeros(k)
        running = np.ones(k, dtype=bool)
        for _ in range(self.max_steps):
            actions = np.asarray(act(state, obs), dtype=np.float64)
            for i in np.flatnonzero(running):
                next_obs, reward, terminated, truncated, _ = self.envs[i].step(actions[i])
                returns[i] += float(reward)
                obs[i] = flat_obs(next_obs)
                if terminated or truncated:
                    running[i] = False
            if not running.any():
                break
        return returns

    def close(self) -> None:
        for env in self.envs:
            env.close()
