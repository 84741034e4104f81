"""VIME's bonus in sb3-contrib's TRPO, as the authors ran it (openai/vime), through SB3's
callback hooks alone: no copy of SB3's rollout loop.

One TRPO iteration with ``VimeBonus`` among its callbacks:

1. ``on_step``, every env step: the transition (s_t, a_t, s_{t+1}) is kept. s_t is
   ``model._last_obs``, which SB3 replaces by the new observations only after the
   callbacks' ``on_step`` (``OnPolicyAlgorithm.collect_rollouts``); a_t is the action the
   env received, ``clipped_actions`` (TRPO's Gaussian sample clipped to the action box,
   what the dynamics saw; the rollout buffer keeps the unclipped sample for the policy's
   log-probabilities); s_{t+1} is ``new_obs``, except where an episode ended, terminated
   or truncated, where it is ``infos[i]["terminal_observation"]``: the true next state, not
   the next episode's first (the released code paired states across episode ends).
2. ``on_rollout_end``, which SB3 (>= 2.2.1; checked on 2.9.2) calls after
   ``rollout_buffer.compute_returns_and_advantage`` and before TRPO's update: once the BNN
   has trained (so never on the first batch), the IG of every transition is computed with
   the posterior and the pool's statistics fixed, normalized by the mean of the last
   ``queue_length`` batch medians, and η times it is added to ``rollout_buffer.rewards``;
   returns and advantages are then computed again (GAE) with the rollout's last values
   and dones. Those are the ``values`` and ``dones`` of ``collect_rollouts``' locals, which
   SB3 hands the callbacks (``update_locals``) just before ``on_rollout_end``: ``values``
   is there the value of the rollout's last ``new_obs``, computed by SB3 for its own
   ``compute_returns_and_advantage``, so the second call sees exactly what the first saw
   and no forward pass of the policy is added.
3. Then the rollout's transitions join the FIFO pool (``pool_size``), and once it holds
   ``min_pool_size`` the BNN trains for ``updates_per_batch`` Adam steps on minibatches of
   it (``polyrl.agents.vime.train``).

The extrinsic rewards are untouched elsewhere: SB3's Monitor records the env's returns,
so the episode returns of metrics.csv stay extrinsic. At a time limit SB3 has already
added γ V(terminal observation) to the buffer's reward; the bonus is added on top.

Randomness: VIME draws only from its JAX key (the run's ``explorer`` stream), never from
torch's or numpy's global generators, so η = 0 trains exactly the plain TRPO run of the
same seed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from polyrl.agents.vime import (
    NormalizerState,
    Pool,
    VimeParams,
    VimeState,
    jitted_vime,
    queue_mean,
    recorded_loss,
)

__all__ = ["RolloutBonus", "VimeBonus", "jitted_vime"]


@dataclass(frozen=True)
class RolloutBonus:
    """What one rollout's bonus was, kept for checks (``VimeBonus.last``).

    Attributes:
        obs, action, next_obs: the rollout's transitions, (n_steps * n_envs, dim) rows in
            the buffer's order (step-major), env units.
        rewards: the buffer's rewards before the bonus, (n_steps, n_envs).
        state: the VIME state the IG was computed with (None: no bonus this rollout).
        key: the JAX key the IG drew from.
        information_gain: IG of each transition (n_steps, n_envs), nats; None: no bonus.
        normalized: IG divided by the normalizer, (n_steps, n_envs); None: no bonus.
        normalizer: the mean of the queued medians it was divided by, nats.
        bonus: η · normalized, added to the rewards (zeros where there was none).
    """

    obs: np.ndarray
    action: np.ndarray
    next_obs: np.ndarray
    rewards: np.ndarray
    state: VimeState | None
    key: Any
    information_gain: np.ndarray | None
    normalized: np.ndarray | None
    normalizer: float | None
    bonus: np.ndarray


class VimeBonus(BaseCallback):
    """VIME's bonus in the rewards of an SB3 on-policy learner's rollouts (TRPO's), as the
    module docstring says.

    Args:
        params: VIME's settings.
        obs_dim, action_dim: the env's flat observation and action sizes.
        key: the JAX PRNG key VIME draws from (its init, its IG, its training).

    The latest rollout's figures, for metrics rows (``metrics``): ``bonus_mean`` and
    ``reward_mean`` (the env's mean reward of the same rollout, reward units),
    ``bonus_normalizer`` (nats), ``model_loss`` (nats), ``bonus_seconds`` (seconds
    per env step, everything the bonus costs: keeping transitions, IG, training, the
    second GAE; the first training's jit compilation included), and ``model_updates``.
    """

    def __init__(self, params: VimeParams, obs_dim: int, action_dim: int, key: Any) -> None:
        super().__init__()
        self.params = params
        self.vime = jitted_vime(obs_dim, action_dim, params)
        key, init_key = jax.random.split(key)
        self.key = key
        self.state: VimeState = self.vime.init(init_key)
        self.queue: NormalizerState = self.vime.normalizer()
        n = params.pool_size
        self.pool = Pool(
            np.zeros((n, obs_dim), np.float32),
            np.zeros((n, action_dim), np.float32),
            np.zeros((n, obs_dim), np.float32),
        )
        self.pool_filled = 0  # rows of the pool that hold transitions
        self._write = 0  # the next row to write (FIFO: the oldest once full)
        self.trained = False  # whether the BNN has trained: no bonus before
        self.batches = 0
        self.model_updates = 0
        self.last: RolloutBonus | None = None
        self._metrics: dict[str, float | None] = dict.fromkeys(
            ("bonus_mean", "reward_mean", "bonus_normalizer", "model_loss", "bonus_seconds")
        )
        self._steps: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._seconds = 0.0

    def metrics(self) -> dict[str, Any]:
        """The latest rollout's figures, as metrics.csv's columns name them."""
        return dict(self._metrics)

    def _on_rollout_start(self) -> None:
        self._steps = []
        self._seconds = 0.0

    def _on_step(self) -> bool:
        start = time.perf_counter()
        obs = np.array(self.model._last_obs, dtype=np.float32)  # the state a_t was taken in
        action = np.array(self.locals["clipped_actions"], dtype=np.float32)
        next_obs = np.array(self.locals["new_obs"], dtype=np.float32)
        dones = np.asarray(self.locals["dones"], dtype=bool)
        for i in np.flatnonzero(dones):  # the reset's observation is no successor of s_t
            next_obs[i] = self.locals["infos"][i]["terminal_observation"]
        n_envs = obs.shape[0]
        self._steps.append(
            (obs.reshape(n_envs, -1), action.reshape(n_envs, -1), next_obs.reshape(n_envs, -1))
        )
        self._seconds += time.perf_counter() - start
        return True

    def _on_rollout_end(self) -> None:
        start = time.perf_counter()
        buffer = self.model.rollout_buffer
        obs, action, next_obs = (
            np.concatenate([s[j] for s in self._steps]) for j in range(3)
        )  # (n_steps * n_envs, dim), step-major as buffer.rewards.reshape(-1)
        rewards = buffer.rewards.copy()
        self.key, ig_key, train_key = jax.random.split(self.key, 3)
        bonus = np.zeros_like(rewards)
        ig = normalized = normalizer = None
        state = self.state if self.trained else None
        if state is not None:
            ig_flat = self.vime.information_gain(state, obs, action, next_obs, ig_key)
            normalized_flat, self.queue = self.vime.normalize(self.queue, ig_flat)
            ig = np.asarray(ig_flat).reshape(rewards.shape)
            normalized = np.asarray(normalized_flat).reshape(rewards.shape)
            if not (np.isfinite(ig).all() and np.isfinite(normalized).all()):
                raise FloatingPointError(
                    f"VIME's information gain diverged at env step {self.num_timesteps}"
                )
            normalizer = queue_mean(self.queue)
            bonus = (self.params.eta * normalized).astype(rewards.dtype)
            buffer.rewards += bonus
            # The rollout's last values and dones, as collect_rollouts computed them.
            buffer.compute_returns_and_advantage(
                last_values=self.locals["values"], dones=self.locals["dones"]
            )
        self.last = RolloutBonus(
            obs, action, next_obs, rewards, state, ig_key, ig, normalized, normalizer, bonus
        )
        self._add_to_pool(obs, action, next_obs)
        loss = None
        if self.pool_filled >= self.params.min_pool_size:
            pool = Pool(*(jnp.asarray(a) for a in self.pool))
            self.state, losses = self.vime.train(self.state, pool, self.pool_filled, train_key)
            losses = np.asarray(losses)
            if not np.isfinite(losses).all():
                raise FloatingPointError(
                    f"VIME's dynamics model diverged at env step {self.num_timesteps}"
                )
            loss = recorded_loss(losses)
            self.trained = True
            self.model_updates += self.params.updates_per_batch
        self.batches += 1
        self._seconds += time.perf_counter() - start
        self._metrics = {
            "bonus_mean": float(bonus.mean()) if state is not None else None,
            "reward_mean": float(rewards.mean()) if state is not None else None,
            "bonus_normalizer": normalizer,
            "model_loss": loss if loss is not None else self._metrics["model_loss"],
            "bonus_seconds": self._seconds / max(rewards.size, 1),
        }

    def _add_to_pool(self, obs: np.ndarray, action: np.ndarray, next_obs: np.ndarray) -> None:
        """Append rows to the FIFO pool, overwriting the oldest once it is full."""
        n = self.params.pool_size
        if obs.shape[0] > n:  # a batch larger than the pool: its last rows alone stay
            obs, action, next_obs = obs[-n:], action[-n:], next_obs[-n:]
        rows = (self._write + np.arange(obs.shape[0])) % n
        for column, values in zip(self.pool, (obs, action, next_obs), strict=True):
            column[rows] = values
        self._write = int((self._write + obs.shape[0]) % n)
        self.pool_filled = min(n, self.pool_filled + obs.shape[0])
