"""TD3 (Fujimoto et al., 2018): DDPG with twin critics, target smoothing, delayed actor.

One update, as in the authors' reference implementation:

    a'     = clip(mu'(s') + clip(N(0, sigma), -c, c) * half_width, low, high)  # smoothing
    y      = c r + gamma * (1 - terminated) * min(Q1'(s', a'), Q2'(s', a'))    # c: reward_scale
    critic ← Adam step on sum_i mean (Q_i(s, a) - y)^2
    every policy_delay-th update:
        actor  ← Adam step on -mean Q1(s, mu(s))
        targets ← tau * online + (1 - tau) * target

``update_critic`` trains the critics and keeps the same delayed schedule for the critic
targets; the actor and its target stay as they are.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import optax

from polyrl.agents.base import AgentSpec, Batch
from polyrl.agents.common import adam_step, check_config, critic_only, fit_critic, td_target
from polyrl.agents.config import TD3Config
from polyrl.agents.deterministic import (
    DeterministicState,
    act,
    deterministic_actor,
    explore,
    init_state,
)
from polyrl.agents.learner import build_learner
from polyrl.agents.networks import TwinCritic, box_half_width

TD3State = DeterministicState


def _critic(config: TD3Config) -> TwinCritic:
    return TwinCritic(config.hidden_sizes)


def init(key: jax.Array, spec: AgentSpec, config: TD3Config) -> TD3State:
    """A fresh learner: online and target networks equal, Adam states zero."""
    check_config(config, TD3Config)
    return init_state(key, spec, config, _critic(config))


def _critic_step(state: TD3State, batch: Batch) -> tuple[TD3State, dict]:
    config, spec = state.config, state.spec
    actor, critic = deterministic_actor(spec, config), _critic(config)
    key, noise_key = jax.random.split(state.key)
    half_width = box_half_width(spec.action_low, spec.action_high)
    noise = config.target_noise * jax.random.normal(noise_key, batch.action.shape)
    noise = jnp.clip(noise, -config.target_noise_clip, config.target_noise_clip) * half_width
    next_action = jnp.clip(
        actor.apply(state.actor_target, batch.next_obs) + noise,
        jnp.asarray(spec.action_low, jnp.float32),
        jnp.asarray(spec.action_high, jnp.float32),
    )
    next_q = critic.apply(state.critic_target, batch.next_obs, next_action).min(axis=0)
    target = td_target(batch.reward, batch.terminated, config.gamma, next_q, config.reward_scale)
    critic_params, critic_opt, loss, q = fit_critic(
        critic, config.critic_lr, state.critic_params, state.critic_opt, batch, target
    )
    state = state.replace(
        critic_params=critic_params,
        critic_opt=critic_opt,
        key=key,
        updates=state.updates + 1,
    )
    return state, {"critic_loss": loss, "q": q[0].mean()}


def _delayed(state: TD3State) -> jax.Array:
    """Whether this update is one of the delayed ones (counted after the critic step)."""
    return state.updates % state.config.policy_delay == 0


def _soft_update_critic_target(state: TD3State) -> TD3State:
    target = optax.incremental_update(state.critic_params, state.critic_target, state.config.tau)
    return state.replace(critic_target=target)


def _critic_and_delayed_target_step(state: TD3State, batch: Batch) -> tuple[TD3State, dict]:
    """One twin-critic step, with the delayed critic-target update."""
    state, metrics = _critic_step(state, batch)
    state = jax.lax.cond(_delayed(state), _soft_update_critic_target, lambda s: s, state)
    return state, metrics


def _actor_objective(state: TD3State, actor_params: Any, obs: jax.Array) -> jax.Array:
    """-mean Q1(s, mu(s)), the loss the actor descends."""
    actor, critic = deterministic_actor(state.spec, state.config), _critic(state.config)
    return -jnp.mean(critic.apply(state.critic_params, obs, actor.apply(actor_params, obs))[0])


def _update(state: TD3State, batch: Batch) -> tuple[TD3State, dict]:
    """One twin-critic step and, every policy_delay-th call, an actor and target step."""
    state, metrics = _critic_step(state, batch)
    config = state.config

    def actor_and_targets(state: TD3State) -> tuple[TD3State, jax.Array]:
        loss, grads = jax.value_and_grad(partial(_actor_objective, state))(
            state.actor_params, batch.obs
        )
        actor_params, actor_opt = adam_step(
            config.actor_lr, state.actor_params, grads, state.actor_opt
        )
        state = _soft_update_critic_target(state).replace(
            actor_params=actor_params,
            actor_opt=actor_opt,
            actor_target=optax.incremental_update(actor_params, state.actor_target, config.tau),
        )
        return state, loss

    def objective_only(state: TD3State) -> tuple[TD3State, jax.Array]:
        # Between delayed steps the actor is evaluated, not trained, so that actor_loss
        # still reports the current policy's objective.
        return state, _actor_objective(state, state.actor_params, batch.obs)

    state, actor_loss = jax.lax.cond(_delayed(state), actor_and_targets, objective_only, state)
    return state, {**metrics, "actor_loss": actor_loss}


LEARNER = build_learner(
    name="td3",
    config_class=TD3Config,
    init=init,
    act=act,
    explore=explore,
    update=_update,
    update_critic=critic_only(_critic_and_delayed_target_step),
)
