"""VIME's settings (Houthooft et al., 2016), declared as every strategy's params are.

VIME is no action strategy: its bonus, η times the information a transition adds about a
learned dynamics model, goes into the learner's rewards. Its model and the information
gain live in ``polyrl.agents.vime`` (JAX, a layer above); its settings are declared here,
without JAX, so that the strategy's name and its params are known to the settings, config
files (``[explorer.vime]``) and ``polyrl train --help`` as every strategy's are.

It runs with two kinds of learner (``VIME_AGENTS``):

- ``sb3-trpo``, as the authors ran it: the bonus in each rollout's rewards
  (``polyrl.integrations.sb3_vime``);
- polyrl's own ``ddpg``, ``td3`` and ``sac`` in the plain off-policy loop
  (``polyrl.training.vime_bonus``, not from the paper): each block of new transitions
  gets its bonus before it enters the replay buffer, which keeps it apart from the
  extrinsic reward, and the learner trains on r + η·bonus. The actions come from an
  inner strategy, ``noise`` (``auto``: gaussian for ddpg and td3, the learner's own
  sampling, ``none``, for sac) with its own settings ``noise_params``; with η = 0 the run
  is the inner strategy's run, bit for bit.

Nothing else polyrl drives step by step (``polyrl explore``, the warm-up strategy, SB3's
action noise, Algorithm 1) can run it: its registered factory refuses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, NoReturn

from polyrl.checks import require_choice
from polyrl.explore.base import explorer_names, make_params, register, strategy_values
from polyrl.explore.params import StrategyParams, setting

IG_METHODS = ("second_order", "exact")
EXACT_UPDATES = ("newton", "adam")
# The learners that run VIME: its bonus is added to their rollouts' rewards (TRPO) or to
# their replay buffer's (polyrl's off-policy learners, in the plain loop).
VIME_AGENTS = ("sb3-trpo", "ddpg", "td3", "sac")
OFF_POLICY_AGENTS = ("ddpg", "td3", "sac")
# ``noise = "auto"``: the strategy each off-policy learner acts with under VIME, its
# usual one (SAC's is its own stochastic policy).
AUTO_NOISE = "auto"
DEFAULT_NOISE = {"ddpg": "gaussian", "td3": "gaussian", "sac": "none"}
# Strategies that cannot be VIME's inner one: itself, and gSDE, which lives inside SB3's
# SAC.
NOT_INNER = ("vime", "gsde")


@dataclass(frozen=True)
class VimeParams(StrategyParams):
    """VIME's settings; defaults from the authors' released scripts (see the notes)."""

    trains_a_model: ClassVar[bool] = True  # the BNN, trained beside the learner

    eta: float = setting(
        1e-3,
        "η, the weight of the normalized information gain in r + η·IG (authors: 1e-3 on "
        "sparse HalfCheetah, 1e-4 SwimmerGather, 0.1 MountainCar)",
        unit="reward per unit of normalized IG",
        low=0.0,
    )
    hidden_layers: int = setting(1, "hidden ReLU layers of the BNN", unit="layers", low=1, high=8)
    hidden_units: int = setting(
        32, "units in each hidden layer of the BNN", unit="units", low=1, high=4096
    )
    learning_rate: float = setting(
        1e-3,
        "Adam's step size on the BNN's ELBO (1e-4 in the authors' later scripts)",
        unit="per update",
        low=0.0, low_open=True, high=1.0,
    )  # fmt: skip
    prior_sd: float = setting(
        0.5,
        "sd of the prior N(0, sd²) on every weight, and σ of the posterior at the start",
        unit="weight units",
        low=0.0, low_open=True,
    )  # fmt: skip
    likelihood_sd: float = setting(
        5.0,
        "sd of the Gaussian likelihood on each standardized next-state dimension",
        unit="pool standard deviations",
        low=0.0, low_open=True,
    )  # fmt: skip
    weight_samples: int = setting(
        10, "K, weight samples averaged in the expected log-likelihood", unit="samples", low=1
    )
    kl_batches: int = setting(
        5, "n_batches, the divisor of KL[q ‖ p] in the minibatch ELBO", unit="minibatches", low=1
    )
    pool_size: int = setting(
        100_000,
        "transitions the FIFO replay pool holds (TRPO; the off-policy loop's pool is its "
        "replay buffer, buffer_size)",
        unit="transitions",
        low=1,
    )
    min_pool_size: int = setting(
        500,
        "transitions in the pool (the off-policy loop's replay buffer) before the BNN trains",
        unit="transitions",
        low=1,
    )
    updates_per_batch: int = setting(
        500,
        "Adam steps of the BNN after each batch of rollouts (TRPO) or every model_every env "
        "steps (the off-policy loop)",
        unit="updates",
        low=1,
    )
    minibatch_size: int = setting(
        10, "transitions in each minibatch of the BNN's training", unit="transitions", low=1
    )
    step_size: float = setting(
        0.01,
        "λ, the step size of the second-order update φ - λ H⁻¹ g whose KL is the IG",
        unit="dimensionless",
        low=0.0, low_open=True,
    )  # fmt: skip
    queue_length: int = setting(
        10, "batch medians of IG whose mean normalizes the bonus", unit="batches", low=1
    )
    ig_clip: float = setting(
        1000.0, "largest IG of one transition, before normalization", unit="nats",
        low=0.0, low_open=True,
    )  # fmt: skip
    information_gain: str = setting(
        "second_order", "how IG is computed: its second-order form or the exact KL",
        choices=IG_METHODS,
    )  # fmt: skip
    exact_update: str = setting(
        "newton",
        "the update of the exact IG: the step φ - λ H⁻¹ g, or Adam steps",
        choices=EXACT_UPDATES,
    )
    exact_steps: int = setting(
        1, "Adam steps on the transition for the exact IG (adam update only)", unit="steps",
        low=1, high=100,
    )  # fmt: skip
    model_every: int = setting(
        5_000,
        "env steps between the BNN's trainings in the off-policy loop, each of "
        "updates_per_batch Adam steps on the replay buffer (5000: the authors' TRPO batch)",
        unit="env steps",
        low=1,
    )
    noise: str = setting(
        AUTO_NOISE,
        "the strategy the off-policy learner acts with (auto: gaussian for ddpg and td3, "
        "none, the learner's own sampling, for sac)",
    )
    noise_params: dict[str, Any] = setting(
        {},
        "the inner strategy's own parameters (a table; a table under a strategy's name "
        "holds that strategy's alone)",
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        inner = [n for n in explorer_names() if n not in NOT_INNER]
        require_choice("VIME's noise (its inner strategy)", self.noise, [AUTO_NOISE, *inner])
        if self.noise != AUTO_NOISE:  # auto's strategy is known with the learner only
            object.__setattr__(self, "noise_params", strategy_values(self.noise_params, self.noise))
            make_params(self.noise, **self.noise_params)  # refused here, naming the value
        for name in ("minibatch_size", "min_pool_size"):
            if getattr(self, name) > self.pool_size:
                raise ValueError(
                    f"{name} must be <= pool_size={self.pool_size} (the pool never holds "
                    f"more), got {getattr(self, name)!r}"
                )

    @property
    def hidden_sizes(self) -> tuple[int, ...]:
        """The BNN's hidden widths, input to output."""
        return (self.hidden_units,) * self.hidden_layers

    def inner_strategy(self, agent: str) -> str:
        """The strategy that acts for ``agent`` (one of ``OFF_POLICY_AGENTS``)."""
        return DEFAULT_NOISE[agent] if self.noise == AUTO_NOISE else self.noise

    def inner_values(self, agent: str) -> dict[str, Any]:
        """The inner strategy's own values for ``agent``: ``noise_params``, the tables of
        other strategies left out."""
        return strategy_values(self.noise_params, self.inner_strategy(agent))


def vime_refusal(where: str) -> str:
    """Why VIME cannot run ``where`` (a learner's name, or a polyrl driver)."""
    return (
        f"explorer 'vime' adds its bonus to the rewards a learner trains on and runs with "
        f"agent {', '.join(VIME_AGENTS)} only (the off-policy ones in the plain loop, "
        f"--algorithm off-policy), not with {where}; use one of those, or another explorer"
    )


@register("vime", VimeParams)
def refuse_outside_a_learner(**_: Any) -> NoReturn:
    """VIME has no actions of its own for polyrl to drive (``polyrl explore``, the warm-up
    strategy, SB3 action noise): it changes the learner's rewards. The plain loop builds
    its inner strategy (``VimeParams.noise``) instead."""
    raise ValueError(vime_refusal("a strategy polyrl drives"))
