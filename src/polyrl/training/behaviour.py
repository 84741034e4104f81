"""How a training loop acts: the learner's behaviour policy, one jitted call per env step,
dispatched without waiting, so that the host steps on while the device computes."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from functools import cache
from typing import Any

import jax
import numpy as np

from polyrl.agents import Learner

# policy(learner_state, obs (obs_dim,), env_step) -> the action (action_dim,) as a
# device array still being computed; ``np.asarray`` on it waits for it.
Policy = Callable[[Any, np.ndarray, int], jax.Array]


def behaviour_policy(learner: Learner, key: jax.Array) -> Policy:
    """The learner's own behaviour (``explore``: deterministic for DDPG and TD3, a sample
    for SAC), dispatched without waiting. ``key`` is folded with the env step, so that no
    key is split on the host and the same step always draws the same sample.

    The jitted call takes only the state's fields the policy reads
    (``Learner.acting_fields``, the actor's parameters): a call's cost grows with the
    arrays it is handed, and the critics, targets and optimiser states are most of them.
    The view is made once per learner state (a block's updates make a new one), and the
    jitted function is one per learner, so a process's next run reuses its compilation.
    """
    device_policy = _device_policy(learner)
    view = _PolicyView(learner.acting_fields)

    def policy(state: Any, obs: np.ndarray, step: int) -> jax.Array:
        return device_policy(view.of(state), obs, np.uint32(step), key)

    return policy


@cache
def _device_policy(learner: Learner) -> Callable[..., jax.Array]:
    @jax.jit
    def device_policy(state: Any, obs: jax.Array, step: jax.Array, key: jax.Array) -> jax.Array:
        return learner.explore(state, obs[None], jax.random.fold_in(key, step))[0]

    return device_policy


def acting_view(state: Any, acting_fields: tuple[str, ...]) -> Any:
    """``state`` (a learner's flax struct) with only its fields ``acting_fields`` kept, the
    other array fields None: what acting reads, and nothing a call need not be handed."""
    dropped = {
        f.name: None
        for f in dataclasses.fields(state)
        if f.metadata.get("pytree_node", True) and f.name not in acting_fields
    }
    return state.replace(**dropped)


class _PolicyView:
    """``acting_view`` of the state last asked of it, made once per state."""

    def __init__(self, acting_fields: tuple[str, ...]) -> None:
        self.acting_fields = acting_fields
        self._state: Any = None
        self._view: Any = None

    def of(self, state: Any) -> Any:
        if state is not self._state:
            self._state, self._view = state, acting_view(state, self.acting_fields)
        return self._view
