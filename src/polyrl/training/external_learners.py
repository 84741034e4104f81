"""Learners of other libraries that polyrl runs (Stable-Baselines3's), and which settings
of a run's config each one takes.

An SB3 run is described by a ``TrainConfig`` as a JAX run is: its learner section holds
the settings of a JAX twin (``sb3-ddpg`` takes DDPG's), so that one config file serves
both and their config.json files record the same settings.
``polyrl.integrations.sb3_settings`` maps those settings onto SB3's keyword arguments.
A setting SB3 has no name for is refused where a config file or a flag gives it, and
listed as "not applied" in the run's config.json where it comes from a preset or a
default: a preset serves every learner, so its Algorithm 1 values are no error. A sweep's
base and axes serve every point in the same way: they apply to the points that can take
them (``polyrl.experiments.grid``).
"""

from __future__ import annotations

from typing import Any

from polyrl.agents.config import learner_names

# SB3 learner -> the JAX learner whose settings (and REFERENCE_RANDOM_STEPS) it takes.
# TRPO has no JAX twin; it takes DDPG's names for the few settings it shares.
SB3_TWINS: dict[str, str] = {
    "sb3-ddpg": "ddpg",
    "sb3-td3": "td3",
    "sb3-sac": "sac",
    "sb3-trpo": "ddpg",
}

# What each SB3 learner explores with where no strategy is named: DDPG and TD3 their
# usual Gaussian action noise (polyrl's gaussian, its σ from the preset), SAC and TRPO
# their own stochastic policies (SAC after random_steps of uniform actions).
DEFAULT_EXPLORERS: dict[str, str] = {
    "sb3-ddpg": "gaussian",
    "sb3-td3": "gaussian",
    "sb3-sac": "none",
    "sb3-trpo": "none",
}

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
# Bookkeeping an SB3 run does not do; never an error, always listed.
_BOOKKEEPING = {
    "checkpoint_every": "SB3 runs write no checkpoint",
    "record_exploration_every": "SB3 runs write no exploration.npz",
}


def agent_names() -> list[str]:
    """Every learner a run may name: polyrl's JAX ones, then SB3's."""
    return [*learner_names(), *SB3_TWINS]


def is_external(agent: str) -> bool:
    """Whether ``agent`` names an SB3 learner."""
    return agent in SB3_TWINS


def default_explorer(agent: str, default: str) -> str:
    """The strategy a run of ``agent`` uses where none is named (``default`` for a JAX
    learner)."""
    return DEFAULT_EXPLORERS.get(agent, default)


def settings_learner(agent: str) -> str:
    """The JAX learner whose settings ``agent`` takes (``agent`` itself for a JAX one)."""
    return SB3_TWINS.get(agent, agent)


def _refused(agent: str) -> tuple[dict[str, str], dict[str, str]]:
    loop, learner = dict(_REFUSED_LOOP), {}
    if agent == "sb3-trpo":
        loop.update(_REFUSED_TRPO_LOOP)
        learner.update(_REFUSED_TRPO_AGENT)
    return loop, learner


def inexpressible(agent: str) -> tuple[frozenset[str], frozenset[str]]:
    """The loop settings and learner settings SB3 learner ``agent`` has no name for."""
    loop, learner = _refused(agent)
    return frozenset(loop), frozenset(learner)


def refuse_inexpressible(agent: str, given: dict[str, dict[str, Any]]) -> None:
    """Refuse, by name, any setting of ``given`` (a config file's and the flags' sections)
    that SB3 learner ``agent`` cannot express; ``algorithm`` only as ``polyrl-ddpg``."""
    loop, learner = _refused(agent)
    bad = [(k, loop[k]) for k in given.get("loop", {}) if k in loop]
    bad += [(k, learner[k]) for k in given.get("agent", {}) if k in learner]
    if given.get("loop", {}).get("algorithm") == "polyrl-ddpg":
        bad.append(("algorithm", _ALGORITHM_1))
    if bad:
        listed = "; ".join(f"{k} (--{k.replace('_', '-')}): {why}" for k, why in bad)
        raise ValueError(f"{agent} cannot take these settings, drop them: {listed}")


def check_resolved(loop: Any, learner: Any) -> None:
    """Refuse a resolved SB3 run (its ``LoopConfig`` and learner config) that SB3 cannot
    run: its own plain loop, one learning rate for actor and critic, no strategy for
    TRPO."""
    agent = loop.agent
    if loop.algorithm != "off-policy":
        raise ValueError(
            f"algorithm must be off-policy for {agent} (Stable-Baselines3 runs its own plain "
            f"loop), got {loop.algorithm!r}"
        )
    if agent == "sb3-trpo":
        if loop.explorer != "none":
            raise ValueError(
                "sb3-trpo explores through its own Gaussian policy and takes no explorer; "
                f"set explorer to none, got {loop.explorer!r}"
            )
        return
    # SAC's temperature trains at the same rate in SB3: a different alpha_lr is listed
    # as not applied rather than refused, since every preset leaves it at SAC's default.
    names = ["actor_lr", "critic_lr"]
    rates = {name: getattr(learner, name) for name in names}
    if len(set(rates.values())) > 1:
        given = ", ".join(f"{k}={v!r}" for k, v in rates.items())
        raise ValueError(
            f"{agent} trains with one learning rate (SB3's learning_rate); give "
            f"{', '.join(names)} the same value, got {given}"
        )


def not_applied(config: dict[str, Any]) -> list[str]:
    """What of a resolved config (``TrainConfig.to_dict()``) an SB3 run leaves unused:
    ``"name = value: why"`` lines for its config.json."""
    loop, agent = config["loop"], config["loop"]["agent"]
    refused_loop, refused_learner = _refused(agent)
    lines = [f"{k} = {loop[k]!r}: {why}" for k, why in {**refused_loop, **_BOOKKEEPING}.items()]
    lines += [f"{k} = {config['agent'][k]!r}: {why}" for k, why in refused_learner.items()]
    if agent == "sb3-trpo":
        used = {"hidden_sizes", "gamma", "critic_lr", "batch_size"}
        lines += [
            f"{k} = {v!r}: TRPO has no such setting"
            for k, v in config["agent"].items()
            if k not in used and k not in refused_learner
        ]
    learner = config["agent"]
    if "alpha_lr" in learner and learner["alpha_lr"] != learner["critic_lr"]:
        lines.append(
            f"alpha_lr = {learner['alpha_lr']!r}: SB3 trains SAC's temperature at its one "
            f"learning_rate ({learner['critic_lr']!r})"
        )
    if loop["explorer"] == "gsde" and loop["random_steps"]:
        lines.append(
            f"random_steps = {loop['random_steps']!r}: gSDE explores from the first step "
            "(SB3's use_sde_at_warmup)"
        )
    explorer = config["explorer"]
    if loop["explorer"] == "polyrl" and explorer.get("boundary") == "restart":
        lines.append(
            "boundary = 'restart' ends the episode at an invalid action in polyrl's loops; "
            "SB3 steps its own env, so its chain restarts at the wall within the episode"
        )
    return lines
