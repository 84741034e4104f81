"""DDPG (Lillicrap et al., 2016): a deterministic actor ascending a learned Q critic.

One update, as in the paper's Algorithm 1:

    y      = c r + gamma * (1 - terminated) * Q'(s', mu'(s'))     # c: reward_scale (1)
    critic ← Adam step on mean (Q(s, a) - y)^2
    actor  ← Adam step on -mean Q(s, mu(s))                       # through the new critic
    Q', mu' ← tau * online + (1 - tau) * target                   # soft target updates

``update_critic`` does the first two lines and the critic's target update only: it is
what PolyRL's exploration phase trains, while the chain, not the actor, acts.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import optax

from polyrl.agents.base import AgentSpec, Batch
from polyrl.agents.common import adam_step, check_config, critic_only, fit_critic, td_target
from polyrl.agents.config import DDPGConfig
from polyrl.agents.deterministic import (
    DeterministicState,
    act,
    deterministic_actor,
    explore,
    init_state,
)
from polyrl.agents.learner import build_learner
from polyrl.agents.networks import Critic

DDPGState = DeterministicState


def _critic(config: DDPGConfig) -> Critic:
    return Critic(config.hidden_sizes)


def init(key: jax.Array, spec: AgentSpec, config: DDPGConfig) -> DDPGState:
    """A fresh learner: online and target networks equal, Adam states zero."""
    check_config(config, DDPGConfig)
    return init_state(key, spec, config, _critic(config))


def _critic_step(state: DDPGState, batch: Batch) -> tuple[DDPGState, dict]:
    config = state.config
    actor, critic = deterministic_actor(state.spec, config), _critic(config)
    next_action = actor.apply(state.actor_target, batch.next_obs)
    next_q = critic.apply(state.critic_target, batch.next_obs, next_action)
    target = td_target(batch.reward, batch.terminated, config.gamma, next_q, config.reward_scale)
    critic_params, critic_opt, loss, q = fit_critic(
        critic, config.critic_lr, state.critic_params, state.critic_opt, batch, target
    )
    state = state.replace(
        critic_params=critic_params,
        critic_opt=critic_opt,
        critic_target=optax.incremental_update(critic_params, state.critic_target, config.tau),
        updates=state.updates + 1,
    )
    return state, {"critic_loss": loss, "q": q.mean()}


def _update(state: DDPGState, batch: Batch) -> tuple[DDPGState, dict]:
    """One critic then actor step, and both soft target updates, on ``batch``."""
    state, metrics = _critic_step(state, batch)
    config = state.config
    actor, critic = deterministic_actor(state.spec, config), _critic(config)

    def loss_fn(params: Any) -> jax.Array:
        return -jnp.mean(
            critic.apply(state.critic_params, batch.obs, actor.apply(params, batch.obs))
        )

    loss, grads = jax.value_and_grad(loss_fn)(state.actor_params)
    actor_params, actor_opt = adam_step(config.actor_lr, state.actor_params, grads, state.actor_opt)
    state = state.replace(
        actor_params=actor_params,
        actor_opt=actor_opt,
        actor_target=optax.incremental_update(actor_params, state.actor_target, config.tau),
    )
    return state, {**metrics, "actor_loss": loss}


LEARNER = build_learner(
    name="ddpg",
    config_class=DDPGConfig,
    init=init,
    act=act,
    explore=explore,
    update=_update,
    update_critic=critic_only(_critic_step),
)
