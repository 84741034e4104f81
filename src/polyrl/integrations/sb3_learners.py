"""The Stable-Baselines3 learners polyrl runs, declared for the settings' catalogue: which
JAX twin's settings each takes, what it explores with, what it cannot express and why.

Data and checks only (no torch), so that the command line knows these learners without
loading SB3. The root package registers them (``polyrl.settings.learners``).
``polyrl.integrations.sb3_settings`` maps a resolved config onto SB3's keyword arguments;
what a run leaves unused is listed in its config.json (``not_applied``).
"""

from __future__ import annotations

from typing import Any

from polyrl.integrations.trpo_settings import TRPO_OWN, TRPOConfig
from polyrl.settings.learners import LearnerDeclaration, register_learner

SB3 = "sb3"
LIBRARY = "Stable-Baselines3"

# Loop settings SB3's loop cannot express, with why; refused where given explicitly.
_ALGORITHM_1 = "Algorithm 1's, and SB3 runs its own plain loop"
_REFUSED_LOOP = {
    "exploration_steps": _ALGORITHM_1,
    "policy_steps": _ALGORITHM_1,
    "block_size": _ALGORITHM_1,
    "exploration_buffer_size": _ALGORITHM_1,
    "policy_noise": _ALGORITHM_1,
}
# TRPO is on-policy: it has no replay buffer, no warm-up and no update schedule of these.
_ON_POLICY = "TRPO is on-policy"
_REFUSED_TRPO_LOOP = {
    k: _ON_POLICY
    for k in ("buffer_size", "learning_starts", "random_steps", "train_every", "updates_per_step")
}
_REFUSED_TRPO_AGENT = {"actor_lr": "TRPO's actor takes a trust-region step", "tau": _ON_POLICY}
# Learner settings no SB3 learner has a name for; refused where given explicitly, listed
# as not applied where a preset sets them (the paper preset's reward scale).
_REFUSED_AGENT = {
    "reward_scale": "SB3 learns from the env's reward as it is (polyrl does not wrap it)",
}
# Bookkeeping an SB3 run does not do; never an error, always listed.
_BOOKKEEPING = {
    "checkpoint_every": "SB3 runs write no checkpoint",
    "record_exploration_every": "SB3 runs write no exploration.npz",
}
# The settings TRPO has a name for (its value function's rate is critic_lr).
_TRPO_USES = {"hidden_sizes", "gamma", "critic_lr", "batch_size", *TRPO_OWN}


def one_learning_rate(loop: Any, learner: Any) -> None:
    """Refuse unequal actor and critic rates: SB3 trains both at its one learning_rate.

    SAC's temperature trains at the same rate in SB3: a different alpha_lr is listed as
    not applied rather than refused, since every preset leaves it at SAC's default."""
    names = ["actor_lr", "critic_lr"]
    rates = {name: getattr(learner, name) for name in names}
    if len(set(rates.values())) > 1:
        given = ", ".join(f"{k}={v!r}" for k, v in rates.items())
        raise ValueError(
            f"{loop.agent} trains with one learning rate (SB3's learning_rate); give "
            f"{', '.join(names)} the same value, got {given}"
        )


def not_applied(config: dict[str, Any]) -> list[str]:
    """What of a resolved config (``TrainConfig.to_dict()``) an SB3 run leaves unused:
    ``"name = value: why"`` lines for its config.json."""
    loop, learner = config["loop"], config["agent"]
    agent = loop["agent"]
    declared = SB3_LEARNERS[agent]
    refused = {**declared.refused_loop, **_BOOKKEEPING}
    lines = [f"{k} = {loop[k]!r}: {why}" for k, why in refused.items()]
    # A setting left out of config.json at its default (reward_scale) is not listed.
    lines += [
        f"{k} = {learner[k]!r}: {why}" for k, why in declared.refused_agent.items() if k in learner
    ]
    if agent == "sb3-trpo":
        lines += [
            f"{k} = {v!r}: TRPO has no such setting"
            for k, v in learner.items()
            if k not in _TRPO_USES and k not in declared.refused_agent
        ]
    if "alpha_lr" in learner and learner["alpha_lr"] != learner["critic_lr"]:
        lines.append(
            f"alpha_lr = {learner['alpha_lr']!r}: SB3 trains SAC's temperature at its one "
            f"learning_rate ({learner['critic_lr']!r})"
        )
    if loop["explorer"] == "vime":  # the settings of VIME in the plain off-policy loop
        explorer = config["explorer"]
        lines += [
            f"{k} = {explorer[k]!r}: polyrl's off-policy loop's alone (TRPO acts with its "
            "own policy and trains the BNN after each rollout)"
            for k in ("model_every", "noise", "noise_params")
            if k in explorer
        ]
    if loop["explorer"] == "gsde" and loop["random_steps"]:
        lines.append(
            f"random_steps = {loop['random_steps']!r}: gSDE explores from the first step "
            "(SB3's use_sde_at_warmup)"
        )
    if loop["explorer"] == "polyrl" and config["explorer"].get("boundary") == "restart":
        lines.append(
            "boundary = 'restart' ends the episode at an invalid action in polyrl's loops; "
            "SB3 steps its own env, so its chain restarts at the wall within the episode"
        )
    return lines


def _declare(name: str, twin: str, explorer: str, **more: Any) -> LearnerDeclaration:
    more.setdefault("refused_loop", _REFUSED_LOOP)
    more["refused_agent"] = {**_REFUSED_AGENT, **more.get("refused_agent", {})}
    return LearnerDeclaration(
        name=name,
        family=SB3,
        twin=twin,
        default_explorer=explorer,
        library=LIBRARY,
        plain_loop_only=True,
        not_applied=not_applied,
        **more,
    )


# VIME's bonus runs with TRPO here and with polyrl's own off-policy learners, whose replay
# buffer keeps it (polyrl.training.vime_bonus); SB3's replay buffers have no bonus column.
_NO_VIME = {
    "refused_explorers": {
        "vime": "adds its bonus to the rewards of sb3-trpo's rollouts or of polyrl's own "
        "ddpg, td3 and sac (their replay buffer keeps it), and runs with those only"
    }
}

# What each explores with where no strategy is named: DDPG and TD3 their usual Gaussian
# action noise (polyrl's gaussian, its σ from the preset), SAC and TRPO their own
# stochastic policies (SAC after random_steps of uniform actions). TRPO has no JAX twin;
# it takes DDPG's names for the few settings it shares and adds its own (trpo_settings).
SB3_LEARNERS: dict[str, LearnerDeclaration] = {
    d.name: d
    for d in (
        _declare("sb3-ddpg", "ddpg", "gaussian", check=one_learning_rate, **_NO_VIME),
        _declare("sb3-td3", "td3", "gaussian", check=one_learning_rate, **_NO_VIME),
        # gSDE lives inside SB3's SAC policy (use_sde=True): it runs with this learner only.
        _declare(
            "sb3-sac",
            "sac",
            "none",
            own_explorers=("gsde",),
            check=one_learning_rate,
            **_NO_VIME,
        ),
        _declare(
            "sb3-trpo",
            "ddpg",
            "none",
            explorers=("none", "vime"),
            explorers_reason=(
                "explores through its own Gaussian policy, with VIME's bonus in its rewards "
                "or without"
            ),
            # VIME's bonus goes into TRPO's rollout rewards (integrations.sb3_vime).
            refused_loop={**_REFUSED_LOOP, **_REFUSED_TRPO_LOOP},
            refused_agent=_REFUSED_TRPO_AGENT,
            settings=TRPOConfig,
        ),
    )
}


def register_sb3_learners() -> None:
    """Add the SB3 learners to the settings' catalogue (the root package calls this)."""
    for learner in SB3_LEARNERS.values():
        register_learner(learner)
