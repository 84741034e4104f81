"""Runs that would end without their learner ever training: refused, or warned about.

The replay buffer trains the learner once it holds more than ``learning_starts``
transitions (``TrainingSession.store_and_learn``). So

- ``buffer_size <= learning_starts`` can never train, however long the run: refused by
  ``LoopConfig``;
- ``learning_starts`` at or above the env steps a run adds to that buffer (all its steps
  in the plain loop, its policy-phase steps in Algorithm 1) ends before training starts:
  ``start_run`` warns (``UntrainedRunWarning``, one line on the command line). Such a run
  is still valid, the quickest check that a task, strategy and learner work together.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from polyrl.settings import LoopConfig


class UntrainedRunWarning(UserWarning):
    """The run will end before its learner trains."""


def phase_steps(loop: LoopConfig) -> tuple[int, int]:
    """(exploration-phase, policy-phase) env steps of the run: (0, steps) for the plain
    loop; Algorithm 1's cycles of E then T steps, the last one cut at ``steps``."""
    if loop.algorithm != "polyrl-ddpg":
        return 0, loop.steps
    cycles, rest = divmod(loop.steps, loop.exploration_steps + loop.policy_steps)
    explore = cycles * loop.exploration_steps + min(rest, loop.exploration_steps)
    return explore, loop.steps - explore


def warn_if_untrained(loop: LoopConfig) -> None:
    """Warn where ``loop``'s run ends before its learner (its actor, in Algorithm 1) trains."""
    policy = phase_steps(loop)[1]
    if loop.learning_starts < policy:
        return
    if loop.algorithm == "polyrl-ddpg":
        added = f"the {policy} policy-phase steps the run adds to B^d: the actor never trains"
    else:
        added = f"the run's {policy} env steps: the learner never trains"
    warnings.warn(
        f"learning_starts ({loop.learning_starts}) >= {added}; lower --learning-starts or "
        "raise --steps",
        UntrainedRunWarning,
        stacklevel=3,
    )
