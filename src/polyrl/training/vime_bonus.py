"""VIME's bonus in polyrl's plain off-policy loop (DDPG, TD3, SAC): not from the paper.

The authors ran VIME with TRPO (``polyrl.integrations.sb3_vime``); here it is a reward
bonus in the replay buffer of an off-policy learner, the one learner's rewards:

1. Each block of new transitions (the loop's ``train_every`` block), before it enters the
   replay buffer: once the BNN has trained (never before, so the first blocks carry no
   bonus), the IG of each transition is computed with the posterior and the buffer's
   statistics of the last training fixed, normalized by the mean of the last
   ``queue_length`` block medians (``polyrl.agents.vime.normalize``), and η times it is
   the block's bonus (reward units, zeros before the first training).
2. The block enters the buffer with its extrinsic reward and its bonus in columns of
   their own (``polyrl.replay.ReplayState.bonus``); the learner samples r + bonus as
   its reward, its update unchanged.
3. Every ``model_every`` env steps, once the buffer holds ``min_pool_size`` transitions,
   the BNN trains for ``updates_per_batch`` Adam steps on minibatches drawn from the
   buffer's transitions (``polyrl.agents.vime.train``, the buffer as its pool, its
   statistics taken afresh from the buffer's filled rows).

Randomness: VIME draws only from its own JAX key, the run's ``vime`` stream
(``polyrl.training.seeding``), which no other part of the run reads; the inner
strategy acts on the ``explorer`` stream as it would alone. With η = 0 the bonus is 0
exactly, r + 0 is r bit for bit, and the run is the inner strategy's run.

``VimeReward`` is a plain object of arrays, NamedTuples and numbers, so the loop's
checkpoint holds all of it (posterior, Adam state, the buffer's statistics, the queue of
medians, the key, the schedule, the figures of the row being gathered) and a resumed run
goes on exactly.
"""

from __future__ import annotations

import time
from typing import Any

import jax
import numpy as np

from polyrl.agents.base import Batch
from polyrl.agents.vime import Pool, Vime, VimeParams, jitted_vime, queue_mean, recorded_loss
from polyrl.training.divergence import DivergedError
from polyrl.training.run_state import CountedBuffer


class VimeReward:
    """VIME's bonus for one run of the plain loop, as the module docstring says.

    Args:
        params: VIME's settings.
        obs_dim, action_dim: the task's flat observation and action sizes.
        key: the JAX PRNG key of the run's ``vime`` stream (its init, IG and training).

    Attributes:
        model: the BNN's ``VimeState`` (posterior, Adam state, the buffer's statistics).
        queue: the ``NormalizerState`` of the last block medians of IG.
        trained: whether the BNN has trained (no bonus before).
        model_updates: Adam steps of the BNN so far.
        next_training: the env step from which the BNN trains next.
    """

    def __init__(self, params: VimeParams, obs_dim: int, action_dim: int, key: Any) -> None:
        self.params = params
        self.obs_dim, self.action_dim = obs_dim, action_dim
        key, init_key = jax.random.split(key)
        self.key = key
        self.model = self.vime.init(init_key)
        self.queue = self.vime.normalizer()
        self.trained = False
        self.model_updates = 0
        self.next_training = params.model_every
        self.model_loss: float | None = None
        # The row being gathered (``take_metrics``): bonuses, env steps and seconds since
        # the last row, and the normalizer of the last block with a bonus.
        # The env's rewards of the same transitions as the bonuses, for the bonus's share.
        self.bonus_sum, self.reward_sum, self.bonus_count = 0.0, 0.0, 0
        self.steps, self.seconds = 0, 0.0
        self.normalizer: float | None = None

    @property
    def vime(self) -> Vime:
        """The core's jitted functions for this model (shared within the process)."""
        return jitted_vime(self.obs_dim, self.action_dim, self.params)

    def block_bonus(self, batch: Batch, env_step: int) -> np.ndarray:
        """The bonus of each transition of ``batch`` (N,), float32 reward units: η times
        its normalized IG once the BNN has trained, zeros before; ``env_step`` is for the
        message of a non-finite IG. Waits for the IG (its cost is measured whole)."""
        start = time.perf_counter()
        n = int(batch.reward.shape[0])
        if self.trained:
            self.key, key = jax.random.split(self.key)
            normalized, self.queue = self.vime.normalized_gain(
                self.model, self.queue, batch.obs, batch.action, batch.next_obs, key
            )
            normalized = np.asarray(normalized)
            if not np.isfinite(normalized).all():
                raise DivergedError(env_step, "VIME's information gain")
            bonus = (self.params.eta * normalized).astype(np.float32)
            self.bonus_sum += float(bonus.sum(dtype=np.float64))
            self.reward_sum += float(np.asarray(batch.reward).sum(dtype=np.float64))
            self.bonus_count += n
            self.normalizer = queue_mean(self.queue)
        else:
            bonus = np.zeros(n, np.float32)
        self.steps += n
        self.seconds += time.perf_counter() - start
        return bonus

    def train_on(self, buffer: CountedBuffer, env_step: int) -> None:
        """Train the BNN on ``buffer``'s transitions where the schedule says so: from
        ``next_training`` on, once the buffer holds ``min_pool_size``. ``env_step``: env
        steps taken, every transition of them in ``buffer``. Waits for the training."""
        if env_step < self.next_training or buffer.count < self.params.min_pool_size:
            return
        start = time.perf_counter()
        self.key, key = jax.random.split(self.key)
        data = buffer.data
        # A buffer's filled rows are its first ``count`` (it wraps only once full).
        pool = Pool(data.obs, data.action, data.next_obs)
        self.model, losses = self.vime.train(self.model, pool, buffer.count, key)
        losses = np.asarray(losses)
        if not np.isfinite(losses).all():
            raise DivergedError(env_step, "VIME's dynamics model")
        self.model_loss = recorded_loss(losses)
        self.trained = True
        self.model_updates += self.params.updates_per_batch
        every = self.params.model_every
        self.next_training = (env_step // every + 1) * every
        self.seconds += time.perf_counter() - start

    def take_metrics(self) -> dict[str, float | None]:
        """The row's figures, as metrics.csv's columns name them, and start the next row:
        ``bonus_mean`` (the mean bonus of the transitions stored since the last row that
        had one; blank where none had), ``reward_mean`` (the env's mean reward of those
        same transitions, so that a report gives the bonus's share), ``bonus_normalizer``
        (the last one, nats), ``model_loss`` (the last training's, nats),
        ``bonus_seconds`` (seconds per env step since the last row: IG, normalization and
        the BNN's training)."""
        row = {
            "bonus_mean": self.bonus_sum / self.bonus_count if self.bonus_count else None,
            "reward_mean": self.reward_sum / self.bonus_count if self.bonus_count else None,
            "bonus_normalizer": self.normalizer,
            "model_loss": self.model_loss,
            "bonus_seconds": self.seconds / self.steps if self.steps else None,
        }
        self.bonus_sum, self.reward_sum, self.bonus_count = 0.0, 0.0, 0
        self.steps, self.seconds = 0, 0.0
        return row
