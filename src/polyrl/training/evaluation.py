"""Evaluation: the deterministic actor on its own envs, K episodes, their returns; the
first episode filmed where the run captures video."""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from polyrl.envs.making import make_env
from polyrl.envs.rendering import frame_rate, make_filmed_env
from polyrl.settings import LoopConfig
from polyrl.training.environment import flat_obs
from polyrl.training.seeding import next_reset_seed
from polyrl.video import video_file


class Evaluator:
    """K evaluation envs stepped in lockstep, one batched actor call per step.

    The envs are separate from the training env, and each episode starts from a reset
    seeded from the evaluation stream passed to ``evaluate``, so evaluating never changes
    the training run's randomness.

    Args:
        make_env: builds one env (called K times, or K - 1 with ``make_filmed_env``).
        episodes: K >= 1.
        max_steps: steps per episode at most (the paper's 1000); an episode also ends
            when the env terminates or truncates it.
        make_filmed_env: builds env 0 instead, the same env rendering rgb_array frames
            (``polyrl.envs.rendering.make_filmed_env``), where episodes are filmed.
    """

    def __init__(
        self,
        make_env: Callable[[], gym.Env],
        episodes: int,
        max_steps: int,
        make_filmed_env: Callable[[], gym.Env] | None = None,
    ) -> None:
        self.envs = [(make_filmed_env or make_env)()]
        self.envs += [make_env() for _ in range(episodes - 1)]
        self.max_steps = max_steps
        self.can_film = make_filmed_env is not None

    def evaluate(
        self,
        act: Callable[[Any, np.ndarray], Any],
        state: Any,
        rng: np.random.Generator,
        video: Path | None = None,
    ) -> np.ndarray:
        """The undiscounted returns (K,) of K episodes of ``act(state, obs (K, obs_dim))``,
        their resets seeded from ``rng`` (the evaluation stream).

        ``video``: where to write the first episode as an mp4 (``polyrl.video``), a frame
        at its reset and one after each of its steps; only an Evaluator with
        ``make_filmed_env`` films. Filming renders and changes nothing else: the returns
        are those of the same evaluation unfilmed.
        """
        if video is None:
            return self._episodes(act, state, rng, None)
        if not self.can_film:
            raise ValueError("this Evaluator was made without make_filmed_env: it cannot film")
        filmed = self.envs[0]
        with video_file(video, frame_rate(filmed)) as writer:
            return self._episodes(act, state, rng, lambda: writer.write(filmed.render()))

    def _episodes(
        self,
        act: Callable[[Any, np.ndarray], Any],
        state: Any,
        rng: np.random.Generator,
        film: Callable[[], None] | None,
    ) -> np.ndarray:
        """The returns (K,); ``film()`` after env 0's reset and after each of its steps."""
        k = len(self.envs)
        obs = np.stack([flat_obs(env.reset(seed=next_reset_seed(rng))[0]) for env in self.envs])
        if film is not None:
            film()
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
                if i == 0 and film is not None:
                    film()
            if not running.any():
                break
        return returns

    def close(self) -> None:
        for env in self.envs:
            env.close()


def evaluator_for(loop: LoopConfig) -> Evaluator:
    """The Evaluator of a run's loop settings: ``eval_episodes`` envs of its task, env 0
    filming where the run captures video (``capture_video``)."""
    make = functools.partial(make_env, loop.env, loop.env_kwargs, loop.wrappers)
    filmed = functools.partial(make_filmed_env, loop.env, loop.env_kwargs, loop.wrappers)
    return Evaluator(
        make, loop.eval_episodes, loop.eval_max_steps, filmed if loop.capture_video else None
    )


def films(loop: LoopConfig, scheduled: int, last: bool) -> bool:
    """Whether the evaluation due at env step ``scheduled`` (a multiple of ``eval_every``:
    the k-th of the schedule at k * eval_every) is filmed: with ``capture_video``, the
    schedule's first, every ``video_every``-th after it (k = 1, 1 + n, 1 + 2n, ...), and
    the run's ``last`` evaluation."""
    if not loop.capture_video:
        return False
    return last or (scheduled // loop.eval_every - 1) % loop.video_every == 0
