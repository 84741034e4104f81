"""A preallocated, device-resident replay ring buffer as a pure pytree.

The buffer is a ``ReplayState`` of jax arrays of fixed shape, so adding and sampling are
jitted functions that never leave the device: a learner can draw its minibatches inside
its own jitted training step, with no host round trip. Only gymnasium's ``terminated`` is
stored: a terminal transition does not bootstrap. Truncation by a time limit is not
terminal; the loop stores the true ``next_obs`` of a truncated step and the learner
bootstraps from it.

A reward bonus (VIME's, ``polyrl.training.vime_bonus``) is kept in a column of its own,
``bonus``, beside the extrinsic ``reward``: a buffer made with ``bonus=True`` samples
``reward + bonus`` as the batch's reward, so every learner trains on r + η·IG through its
one ``sample`` without a change to its update. A buffer without the column (None, no
leaves) is the buffer of every other run, its arrays, samples and checkpoints as before.
"""

from __future__ import annotations

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp

from polyrl.agents.base import Batch
from polyrl.checks import require_int_at_least


class ReplayState(NamedTuple):
    """Storage of ``capacity`` transitions and the ring-buffer counters.

    ``cursor`` is the slot the next transition goes to; ``count`` is how many slots
    hold data (at most ``capacity``). Both are int32 scalars.
    """

    obs: jax.Array  # (capacity, obs_dim) float32
    action: jax.Array  # (capacity, action_dim) float32
    reward: jax.Array  # (capacity,) float32
    next_obs: jax.Array  # (capacity, obs_dim) float32
    terminated: jax.Array  # (capacity,) float32, 1.0 where the episode ended terminally
    cursor: jax.Array  # () int32
    count: jax.Array  # () int32
    # (capacity,) float32, reward units: a bonus added to ``reward`` when sampled (VIME's
    # η·(normalized IG)); None in a buffer without one.
    bonus: jax.Array | None = None

    @property
    def capacity(self) -> int:
        """Number of transition slots."""
        return self.reward.shape[-1]

    def sample(self, key: jax.Array, batch_size: int) -> Batch:
        """``batch_size`` transitions drawn uniformly from the stored part (see ``sample``)."""
        return sample(self, key, batch_size)


def init(capacity: int, obs_dim: int, action_dim: int, *, bonus: bool = False) -> ReplayState:
    """An empty buffer of ``capacity`` float32 transitions, with a bonus column where
    ``bonus``."""
    capacity = require_int_at_least("capacity", capacity, 1)
    obs_dim = require_int_at_least("obs_dim", obs_dim, 1)
    action_dim = require_int_at_least("action_dim", action_dim, 1)
    return ReplayState(
        obs=jnp.zeros((capacity, obs_dim), jnp.float32),
        action=jnp.zeros((capacity, action_dim), jnp.float32),
        reward=jnp.zeros((capacity,), jnp.float32),
        next_obs=jnp.zeros((capacity, obs_dim), jnp.float32),
        terminated=jnp.zeros((capacity,), jnp.float32),
        cursor=jnp.zeros((), jnp.int32),
        count=jnp.zeros((), jnp.int32),
        bonus=jnp.zeros((capacity,), jnp.float32) if bonus else None,
    )


@partial(jax.jit, donate_argnums=0)
def add(state: ReplayState, batch: Batch, bonus: jax.Array | None = None) -> ReplayState:
    """Append a block of N transitions (leading axis N), overwriting the oldest on wrap;
    ``bonus`` (N,), reward units, goes to the bonus column, which a buffer that has one
    requires and one without refuses.

    N must not exceed the capacity. The input state's arrays are donated, so the write is
    in place: use only the returned state afterwards. Call ``add`` as a jitted step of its
    own: traced into one jit together with sampling from the same buffer, XLA fuses the
    write into the reads and then copies the whole buffer on every call.
    """
    n = batch.reward.shape[0]
    if n > state.capacity:
        raise ValueError(
            f"block of {n} transitions does not fit a replay buffer of capacity "
            f"{state.capacity}; add at most {state.capacity} at a time"
        )
    if (bonus is None) != (state.bonus is None):
        has = "has no bonus column" if state.bonus is None else "has a bonus column"
        raise ValueError(f"the replay buffer {has}: pass a bonus (N,) with a block exactly then")
    slots = (state.cursor + jnp.arange(n)) % state.capacity

    def put(store: jax.Array, values: jax.Array) -> jax.Array:
        return store.at[slots].set(jnp.asarray(values, jnp.float32).reshape((n, *store.shape[1:])))

    return ReplayState(
        obs=put(state.obs, batch.obs),
        action=put(state.action, batch.action),
        reward=put(state.reward, batch.reward),
        next_obs=put(state.next_obs, batch.next_obs),
        terminated=put(state.terminated, batch.terminated),
        cursor=((state.cursor + n) % state.capacity).astype(jnp.int32),
        count=jnp.minimum(state.count + n, state.capacity).astype(jnp.int32),
        bonus=None if bonus is None else put(state.bonus, bonus),
    )


@partial(jax.jit, static_argnums=2)
def sample(state: ReplayState, key: jax.Array, batch_size: int) -> Batch:
    """``batch_size`` transitions drawn uniformly, with replacement, from the stored part.

    An empty buffer yields the zero transition in slot 0; callers sample only once the
    buffer holds data. A buffer with a bonus column gives reward + bonus as the reward.
    """
    index = jax.random.randint(key, (batch_size,), 0, jnp.maximum(state.count, 1))
    reward = state.reward[index]
    if state.bonus is not None:
        reward = reward + state.bonus[index]
    return Batch(
        obs=state.obs[index],
        action=state.action[index],
        reward=reward,
        next_obs=state.next_obs[index],
        terminated=state.terminated[index],
    )


def size(state: ReplayState) -> int:
    """How many transitions the buffer holds (a host sync: call it outside hot loops)."""
    return int(state.count)
