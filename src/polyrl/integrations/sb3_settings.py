"""A resolved polyrl config as the arguments of a Stable-Baselines3 run.

An SB3 run takes everything SB3 has a name for from the same ``TrainConfig`` a JAX run of
its twin learner would use (``polyrl.integrations.sb3_learners``):

    batch_size, gamma, tau            the same names
    actor_lr = critic_lr               learning_rate (SB3 has one rate; unequal rates are
                                       refused by name, by the config itself; SAC's
                                       temperature trains at it too, whatever alpha_lr)
    hidden_sizes                      policy_kwargs.net_arch (actor and critic alike)
    learning_starts, buffer_size      the same names
    train_every k, updates_per_step u train_freq = (k, "step"), gradient_steps = k * u
    policy_delay, target_noise,       TD3's policy_delay, target_policy_noise,
        target_noise_clip                 target_noise_clip (both in half-widths)
    initial_alpha, target_entropy     SAC's ent_coef = "auto_<alpha>", target_entropy
    random_steps                      uniform actions first (``sb3_baselines`` says how)
    explorer and its parameters       DDPG and TD3: the action noise, in action units;
                                      SAC: its warm-up in place of uniform actions

TRPO takes gamma, hidden_sizes, critic_lr (its value function's rate) and batch_size,
and its own settings (``polyrl.integrations.trpo_settings``):

    rollout_steps                     n_steps
    gae_lambda, target_kl             the same names

with explorer vime, VIME's settings go to its bonus (``polyrl.integrations.sb3_vime``).
Evaluation (eval_every, eval_episodes, eval_max_steps) and logging (log_every) are
polyrl's own, as in a JAX run. ``reward_scale`` has no SB3 name: refused where a file
or a flag gives it, listed as not applied where the preset sets it (``paper``'s 0.01).
What is left over is listed by ``sb3_learners.not_applied``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from polyrl.settings import TrainConfig


@dataclass(frozen=True)
class SB3Arguments:
    """What ``sb3_baselines.train_sb3`` takes for one run.

    Attributes:
        hyperparams: keyword arguments of the SB3 class.
        explorer: the polyrl strategy (DDPG, TD3: the action noise; SAC: the warm-up;
            TRPO: ``vime``, the bonus in its rewards); None where the learner explores
            with its own policy alone.
        explorer_params: its parameters.
    """

    hyperparams: dict[str, Any]
    explorer: str | None
    explorer_params: dict[str, Any]


def sb3_arguments(config: TrainConfig) -> SB3Arguments:
    """The SB3 arguments of ``config``, whose agent is an ``sb3-*`` one (its config
    refused already what SB3 cannot take: ``sb3_learners``)."""
    loop, learner = config.loop, config.agent
    agent = loop.agent
    kwargs: dict[str, Any] = {
        "gamma": learner.gamma,
        "batch_size": learner.batch_size,
        "policy_kwargs": {"net_arch": [int(h) for h in learner.hidden_sizes]},
    }
    if agent == "sb3-trpo":
        kwargs.update(
            learning_rate=learner.critic_lr,
            n_steps=learner.rollout_steps,
            gae_lambda=learner.gae_lambda,
            target_kl=learner.target_kl,
        )
        if loop.explorer == "vime":  # VIME's bonus in its rewards (sb3_vime)
            return SB3Arguments(kwargs, "vime", dataclasses.asdict(config.explorer))
        return SB3Arguments(kwargs, None, {})
    kwargs["learning_rate"] = learner.critic_lr  # the one rate: sb3_learners.one_learning_rate
    kwargs.update(
        tau=learner.tau,
        learning_starts=loop.learning_starts,
        buffer_size=loop.buffer_size,
        train_freq=(loop.train_every, "step"),
        gradient_steps=loop.train_every * loop.updates_per_step,
    )
    if agent == "sb3-td3":
        kwargs.update(
            policy_delay=learner.policy_delay,
            target_policy_noise=learner.target_noise,
            target_noise_clip=learner.target_noise_clip,
        )
    if agent == "sb3-sac":
        kwargs["ent_coef"] = f"auto_{learner.initial_alpha!r}"
        entropy = learner.target_entropy
        kwargs["target_entropy"] = "auto" if entropy is None else entropy
        if loop.explorer == "none":
            return SB3Arguments(kwargs, None, {})
    return SB3Arguments(kwargs, loop.explorer, dataclasses.asdict(config.explorer))
