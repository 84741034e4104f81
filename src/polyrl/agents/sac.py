"""SAC (Haarnoja et al., 2018): a maximum-entropy actor with twin critics and tuned alpha.

The actor is a Gaussian over pre-tanh actions u; the action is tanh(u) scaled to the box.
Log-probabilities are those of tanh(u) in [-1, 1]^d (as in Stable-Baselines3), so the
target entropy -action_dim means the same for every box. One update:

    a', log p' ~ pi(s')                                                   # current policy
    y      = c r + gamma * (1 - terminated) * (min_i Q_i'(s', a') - alpha log p')  # c: reward_scale
    critic ← Adam step on sum_i mean (Q_i(s, a) - y)^2
    actor  ← Adam step on mean (alpha log p(a~|s) - min_i Q_i(s, a~)),  a~ ~ pi(s)
    alpha  ← Adam step on log alpha, loss -mean log alpha (log p(a~|s) + target_entropy)
    Q'     ← tau * Q + (1 - tau) * Q'

``update_critic`` does the first three lines and the target update only.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import optax
from flax import struct

from polyrl.agents.base import AgentSpec, Batch
from polyrl.agents.common import (
    adam_step,
    check_config,
    check_spec,
    critic_only,
    fit_critic,
    init_networks,
    raw_key,
    td_target,
)
from polyrl.agents.config import SACConfig
from polyrl.agents.learner import build_learner
from polyrl.agents.networks import GaussianActor, TwinCritic, scale_to_box


@struct.dataclass
class SACState:
    """Everything a SAC learner is; a pytree of arrays plus static spec and config."""

    actor_params: Any
    critic_params: Any  # both critics, stacked on a leading axis of 2
    critic_target: Any
    log_alpha: jax.Array  # () float32, log of the entropy temperature
    actor_opt: Any
    critic_opt: Any
    alpha_opt: Any
    key: jax.Array  # uint32 PRNG key (2,), advanced by every update
    updates: jax.Array  # () int32, number of updates so far
    spec: AgentSpec = struct.field(pytree_node=False)
    config: SACConfig = struct.field(pytree_node=False)


def _actor(spec: AgentSpec, config: SACConfig) -> GaussianActor:
    return GaussianActor(config.hidden_sizes, spec.action_dim)


def _critic(config: SACConfig) -> TwinCritic:
    return TwinCritic(config.hidden_sizes)


def _target_entropy(spec: AgentSpec, config: SACConfig) -> float:
    if config.target_entropy is None:
        return -float(spec.action_dim)
    return config.target_entropy


@partial(jax.jit, static_argnums=(1, 2))
def _init(key: jax.Array, spec: AgentSpec, config: SACConfig) -> SACState:
    key, actor_params, critic_params = init_networks(
        key, spec, _actor(spec, config), _critic(config)
    )
    log_alpha = jnp.log(jnp.asarray(config.initial_alpha, jnp.float32))
    return SACState(
        actor_params=actor_params,
        critic_params=critic_params,
        critic_target=critic_params,
        log_alpha=log_alpha,
        actor_opt=optax.adam(config.actor_lr).init(actor_params),
        critic_opt=optax.adam(config.critic_lr).init(critic_params),
        alpha_opt=optax.adam(config.alpha_lr).init(log_alpha),
        key=key,
        updates=jnp.zeros((), jnp.int32),
        spec=spec,
        config=config,
    )


def init(key: jax.Array, spec: AgentSpec, config: SACConfig) -> SACState:
    """A fresh learner: target critics equal to the critics, alpha = initial_alpha."""
    check_spec(spec)
    check_config(config, SACConfig)
    return _init(raw_key(key), spec, config)


def _sample(
    state: SACState, actor_params: Any, obs: jax.Array, key: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """An action (B, action_dim) in the box from pi(.|obs), and its log-density (B,)."""
    mean, log_std = _actor(state.spec, state.config).apply(actor_params, obs)
    u = mean + jnp.exp(log_std) * jax.random.normal(key, mean.shape)
    gaussian_logp = jnp.sum(
        -0.5 * ((u - mean) / jnp.exp(log_std)) ** 2 - log_std - 0.5 * jnp.log(2 * jnp.pi),
        axis=-1,
    )
    # log(1 - tanh(u)^2) written as 2 (log 2 - u - softplus(-2u)): exact, and finite
    # where tanh(u) rounds to +-1.
    squash_correction = jnp.sum(2.0 * (jnp.log(2.0) - u - jax.nn.softplus(-2.0 * u)), axis=-1)
    action = scale_to_box(jnp.tanh(u), state.spec.action_low, state.spec.action_high)
    return action, gaussian_logp - squash_correction


@jax.jit
def act(state: SACState, obs: jax.Array) -> jax.Array:
    """The deterministic policy tanh(mean(obs)) in the box: (B, obs_dim) -> (B, action_dim)."""
    mean, _ = _actor(state.spec, state.config).apply(state.actor_params, obs)
    return scale_to_box(jnp.tanh(mean), state.spec.action_low, state.spec.action_high)


@jax.jit
def explore(state: SACState, obs: jax.Array, key: jax.Array) -> jax.Array:
    """An action sampled from the squashed Gaussian policy: (B, obs_dim) -> (B, action_dim)."""
    return _sample(state, state.actor_params, obs, key)[0]


def _critic_step(state: SACState, batch: Batch) -> tuple[SACState, dict]:
    config = state.config
    critic = _critic(config)
    key, next_key = jax.random.split(state.key)
    alpha = jnp.exp(state.log_alpha)
    next_action, next_logp = _sample(state, state.actor_params, batch.next_obs, next_key)
    next_q = critic.apply(state.critic_target, batch.next_obs, next_action).min(axis=0)
    target = td_target(
        batch.reward,
        batch.terminated,
        config.gamma,
        next_q - alpha * next_logp,
        config.reward_scale,
    )
    critic_params, critic_opt, loss, q = fit_critic(
        critic, config.critic_lr, state.critic_params, state.critic_opt, batch, target
    )
    state = state.replace(
        critic_params=critic_params,
        critic_opt=critic_opt,
        critic_target=optax.incremental_update(critic_params, state.critic_target, config.tau),
        key=key,
        updates=state.updates + 1,
    )
    return state, {"critic_loss": loss, "q": q[0].mean(), "alpha": alpha}


def _update(state: SACState, batch: Batch) -> tuple[SACState, dict]:
    """One critic, actor and temperature step, and the soft critic-target update."""
    state, metrics = _critic_step(state, batch)
    config = state.config
    critic = _critic(config)
    key, action_key = jax.random.split(state.key)
    alpha = jnp.exp(state.log_alpha)

    def actor_loss_fn(params: Any) -> tuple[jax.Array, jax.Array]:
        action, logp = _sample(state, params, batch.obs, action_key)
        q = critic.apply(state.critic_params, batch.obs, action).min(axis=0)
        return jnp.mean(alpha * logp - q), logp

    (actor_loss, logp), grads = jax.value_and_grad(actor_loss_fn, has_aux=True)(state.actor_params)
    actor_params, actor_opt = adam_step(config.actor_lr, state.actor_params, grads, state.actor_opt)

    entropy_gap = jax.lax.stop_gradient(logp + _target_entropy(state.spec, config))

    def alpha_loss_fn(log_alpha: jax.Array) -> jax.Array:
        return -jnp.mean(log_alpha * entropy_gap)

    alpha_loss, alpha_grad = jax.value_and_grad(alpha_loss_fn)(state.log_alpha)
    log_alpha, alpha_opt = adam_step(config.alpha_lr, state.log_alpha, alpha_grad, state.alpha_opt)
    state = state.replace(
        actor_params=actor_params,
        actor_opt=actor_opt,
        log_alpha=log_alpha,
        alpha_opt=alpha_opt,
        key=key,
    )
    return state, {
        **metrics,
        "actor_loss": actor_loss,
        "alpha_loss": alpha_loss,
        "entropy": -jnp.mean(logp),
    }


LEARNER = build_learner(
    name="sac",
    config_class=SACConfig,
    init=init,
    act=act,
    explore=explore,
    update=_update,
    update_critic=critic_only(_critic_step),
)
