"""The learner contract: one ``Learner`` bundle of pure, jitted functions per algorithm.

A learner module (``ddpg``, ``td3``, ``sac``) writes its one-step updates as pure
functions and calls ``build_learner``, which jits them and builds the many-update
``train`` calls from them:

    state = learner.init(key, spec, config)                   # networks, targets, optimisers, key
    action = learner.act(state, obs)                          # deterministic policy, jitted
    action = learner.explore(state, obs, key)                 # the learner's own behaviour sample
    state, metrics = learner.update(state, batch)             # one actor + critic step
    state, metrics = learner.update_critic(state, batch)      # critic only (exploration phase)
    state, metrics = learner.train(state, replay, n)          # n updates, minibatches drawn in-jit
    state, metrics = learner.train_critic(state, replay, n)   # n critic-only updates, in-jit

Observations are float32 (B, obs_dim); actions are float32 (B, action_dim) in the env's
own units, inside [action_low, action_high]. ``metrics`` is a dict of scalar jax arrays.

``train`` and ``train_critic`` leave their input state usable. A training loop that never
reads a state again once it has trained from it calls ``train_in_place`` and
``train_critic_in_place`` instead: the same computation with the state's buffers donated
to the result, so that the updates write in place instead of into fresh memory.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import jax

from polyrl.agents.base import Batch, TransitionSource

UpdateFn = Callable[[Any, Batch], tuple[Any, dict]]
TrainFn = Callable[[Any, TransitionSource, int], tuple[Any, dict]]


@dataclass(frozen=True)
class Learner:
    """A learner's pure, jitted functions under one name (see the module docstring)."""

    name: str
    config_class: type
    init: Callable[..., Any]
    act: Callable[[Any, Any], Any]
    explore: Callable[[Any, Any, Any], Any]
    update: UpdateFn
    update_critic: UpdateFn
    train: TrainFn
    train_critic: TrainFn
    train_in_place: TrainFn
    train_critic_in_place: TrainFn
    # The state's fields ``act`` and ``explore`` read (the others are the learning's).
    acting_fields: tuple[str, ...] = ("actor_params",)


def build_learner(
    *,
    name: str,
    config_class: type,
    init: Callable[..., Any],
    act: Callable[[Any, Any], Any],
    explore: Callable[[Any, Any, Any], Any],
    update: UpdateFn,
    update_critic: UpdateFn,
) -> Learner:
    """A learner's bundle from its one-step ``update`` and ``update_critic`` (pure)."""
    return Learner(
        name=name,
        config_class=config_class,
        init=init,
        act=act,
        explore=explore,
        update=jax.jit(update),
        update_critic=jax.jit(update_critic),
        train=make_train(update),
        train_critic=make_train(update_critic),
        train_in_place=make_train(update, donate=True),
        train_critic_in_place=make_train(update_critic, donate=True),
    )


def make_train(update: UpdateFn, *, donate: bool = False) -> TrainFn:
    """``train(state, replay, n_updates) -> (state, metrics)`` from a one-step ``update``.

    A ``lax.scan`` of ``n_updates`` steps, each on a fresh ``config.batch_size`` minibatch
    drawn inside jit with a key split off ``state.key``: nothing returns to the host
    between updates. ``state`` must have a ``key`` field, a ``config.batch_size`` and a
    ``replace`` method (a flax struct dataclass). ``n_updates`` is static: each distinct
    value compiles once. Metrics are means over the updates. With ``donate`` the input
    state's buffers are handed over to the result.
    """

    def train(state: Any, replay: TransitionSource, n_updates: int) -> tuple[Any, dict]:
        if n_updates < 1:
            raise ValueError(f"n_updates must be an integer >= 1, got {n_updates!r}")

        def one_update(state: Any, _: None) -> tuple[Any, dict]:
            key, sample_key = jax.random.split(state.key)
            batch = replay.sample(sample_key, state.config.batch_size)
            return update(state.replace(key=key), batch)

        state, metrics = jax.lax.scan(one_update, state, None, length=n_updates)
        return state, jax.tree.map(lambda m: m.mean(axis=0), metrics)

    return jax.jit(train, static_argnums=2, donate_argnums=(0,) if donate else ())
