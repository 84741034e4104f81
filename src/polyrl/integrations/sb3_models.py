"""The Stable-Baselines3 classes polyrl trains and loads, and how their updates count.

``AGENTS`` are SB3's own classes, which load a run's model.zip. Training uses their
subclasses with ``RandomStart``, which chooses what acts before the policy does: SB3 acts
uniformly at random during ``learning_starts`` (its one setting for both), where polyrl
keeps ``random_steps`` (uniform actions) apart from ``learning_starts`` (updates).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from sb3_contrib import TRPO
from stable_baselines3 import DDPG, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm

from polyrl.explore import Explorer
from polyrl.integrations import SB3_MODEL
from polyrl.integrations.sb3_learners import SB3_LEARNERS
from polyrl.training.run_dir import RunDirectory

AGENTS: dict[str, type[BaseAlgorithm]] = dict(
    zip(SB3_LEARNERS, (DDPG, TD3, SAC, TRPO), strict=True)
)


class RandomStart:
    """What acts before the policy, in an SB3 off-policy learner (mixed in before it).

    Args:
        warmup: a polyrl strategy acting in the env's action units on the current
            observations during the first steps, in place of uniform actions (SAC-PolyRL);
            ``WarmupEpisodes`` tells it where episodes end.
        random_steps: how many first steps act uniformly at random (or by ``warmup``),
            with actions drawn from ``random_rng``; after them the policy acts (with its
            action noise) whether or not learning has started. None: SB3's own rule,
            random actions during ``learning_starts``.
        random_rng: the Generator of the uniform actions (polyrl's ``random_actions``
            stream).
    """

    def __init__(
        self,
        *args: Any,
        warmup: Explorer | None = None,
        random_steps: int | None = None,
        random_rng: np.random.Generator | None = None,
        **kwargs: Any,
    ) -> None:
        self.warmup = warmup
        self.random_steps = random_steps
        self.random_rng = random_rng if random_rng is not None else np.random.default_rng()
        super().__init__(*args, **kwargs)

    def _sample_action(
        self, learning_starts: int, action_noise: Any = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        start = learning_starts if self.random_steps is None else self.random_steps
        if self.num_timesteps >= start:
            return super()._sample_action(0, action_noise, n_envs)  # the policy acts
        space = self.action_space
        if self.warmup is not None:
            obs = np.asarray(self._last_obs, dtype=np.float64).reshape(n_envs, -1)
            action = self.warmup.act(np.zeros((n_envs, self.warmup.low.shape[0])), obs)
        elif self.random_steps is None:
            return super()._sample_action(learning_starts, action_noise, n_envs)
        else:
            action = self.random_rng.uniform(space.low, space.high, (n_envs, *space.shape))
        action = action.astype(space.dtype)
        return action, self.policy.scale_action(action)


class DDPGRandomStart(RandomStart, DDPG):
    """SB3's DDPG with ``RandomStart``."""


class TD3RandomStart(RandomStart, TD3):
    """SB3's TD3 with ``RandomStart``."""


class SACWithWarmup(RandomStart, SAC):
    """SB3's SAC with ``RandomStart``: its warm-up actions from a polyrl strategy, or
    uniform for ``random_steps``."""


TRAINED: dict[str, type[BaseAlgorithm]] = {
    "sb3-ddpg": DDPGRandomStart,
    "sb3-td3": TD3RandomStart,
    "sb3-sac": SACWithWarmup,
    "sb3-trpo": TRPO,
}


def update_counts(model: BaseAlgorithm) -> tuple[int, int]:
    """(actor updates, critic updates) ``model`` has made so far.

    SB3 counts gradient steps in ``_n_updates``: critic steps for DDPG, TD3 and SAC, of
    which TD3's actor takes one per ``policy_delay``; TRPO counts its policy steps, each
    with ``n_critic_updates`` passes of value-function minibatches over its rollout.
    """
    n = int(model._n_updates)
    if isinstance(model, TRPO):
        rollout = model.n_steps * model.n_envs
        batches = -(-rollout // model.batch_size)
        return n, n * model.n_critic_updates * batches
    return n // int(getattr(model, "policy_delay", 1)), n


def save_model(model: BaseAlgorithm, run_dir: RunDirectory) -> None:
    """Write ``model`` to the run's model.zip atomically: SB3 saves to a temporary name in
    the same folder, which then replaces model.zip.

    polyrl's exploration objects (the action noise, the warm-up strategy, the random
    actions' stream) stay out of the file, so that loading it needs SB3 alone.
    """
    fd, tmp = tempfile.mkstemp(prefix=f".{SB3_MODEL}.", suffix=".zip", dir=run_dir.path)
    os.close(fd)
    try:
        model.save(tmp, exclude=["action_noise", "warmup", "random_rng"])
        os.replace(tmp, run_dir.file(SB3_MODEL))
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
