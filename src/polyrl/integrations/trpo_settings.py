"""The settings of ``sb3-trpo``: DDPG's names for what the two share, and TRPO's own.

TRPO has no JAX twin. It takes DDPG's names for the settings the two share (gamma,
hidden_sizes, batch_size, critic_lr as its value function's rate), so that one config
file serves a DDPG run and a TRPO run, and adds the on-policy settings DDPG has no name
for. Their defaults are sb3-contrib's, so that a run that gives none trains as SB3's TRPO
does by default. Data only (no torch): the settings' catalogue reads it through the
learner's declaration (``polyrl.integrations.sb3_learners``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from polyrl.agents.config import DDPGConfig
from polyrl.checks import require_in_range, require_int_at_least, require_positive
from polyrl.settings.schema import described_field


@dataclass(frozen=True)
class TRPOConfig(DDPGConfig):
    """TRPO (Schulman et al., 2015) as sb3-contrib runs it, with GAE (Schulman et al.,
    2016) advantages.

    Of DDPG's settings it uses gamma, hidden_sizes (policy and value networks alike),
    batch_size (the value function's minibatch) and critic_lr (the value function's Adam
    rate); actor_lr and tau it cannot express (``sb3_learners``).
    """

    # sb3-contrib's n_steps: env steps per rollout (one env), each rollout one policy step.
    rollout_steps: int = described_field(
        2048, "TRPO: env steps per rollout, one trust-region step each (SB3's n_steps)"
    )
    # sb3-contrib's gae_lambda: 1 is the Monte Carlo return, 0 the one-step TD error.
    gae_lambda: float = described_field(0.95, "TRPO: GAE's lambda, in [0, 1]")
    # sb3-contrib's target_kl: the trust region's radius, the mean KL a step may reach.
    target_kl: float = described_field(
        0.01, "TRPO: the trust region's bound on the mean KL between policies, > 0"
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        # SB3 needs two steps or more in a rollout to normalize its advantages.
        steps = require_int_at_least("rollout_steps", self.rollout_steps, 2)
        object.__setattr__(self, "rollout_steps", steps)
        lam = require_in_range("gae_lambda", self.gae_lambda, 0.0, 1.0)
        object.__setattr__(self, "gae_lambda", float(lam))
        object.__setattr__(self, "target_kl", float(require_positive("target_kl", self.target_kl)))


# TRPO's own settings: those it adds to DDPG's names.
TRPO_OWN = tuple(
    f.name for f in dataclasses.fields(TRPOConfig) if f.name not in DDPGConfig.__dataclass_fields__
)
