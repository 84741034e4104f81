"""Runs that never train their learner or never use their strategy: refused, warned
about, recorded and set aside.

A replay buffer trains its learner once it holds more than ``learning_starts``
transitions (``TrainingSession.store_and_learn``; Stable-Baselines3 has the same rule),
and a plain loop's first ``random_steps`` act uniformly at random. So

- ``buffer_size <= learning_starts`` can never train, however long the run: refused by
  ``LoopConfig``;
- ``learning_starts`` at or above the env steps a run adds to that buffer (all its steps
  in the plain loop, its policy-phase steps in Algorithm 1) ends before training starts,
  and ``random_steps`` at or above its steps never lets its strategy act: ``start_run``
  warns (``IdleRunWarning``, one line on the command line), for every learner family.
  Such a run is still valid, the quickest check that a task, strategy and learner work
  together;
- what a run did is counted (``polyrl.training.accounting``): a completed run with no
  actor update, or no env step of its strategy, says so in status.json (``idle``), and
  a report sets it aside with that reason instead of ranking it.

VIME's bonus in the plain loop starts only after its BNN first trains (every
``model_every`` env steps once the buffer holds ``min_pool_size``): a run too short for
that, or a buffer smaller than ``min_pool_size``, is warned about alike.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from polyrl.settings.learners import declaration

if TYPE_CHECKING:
    from polyrl.settings import LoopConfig


class IdleRunWarning(UserWarning):
    """The run will end before its learner trains, or before its strategy acts."""


def phase_steps(loop: LoopConfig) -> tuple[int, int]:
    """(exploration-phase, policy-phase) env steps of the run: (0, steps) for the plain
    loop; Algorithm 1's cycles of E then T steps, the last one cut at ``steps``."""
    if loop.algorithm != "polyrl-ddpg":
        return 0, loop.steps
    cycles, rest = divmod(loop.steps, loop.exploration_steps + loop.policy_steps)
    explore = cycles * loop.exploration_steps + min(rest, loop.exploration_steps)
    return explore, loop.steps - explore


def idle_reasons(loop: LoopConfig, explorer: Any = None) -> list[str]:
    """Why ``loop``'s run will end without its learner (its actor, in Algorithm 1)
    training or its strategy acting, or, with ``explorer`` (the run's strategy params),
    without VIME's bonus in the plain loop, one line each; empty for a run that does all."""
    reasons = _vime_reasons(loop, explorer)
    refused = declaration(loop.agent).refused_loop  # TRPO has neither setting
    policy = phase_steps(loop)[1]
    if "learning_starts" not in refused and loop.learning_starts >= policy:
        if loop.algorithm == "polyrl-ddpg":
            added = f"the {policy} policy-phase steps the run adds to B^d: the actor never trains"
        else:
            added = f"the run's {policy} env steps: the learner never trains"
        reasons.append(
            f"learning_starts ({loop.learning_starts}) >= {added}; lower --learning-starts "
            "or raise --steps"
        )
    # gSDE acts from the first step in SB3 (random_steps is not applied there).
    uses_random = "random_steps" not in refused and loop.explorer != "gsde"
    if uses_random and loop.random_steps >= loop.steps:
        reasons.append(
            f"random_steps ({loop.random_steps}) >= the run's {loop.steps} env steps: every "
            f"action is uniform random and strategy {loop.explorer!r} never acts; lower "
            "--random-steps or raise --steps"
        )
    return reasons


def _vime_reasons(loop: LoopConfig, explorer: Any) -> list[str]:
    """The plain loop's VIME bonus starts with the block after the BNN's first training,
    at env step model_every once the buffer holds min_pool_size (polyrl.training.vime_bonus)."""
    if loop.explorer != "vime" or loop.algorithm != "off-policy" or explorer is None:
        return []
    if declaration(loop.agent).family != "jax":  # TRPO trains its BNN after each rollout
        return []
    if explorer.min_pool_size > loop.buffer_size:
        return [
            f"VIME's min_pool_size ({explorer.min_pool_size}) > buffer_size "
            f"({loop.buffer_size}): the replay buffer never holds enough, the BNN never "
            "trains and no transition gets a bonus; lower --min-pool-size"
        ]
    first = max(explorer.model_every, explorer.min_pool_size)
    if first >= loop.steps:
        return [
            f"VIME's BNN first trains at env step {first} (max of model_every and "
            f"min_pool_size) >= the run's {loop.steps} env steps: no transition gets a "
            "bonus; lower --model-every or --min-pool-size, or raise --steps"
        ]
    return []


def warn_if_idle(loop: LoopConfig, explorer: Any = None) -> None:
    """Warn (``IdleRunWarning``) of each of ``idle_reasons(loop, explorer)``."""
    for reason in idle_reasons(loop, explorer):
        warnings.warn(reason, IdleRunWarning, stacklevel=3)


def idle_facts(accounting: Mapping[str, Any]) -> list[str]:
    """What a finished run never did, read from its accounting (status.json's or the last
    metrics row's ``ACCOUNTING_COLUMNS``), one line each; empty where it trained and its
    strategy acted. A count that is missing (older runs) says nothing."""
    facts = []
    if accounting.get("actor_updates") == 0:
        facts.append("its learner never trained (0 actor updates)")
    acted = [accounting.get(k) for k in ("steps_train", "steps_explore")]
    if None not in acted and sum(acted) == 0 and accounting.get("steps_random"):
        facts.append(
            f"its strategy never acted (all {int(accounting['steps_random'])} env steps were "
            "uniform random)"
        )
    return facts
