"""VIME's settings (Houthooft et al., 2016), declared as every strategy's params are.

VIME is no action strategy: its bonus, η times the information a transition adds about a
learned dynamics model, goes into the learner's rewards. Its model and the information
gain live in ``polyrl.agents.vime`` (JAX, a layer above); its settings are declared here,
without JAX, so that the strategy's name and its params are known to the settings, config
files (``[explorer.vime]``) and ``polyrl train --help`` as every strategy's are. It runs
with ``--agent sb3-trpo`` only (``polyrl.integrations.sb3_vime``): nothing polyrl drives
step by step can run it, so its registered factory refuses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, NoReturn

from polyrl.explore.base import register
from polyrl.explore.params import StrategyParams, setting

IG_METHODS = ("second_order", "exact")
EXACT_UPDATES = ("newton", "adam")
# The learners that run VIME: its bonus is added to their rollouts' rewards.
VIME_AGENTS = ("sb3-trpo",)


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
        100_000, "transitions the FIFO replay pool holds", unit="transitions", low=1
    )
    min_pool_size: int = setting(
        500, "transitions in the pool before the BNN trains", unit="transitions", low=1
    )
    updates_per_batch: int = setting(
        500, "Adam steps of the BNN after each batch of rollouts", unit="updates", low=1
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

    def __post_init__(self) -> None:
        super().__post_init__()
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


def vime_refusal(where: str) -> str:
    """Why VIME cannot run ``where`` (a learner's name, or a polyrl driver)."""
    return (
        f"explorer 'vime' adds its bonus to the rewards of a learner's rollouts and runs with "
        f"agent {' or '.join(VIME_AGENTS)} only, not with {where}; use --agent "
        f"{VIME_AGENTS[0]}, or another explorer"
    )


@register("vime", VimeParams)
def refuse_outside_trpo(**_: Any) -> NoReturn:
    """VIME has no actions of its own for polyrl to drive (``polyrl explore``, the warm-up
    strategy, SB3 action noise): it changes the learner's rewards."""
    raise ValueError(vime_refusal("a strategy polyrl drives"))
