"""Pieces every learner shares: argument checks, keys, the TD target, the Adam step, the
critic's fit and the critic-only update."""

from __future__ import annotations

import math
from typing import Any

import jax
import jax.numpy as jnp
import optax

from polyrl.agents.base import AgentSpec, Batch
from polyrl.agents.learner import UpdateFn


def check_spec(spec: AgentSpec) -> None:
    """Refuse a spec whose sizes or action bounds are unusable."""
    if not isinstance(spec, AgentSpec):
        raise ValueError(f"spec must be an AgentSpec, got {type(spec).__name__}")
    if spec.obs_dim < 1 or spec.action_dim < 1:
        raise ValueError(
            f"obs_dim and action_dim must be >= 1, got {spec.obs_dim} and {spec.action_dim}"
        )
    if len(spec.action_low) != spec.action_dim or len(spec.action_high) != spec.action_dim:
        raise ValueError(
            f"action_low and action_high must each have action_dim={spec.action_dim} entries, "
            f"got {len(spec.action_low)} and {len(spec.action_high)}"
        )
    for i, (low, high) in enumerate(zip(spec.action_low, spec.action_high, strict=True)):
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ValueError(
                f"action bounds must be finite with low < high; dimension {i} has "
                f"low={low!r}, high={high!r}"
            )


def check_config(config: Any, expected: type) -> None:
    """Refuse a config of another learner."""
    if not isinstance(config, expected):
        raise ValueError(
            f"config must be a {expected.__name__}, got {type(config).__name__}; "
            "build one with polyrl.agents.config_for(name, **overrides)"
        )


def raw_key(key: jax.Array) -> jax.Array:
    """A uint32 PRNG key, so that the state converts to numpy for checkpoints."""
    if jnp.issubdtype(key.dtype, jax.dtypes.prng_key):
        return jax.random.key_data(key)
    return key


def td_target(
    reward: jax.Array,
    terminated: jax.Array,
    gamma: float,
    next_value: jax.Array,
    reward_scale: float = 1.0,
) -> jax.Array:
    """reward_scale * r + gamma * (1 - terminated) * V(s'), all (B,).

    Only termination stops the bootstrap: a transition cut by a time limit keeps its
    ``next_value``, since the state it reached is not terminal. ``reward_scale`` is static
    (the learner's config): at 1.0 the reward enters as it is, with no multiplication, so
    that an unscaled learner computes exactly what it did before the setting existed.
    """
    if reward_scale != 1.0:
        reward = reward_scale * reward
    return reward + gamma * (1.0 - terminated) * next_value


def init_networks(
    key: jax.Array, spec: AgentSpec, actor: Any, critic: Any
) -> tuple[jax.Array, Any, Any]:
    """Initial parameters of ``actor`` (takes obs) and ``critic`` (takes obs, action), from
    keys split off ``key``; returns (the key left over, actor params, critic params)."""
    key, actor_key, critic_key = jax.random.split(key, 3)
    obs = jnp.zeros((1, spec.obs_dim), jnp.float32)
    action = jnp.zeros((1, spec.action_dim), jnp.float32)
    return key, actor.init(actor_key, obs), critic.init(critic_key, obs, action)


def adam_step(learning_rate: float, params: Any, grads: Any, opt_state: Any) -> tuple[Any, Any]:
    """One Adam step of ``params`` along ``grads``: (the new params, the new Adam state)."""
    steps, opt_state = optax.adam(learning_rate).update(grads, opt_state)
    return optax.apply_updates(params, steps), opt_state


def fit_critic(
    critic: Any, learning_rate: float, params: Any, opt_state: Any, batch: Batch, target: Any
) -> tuple[Any, Any, jax.Array, jax.Array]:
    """One Adam step of ``critic`` towards the TD ``target`` (B,) on ``batch``.

    The loss is the mean squared TD error, summed over the critics of a twin critic
    (whose Q is (2, B)); a single critic's Q is (B,). Returns (the new params, the new
    Adam state, the loss, Q on the batch).
    """

    def loss_fn(p: Any) -> tuple[jax.Array, jax.Array]:
        q = critic.apply(p, batch.obs, batch.action)
        return jnp.sum(jnp.mean((q - target) ** 2, axis=-1)), q

    (loss, q), grads = jax.value_and_grad(loss_fn, has_aux=True)(params)
    params, opt_state = adam_step(learning_rate, params, grads, opt_state)
    return params, opt_state, loss, q


def critic_only(critic_update: UpdateFn) -> UpdateFn:
    """A learner's critic-only update (Algorithm 1's exploration phase) from the function
    that updates its critic and critic target: the metrics report the untrained actor's
    loss as NaN, which says so in the metrics table."""

    def update_critic(state: Any, batch: Batch) -> tuple[Any, dict]:
        state, metrics = critic_update(state, batch)
        return state, {**metrics, "actor_loss": jnp.full((), jnp.nan, jnp.float32)}

    return update_critic
