"""A method as a figure names it: a reader's name for a report's internal label.

A report groups runs under labels made from their settings (``methods.group_by_method``):
``pink + ddpg``, ``polyrl + ddpg (step_size=0.004)``, ``warmup + sac
(strategy=polyrl-2021)``. Tables and CSVs keep those labels, which name the settings
exactly; a figure that stands alone gives the names the results page uses in its tables
(docs/results.md): strategies and learners as prose writes them, ``pink + DDPG``,
``PolyRL first form + DDPG``, a learner with no strategy of its own alone (``SB3's
TRPO``), and a warm-up method by its learner and the strategy of its warm-up, ``SAC,
PolyRL 2021 form warm-up``.
"""

from __future__ import annotations

# Learners as prose writes them; any other is left as its label spells it.
_LEARNERS = {
    "ddpg": "DDPG",
    "sac": "SAC",
    "td3": "TD3",
    "trpo": "TRPO",
    "sb3-sac": "SB3's SAC",
    "sb3-td3": "SB3's TD3",
    "sb3-ddpg": "SB3's DDPG",
    "sb3-trpo": "SB3's TRPO",
}
# Strategies as prose writes them; any other is left as its label spells it.
_STRATEGIES = {
    "polyrl": "PolyRL first form",
    "polyrl-2021": "PolyRL 2021 form",
    "gaussian": "Gaussian",
    "ou": "OU",
    "vime": "VIME",
}
NO_STRATEGY = "none"  # the learner acts on its own: the method is the learner alone
WARMUP = "warmup"  # the strategy whose runs act with another strategy for a first stretch


def display_name(label: str) -> str:
    """The reader's name of a method's internal ``label``.

    ``warmup + sac (strategy=polyrl-2021)`` -> ``SAC, PolyRL 2021 form warm-up`` (the
    sensitivity section's ``warmup + sac (polyrl-2021)`` too); ``none + sb3-trpo`` ->
    ``SB3's TRPO``; any other setting in the parentheses stays, written ``name = value``:
    ``polyrl + ddpg (step_size=0.004)`` -> ``PolyRL first form + DDPG (step_size =
    0.004)``. A label of a strategy alone (``pink``) and one that is no ``strategy +
    learner`` pair are returned as they are.
    """
    base, has_settings, rest = label.partition(" (")
    strategy, plus, learner = base.partition(" + ")
    if not plus or (has_settings and not rest.endswith(")")):
        return label
    settings = [s for s in rest[:-1].split(", ") if s] if has_settings else []
    learner_name = _LEARNERS.get(learner, learner)
    if strategy == WARMUP:
        inner = [s for s in settings if s.startswith("strategy=") or "=" not in s]
        if inner:
            settings.remove(inner[0])
            warm = inner[0].rpartition("=")[2]
            name = f"{learner_name}, {_STRATEGIES.get(warm, warm)} warm-up"
        else:
            name = f"{learner_name}, warm-up"
    elif strategy == NO_STRATEGY:
        name = learner_name
    else:
        name = f"{_STRATEGIES.get(strategy, strategy)} + {learner_name}"
    shown = [s.replace("=", " = ", 1) for s in settings]
    return f"{name} ({', '.join(shown)})" if shown else name
