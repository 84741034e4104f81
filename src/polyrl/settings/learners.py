"""Every learner a run may name, and what each one takes: the catalogue of learners.

polyrl's own learners (JAX, ``polyrl.agents``) are declared here from their configs.
Learners of other libraries declare themselves with ``register_learner``; the
Stable-Baselines3 ones are declared in ``polyrl.integrations.sb3_learners``, which the
root package registers on import, so that this layer knows them without importing what
sits above it (nor torch). An external learner takes the settings of a JAX twin
(``sb3-ddpg`` takes DDPG's), so that one config file serves both and their config.json
files record the same settings; what it cannot express is declared beside it, refused
where a file or a flag gives it and listed as not applied otherwise.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from polyrl.agents.config import REFERENCE_RANDOM_STEPS, LearnerConfig, config_for, config_of
from polyrl.agents.config import learner_names as jax_learner_names
from polyrl.checks import require_choice

JAX = "jax"  # the family of polyrl's own learners
# The strategy a JAX run uses where none is named: PolyRL's first form (Algorithm 1).
JAX_DEFAULT_EXPLORER = "polyrl"


@dataclass(frozen=True)
class LearnerDeclaration:
    """What one learner is and takes.

    Attributes:
        name: the ``--agent`` name.
        family: ``jax`` for polyrl's own learners, else the library that runs it
            (``sb3``); a run starts through its family's entry (``polyrl.launch``).
        library: the library's name, for messages.
        twin: the JAX learner whose settings (and ``REFERENCE_RANDOM_STEPS``) it takes.
        settings: its own config dataclass, where it has settings its twin has no name
            for (TRPO's rollout length): the twin's config with those added; None: the
            twin's config as it is.
        default_explorer: the strategy where a run names none.
        explorers: the strategies it runs; None: every strategy polyrl drives.
        explorers_reason: why it runs only ``explorers`` (for the refusal).
        own_explorers: strategies that exist inside this learner and run with it only.
        own_reasons: own explorer -> what it is, for the refusal with another learner
            (``"is <learner>'s own exploration"`` where none is given).
        refused_explorers: explorer -> why this learner cannot run it, for strategies
            it would otherwise take (VIME's bonus with SB3's off-policy learners).
        refused_loop, refused_agent: setting -> why this learner cannot express it;
            refused where a config file or a flag gives it, not applied otherwise.
        plain_loop_only: it runs its own plain loop (no Algorithm 1).
        check: refuses a resolved config (its ``LoopConfig`` and learner config) the
            learner cannot run; None: every valid config runs.
        not_applied: ``"name = value: why"`` lines of what a resolved config
            (``TrainConfig.to_dict()``) leaves unused, for its config.json.
    """

    name: str
    family: str
    twin: str
    default_explorer: str
    library: str = "polyrl"
    settings: type | None = None
    explorers: tuple[str, ...] | None = None
    explorers_reason: str = ""
    own_explorers: tuple[str, ...] = ()
    own_reasons: Mapping[str, str] = field(default_factory=dict)
    refused_explorers: Mapping[str, str] = field(default_factory=dict)
    refused_loop: Mapping[str, str] = field(default_factory=dict)
    refused_agent: Mapping[str, str] = field(default_factory=dict)
    plain_loop_only: bool = False
    check: Callable[[Any, Any], None] | None = None
    not_applied: Callable[[dict[str, Any]], list[str]] | None = None

    @property
    def random_steps_reference(self) -> int:
        """Uniform random steps its plain loop starts with by default (its twin's)."""
        return REFERENCE_RANDOM_STEPS[self.twin]


_EXTERNAL: dict[str, LearnerDeclaration] = {}


def register_learner(declaration: LearnerDeclaration) -> None:
    """Add a learner of another library to the catalogue (``--agent`` accepts its name)."""
    if declaration.family == JAX or declaration.name in jax_learner_names():
        raise ValueError(f"learner {declaration.name!r} is one of polyrl's own")
    require_choice(f"twin of {declaration.name}", declaration.twin, jax_learner_names())
    _EXTERNAL[declaration.name] = declaration


def learner_names() -> list[str]:
    """Every learner a run may name: polyrl's JAX ones, then the registered others."""
    return [*jax_learner_names(), *_EXTERNAL]


def external_learner_names(family: str | None = None) -> list[str]:
    """The registered learners of other libraries (of ``family`` only, where given)."""
    return [n for n, d in _EXTERNAL.items() if family is None or d.family == family]


def declaration(agent: str) -> LearnerDeclaration:
    """Learner ``agent``'s declaration; an unknown name is refused with the closest ones."""
    name = require_choice("agent", agent, learner_names())
    if name in _EXTERNAL:
        return _EXTERNAL[name]
    return LearnerDeclaration(
        name=name, family=JAX, twin=name, default_explorer=JAX_DEFAULT_EXPLORER
    )


def settings_learner(agent: str) -> str:
    """The JAX learner whose settings ``agent`` takes (``agent`` itself for a JAX one)."""
    return declaration(agent).twin


def learner_config(agent: str, **overrides: Any) -> LearnerConfig:
    """Learner ``agent``'s config with ``overrides`` applied: a JAX learner's own, an
    external one's ``settings`` where it declares them, else its twin's.

    Raises:
        ValueError: for an unknown field (naming the closest valid ones) or a bad value.
    """
    learner = declaration(agent)
    if learner.settings is None:
        return config_for(learner.twin, **overrides)
    return config_of(learner.settings, agent, **overrides)


def owner_of(explorer: str) -> LearnerDeclaration | None:
    """The learner that strategy ``explorer`` exists inside (gSDE: SB3's SAC), if any."""
    return next((d for d in _EXTERNAL.values() if explorer in d.own_explorers), None)
