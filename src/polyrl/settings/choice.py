"""The one place a run's choices are made: its learner, its strategy, its loop, its
family (JAX or another library's) and its uniform warm-up.

``choose`` is called by ``LoopConfig`` as it is built, and a run's ``LoopConfig`` is built
only by the settings layer (``resolve_config``, ``resolve_sweep_point`` and
``TrainConfig.from_dict``, which the API, the sweep grid and the sweep worker call), so
every path of a run (train, resume, sweep, benchmark, Stable-Baselines3) makes its
choices here and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass

from polyrl.checks import require_choice, require_int_at_least
from polyrl.explore import explorer_names
from polyrl.settings.learners import LearnerDeclaration, declaration, owner_of

# The training loops ``algorithm`` names (``polyrl.training.loops``); ``auto`` chooses.
ALGORITHMS = ("polyrl-ddpg", "off-policy")
AUTO = "auto"


@dataclass(frozen=True)
class Choice:
    """What a run is.

    Attributes:
        agent: the learner.
        explorer: the exploration strategy.
        algorithm: the training loop, ``polyrl-ddpg`` (Algorithm 1) or ``off-policy``.
        family: ``jax`` (polyrl's own learners) or the other library's (``sb3``).
        random_steps: env steps of uniform random actions the run starts with.
    """

    agent: str
    explorer: str
    algorithm: str
    family: str
    random_steps: int


def choose(agent: str, explorer: str | None, algorithm: str, random_steps: int | None) -> Choice:
    """The run's choices from its settings; None and ``auto`` choose the default.

    - ``explorer`` None: the learner's default strategy (polyrl's learners: ``polyrl``;
      SB3's DDPG and TD3: ``gaussian``; SB3's SAC and TRPO: ``none``).
    - ``algorithm`` auto: Algorithm 1 (``polyrl-ddpg``) for polyrl's learners with
      ``--explorer polyrl``, the plain loop otherwise (another library runs its own).
    - ``random_steps`` None: the learner's reference (DDPG 0, TD3 25,000, SAC 10,000) in
      the plain loop, none with the ``warmup`` strategy (a warm-up in place of the uniform
      one, SAC-PolyRL) and none in Algorithm 1, which begins with its exploration phase.

    Raises ValueError naming the value, what is allowed and, for names, the closest ones.
    """
    learner = declaration(agent)
    explorer = learner.default_explorer if explorer is None else explorer
    explorer = require_choice("explorer", explorer, explorer_names())
    _check_strategy(learner, explorer)
    algorithm = require_choice("algorithm", algorithm, (AUTO, *ALGORITHMS))
    if algorithm == AUTO:
        algorithm_1 = explorer == "polyrl" and not learner.plain_loop_only
        algorithm = "polyrl-ddpg" if algorithm_1 else "off-policy"
    if explorer == "vime" and algorithm == "polyrl-ddpg":
        raise ValueError(
            "explorer 'vime' adds its bonus to the rewards of the plain off-policy loop's "
            "replay buffer and cannot run in Algorithm 1 (algorithm polyrl-ddpg, whose "
            "exploration is its chain); set algorithm to off-policy (or auto), got "
            f"{algorithm!r}"
        )
    if learner.plain_loop_only and algorithm != "off-policy":
        raise ValueError(
            f"algorithm must be off-policy for {learner.name} ({learner.library} runs its own "
            f"plain loop), got {algorithm!r}"
        )
    plain = algorithm == "off-policy"
    if random_steps is None:
        random_steps = learner.random_steps_reference if plain and explorer != "warmup" else 0
    random_steps = require_int_at_least("random_steps", random_steps, 0)
    if random_steps and not plain:
        raise ValueError(
            f"random_steps must be 0 for algorithm {algorithm} (Algorithm 1 begins with "
            f"its exploration phase, not random actions), got {random_steps}"
        )
    return Choice(learner.name, explorer, algorithm, learner.family, random_steps)


def _check_strategy(learner: LearnerDeclaration, explorer: str) -> None:
    """Refuse a strategy the learner does not run, or one that exists inside another."""
    owner = owner_of(explorer)
    if owner is not None and owner.name != learner.name:
        what = owner.own_reasons.get(explorer, f"is {owner.name}'s own exploration")
        raise ValueError(
            f"explorer {explorer!r} {what} and runs with agent {owner.name} only, not with "
            f"{learner.name}; use --agent {owner.name}, or another explorer"
        )
    if explorer in learner.refused_explorers:
        raise ValueError(
            f"explorer {explorer!r} {learner.refused_explorers[explorer]}, not with "
            f"{learner.name}; use another agent or another explorer"
        )
    if learner.explorers is not None and explorer not in learner.explorers:
        allowed = " or ".join(learner.explorers)
        raise ValueError(
            f"{learner.name} {learner.explorers_reason}; set explorer to {allowed}, "
            f"got {explorer!r}"
        )
