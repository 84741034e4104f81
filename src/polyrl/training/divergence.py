"""A run whose learning diverged stops as failed, saying "diverged at env step N".

Two checks, neither of which waits on the device more than the run already does:

- every action given to the training env must be finite (``EnvRunner.step``): an actor
  whose weights went NaN or infinite shows it in the very next action;
- the learner's metrics must be finite where the session reads them anyway, before an
  evaluation, a metrics row or a checkpoint. ``actor_loss`` alone may be NaN: it is NaN
  by design where only the critic was trained (``polyrl.agents.common.critic_only``), and
  an actor that diverged shows in its actions.

The run's status is then ``failed``, with the message as its error and ``diverged_at``
the env step; a sweep does not rerun it unless ``--retry-failed`` (it would diverge again
at the same step: every run is deterministic).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

# Metrics that are NaN on purpose in part of a run (see above).
_NAN_ALLOWED = ("actor_loss",)


class DivergedError(FloatingPointError):
    """Learning produced a non-finite loss or action at env step ``env_step``."""

    def __init__(self, env_step: int, what: str) -> None:
        super().__init__(f"diverged at env step {env_step}: {what}")
        self.env_step = env_step


def check_action(action: np.ndarray, env_step: int) -> None:
    """Refuse to step the env with a non-finite ``action`` (action_dim,) at ``env_step``
    (1 for a run's first step)."""
    if not np.isfinite(action).all():
        raise DivergedError(env_step, f"the action is not finite ({np.asarray(action)})")


def check_metrics(metrics: Mapping[str, float], env_step: int) -> None:
    """Refuse non-finite learner ``metrics`` (name -> value) at ``env_step``."""
    for name, value in sorted(metrics.items()):
        if math.isfinite(value) or (name in _NAN_ALLOWED and math.isnan(value)):
            continue
        raise DivergedError(env_step, f"the learner's {name} is {value}")
