"""What a run spent its env steps on and how often it trained: the accounting columns of
metrics.csv and status.json (``polyrl.training.run_dir.ACCOUNTING_COLUMNS``).

Two methods of one budget can train very differently (Algorithm 1's actor trains only in
its policy phases, and only once B^d is full enough), so every run counts its updates,
the env step of its first actor update and its env steps per phase.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from polyrl.training.run_dir import PHASES
from polyrl.training.run_state import RunState


def count_updates(run: RunState, updates: int, *, actor: bool, every: int, steps: int) -> None:
    """Add ``updates`` critic steps to ``run``'s counts, and the actor steps among them
    where ``actor`` (TD3's actor steps on every ``every``-th critic step, counted since
    the run began, as its learner counts them); ``steps`` is the env steps taken, whose
    transitions the updates drew from."""
    before = run.critic_updates
    run.critic_updates += updates
    if actor:
        new = run.critic_updates // every - before // every
        run.actor_updates += new
        if new and run.first_actor_update is None:
            run.first_actor_update = steps


def accounting(
    run: RunState, invalid_actions: int, explorer: Any = None, bonus: Any = None
) -> dict[str, Any]:
    """The accounting columns' values so far; ``invalid_actions`` is the env runner's
    count of episodes ended at an invalid action; ``explorer``, the plain loop's strategy
    where it hands over between a chain and the policy (one with ``chain_steps`` and
    ``exits``, the 2021 form), gives its chain's steps and exits (None otherwise, and for
    a strategy restored from a checkpoint that predates the count); ``bonus``, the plain
    loop's reward bonus (VIME's, with its ``model_updates``), gives its model's updates."""
    chain_steps = getattr(explorer, "chain_steps", None)
    return {
        "actor_updates": run.actor_updates,
        "critic_updates": run.critic_updates,
        "first_actor_update": run.first_actor_update,
        **{f"steps_{p}": run.phase_steps.get(p, 0) for p in PHASES},
        "invalid_actions": invalid_actions,
        # Adam steps of the bonus's dynamics model (VIME's BNN); 0 without one.
        "model_updates": 0 if bonus is None else bonus.model_updates,
        "steps_chain": chain_steps,
        "chain_exits": None if chain_steps is None else int(np.sum(explorer.exits)),
    }
