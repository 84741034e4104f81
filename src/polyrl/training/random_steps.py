"""The uniform warm-up of the plain loop (``LoopConfig.random_steps``): each learner's
reference default, and where it may apply."""

from __future__ import annotations

from typing import Any

from polyrl.agents.config import REFERENCE_RANDOM_STEPS
from polyrl.checks import require_int_at_least
from polyrl.training.external_learners import settings_learner


def resolve_random_steps(loop: Any) -> int:
    """The env steps of uniform random actions a run of ``loop`` (a ``LoopConfig``, its
    algorithm resolved) starts with: its ``random_steps``, or where that is None the
    reference value of its learner (an SB3 one: its twin's) in the plain loop. None by
    default with the ``warmup`` strategy, a warm-up in place of the uniform one
    (SAC-PolyRL), and none in Algorithm 1, which begins with its exploration phase."""
    plain = loop.algorithm == "off-policy"
    steps = loop.random_steps
    if steps is None:
        reference = REFERENCE_RANDOM_STEPS[settings_learner(loop.agent)]
        steps = reference if plain and loop.explorer != "warmup" else 0
    steps = require_int_at_least("random_steps", steps, 0)
    if steps and not plain:
        raise ValueError(
            f"random_steps must be 0 for algorithm {loop.algorithm} (Algorithm 1 begins with "
            f"its exploration phase, not random actions), got {steps}"
        )
    return steps
