"""Hyperparameters of each learner, as validated frozen dataclasses.

Each field's default and where it comes from is stated beside it. The dataclasses are
frozen and hashable: a learner state carries its config as static (non-array) data, so
jitted functions specialise on it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from polyrl.checks import (
    require_choice,
    require_in_range,
    require_int_at_least,
    require_non_negative,
    require_positive,
    unknown_name_message,
)


def _hidden_sizes(value: object) -> tuple[int, ...]:
    """``hidden_sizes`` as a non-empty tuple of integers >= 1 (lists from TOML accepted)."""
    if isinstance(value, str) or not hasattr(value, "__iter__"):
        raise ValueError(
            f"hidden_sizes must be a non-empty sequence of integers >= 1, got {value!r}"
        )
    sizes = tuple(value)  # type: ignore[call-overload]
    if not sizes:
        raise ValueError("hidden_sizes must be a non-empty sequence of integers >= 1, got ()")
    return tuple(require_int_at_least(f"hidden_sizes[{i}]", s, 1) for i, s in enumerate(sizes))


def _validate_common(config: DDPGConfig | TD3Config | SACConfig) -> None:
    """Checks shared by every learner's config; normalises ``hidden_sizes`` to a tuple."""
    object.__setattr__(config, "hidden_sizes", _hidden_sizes(config.hidden_sizes))
    object.__setattr__(config, "actor_lr", require_positive("actor_lr", config.actor_lr))
    object.__setattr__(config, "critic_lr", require_positive("critic_lr", config.critic_lr))
    # gamma = 1 would make the critic's target an undiscounted sum that need not converge.
    gamma = require_in_range("gamma", config.gamma, 0.0, 1.0, high_open=True)
    object.__setattr__(config, "gamma", gamma)
    tau = require_in_range("tau", config.tau, 0.0, 1.0, low_open=True)
    object.__setattr__(config, "tau", tau)
    object.__setattr__(
        config, "batch_size", require_int_at_least("batch_size", config.batch_size, 1)
    )
    scale = require_positive("reward_scale", config.reward_scale)
    object.__setattr__(config, "reward_scale", float(scale))


# The factor on the reward in the critic's target, y = reward_scale * r + gamma * ...: the
# authors' PolyRL-DDPG ran rllab's DDPG, whose scale_reward is 0.01. Unitless, > 0; 1.0 (no
# scaling) is every learner's reference and is left out of config.json (TrainConfig.to_dict).
# Only the learner sees it: the logged returns are the env's own.
DEFAULT_REWARD_SCALE = 1.0


@dataclass(frozen=True)
class DDPGConfig:
    """DDPG (Lillicrap et al., 2016, "Continuous control with deep reinforcement learning").

    Actor and critic are ReLU MLPs; the actor's tanh output is scaled to the action box.
    Differences from the paper, for comparability with Stable-Baselines3 and TD3's
    "our DDPG": the action enters the critic at the input layer rather than the second
    layer, and the critic has no L2 weight decay.
    """

    hidden_sizes: tuple[int, ...] = (400, 300)  # the paper's two hidden layers
    actor_lr: float = 1e-4  # Adam, the paper's actor rate
    critic_lr: float = 1e-3  # Adam, the paper's critic rate
    gamma: float = 0.99  # discount, the paper's
    tau: float = 0.001  # soft target update rate, the paper's
    batch_size: int = 64  # the paper's minibatch size for low-dimensional inputs
    reward_scale: float = DEFAULT_REWARD_SCALE  # the paper's rewards unscaled

    def __post_init__(self) -> None:
        _validate_common(self)


@dataclass(frozen=True)
class TD3Config:
    """TD3 (Fujimoto et al., 2018): twin critics, target policy smoothing, delayed actor.

    The defaults below are the network and update settings of the authors' reference
    implementation (github.com/sfujim/TD3, ``main.py`` and ``TD3.py``). The rest of its
    protocol belongs to the training loop: its 25,000 steps of uniform random actions are
    ``random_steps`` (``REFERENCE_RANDOM_STEPS``); it starts updating only after them,
    where polyrl's ``learning_starts`` is a setting of its own; its exploration noise of
    σ = 0.1 is the ``gaussian`` strategy's default. A preset overrides these defaults
    where it sets a field (``paper`` and ``fast`` set the widths, rates, τ and batch size
    of every learner, ``paper`` its reward scale too). ``target_noise`` and
    ``target_noise_clip`` are in units of the action box's half-width, as the reference
    implementation scales them by ``max_action``.
    """

    hidden_sizes: tuple[int, ...] = (256, 256)
    actor_lr: float = 3e-4
    critic_lr: float = 3e-4
    gamma: float = 0.99
    tau: float = 0.005
    batch_size: int = 256
    policy_delay: int = 2  # critic updates per actor (and target) update
    target_noise: float = 0.2  # std of the smoothing noise on the target action
    target_noise_clip: float = 0.5  # the smoothing noise is clipped to +-this
    reward_scale: float = DEFAULT_REWARD_SCALE

    def __post_init__(self) -> None:
        _validate_common(self)
        delay = require_int_at_least("policy_delay", self.policy_delay, 1)
        object.__setattr__(self, "policy_delay", delay)
        noise = require_non_negative("target_noise", self.target_noise)
        object.__setattr__(self, "target_noise", noise)
        clip = require_non_negative("target_noise_clip", self.target_noise_clip)
        object.__setattr__(self, "target_noise_clip", clip)


@dataclass(frozen=True)
class SACConfig:
    """SAC (Haarnoja et al., 2018, "Soft Actor-Critic Algorithms and Applications").

    A tanh-squashed Gaussian actor, twin critics and an entropy temperature alpha tuned
    automatically towards ``target_entropy``. The defaults are the paper's (Table 1) but
    for ``initial_alpha``, which the paper does not state (Stable-Baselines3's value);
    its 10,000 steps of uniform random actions are the loop's ``random_steps``
    (``REFERENCE_RANDOM_STEPS``). A preset overrides these defaults where it sets a field.
    """

    hidden_sizes: tuple[int, ...] = (256, 256)
    actor_lr: float = 3e-4
    critic_lr: float = 3e-4
    alpha_lr: float = 3e-4  # Adam rate of log(alpha)
    gamma: float = 0.99
    tau: float = 0.005
    batch_size: int = 256
    initial_alpha: float = 1.0  # as Stable-Baselines3's "auto" entropy coefficient
    # None means -action_dim, the paper's heuristic.
    target_entropy: float | None = None
    reward_scale: float = DEFAULT_REWARD_SCALE

    def __post_init__(self) -> None:
        _validate_common(self)
        object.__setattr__(self, "alpha_lr", require_positive("alpha_lr", self.alpha_lr))
        alpha = require_positive("initial_alpha", self.initial_alpha)
        object.__setattr__(self, "initial_alpha", alpha)
        if self.target_entropy is not None:
            entropy = self.target_entropy
            if isinstance(entropy, bool) or not isinstance(entropy, int | float):
                raise ValueError(f"target_entropy must be a number or None, got {entropy!r}")
            if not math.isfinite(entropy):
                raise ValueError(f"target_entropy must be finite or None, got {entropy!r}")
            object.__setattr__(self, "target_entropy", float(entropy))


LearnerConfig = DDPGConfig | TD3Config | SACConfig

# Env steps of uniform random actions each learner's reference protocol begins with, the
# default of the loop's ``random_steps``:
REFERENCE_RANDOM_STEPS: dict[str, int] = {
    # DDPG (Lillicrap et al., 2016) acts with its noisy actor from the first step.
    "ddpg": 0,
    # TD3's reference implementation: start_timesteps = 25e3 (github.com/sfujim/TD3).
    "td3": 25_000,
    # SAC as commonly run (Spinning Up's and the 2021 PolyRL code's start_steps): 10,000.
    "sac": 10_000,
}


def field_names(config_class: type) -> list[str]:
    """The settable fields of a config dataclass."""
    return [f.name for f in dataclasses.fields(config_class)]


# Each learner's config class by the learner's name. Named here, beside the configs, so
# that the names and settings are known without importing the learners (and JAX);
# ``registry.LEARNERS`` holds the learners of the same names.
LEARNER_CONFIGS: dict[str, type[LearnerConfig]] = {
    "ddpg": DDPGConfig,
    "td3": TD3Config,
    "sac": SACConfig,
}


def learner_names() -> list[str]:
    """The learner names ``polyrl.agents.get_learner`` and ``config_for`` accept."""
    return sorted(LEARNER_CONFIGS)


def config_for(name: str, **overrides: Any) -> LearnerConfig:
    """Learner ``name``'s config: its documented defaults with ``overrides`` applied.

    Every value is validated; an unknown field raises a ValueError naming the closest
    valid fields.
    """
    config_class = LEARNER_CONFIGS[require_choice("agent", name, LEARNER_CONFIGS)]
    return config_of(config_class, name, **overrides)


def config_of(config_class: type, name: str, **overrides: Any) -> Any:
    """``config_class`` (a learner's config dataclass) with ``overrides`` applied; an
    unknown field is refused with the closest valid ones, under learner ``name``."""
    valid = field_names(config_class)
    for field in overrides:
        if field not in valid:
            raise ValueError(unknown_name_message(f"{name} config field", field, valid))
    return config_class(**overrides)


# One help line per setting of the configs above, for the command line and config files.
SETTING_HELP: dict[str, str] = {
    "hidden_sizes": "hidden layer widths of actor and critic, comma-separated",
    "actor_lr": "Adam learning rate of the actor",
    "critic_lr": "Adam learning rate of the critic",
    "alpha_lr": "Adam learning rate of SAC's entropy temperature",
    "gamma": "discount factor, in [0, 1)",
    "tau": "soft target update rate, in (0, 1]",
    "batch_size": "minibatch size",
    "policy_delay": "TD3: critic updates per actor update",
    "target_noise": "TD3: std of the target policy smoothing noise",
    "target_noise_clip": "TD3: clip of the target policy smoothing noise",
    "initial_alpha": "SAC: initial entropy temperature",
    "target_entropy": "SAC: target entropy (default -action_dim)",
    "reward_scale": "factor on the reward in the critic's target (unitless, > 0; the logged "
    "returns stay the env's)",
}
