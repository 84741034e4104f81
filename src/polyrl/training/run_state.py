"""What a run carries, whichever loop trains it, and how it goes into a checkpoint.

``RunState`` is the session's part (the learner, the evaluation stream, counters); each
loop module has a state dataclass of its own (``LoopState`` is what the session reads of
it). A checkpoint is the two together, their replay buffers packed to numpy.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Protocol

import jax
import numpy as np

from polyrl import replay
from polyrl.training import checkpoint


@dataclass
class CountedBuffer:
    """A replay buffer and how many transitions it holds, counted on the host so that
    deciding whether to train needs no device sync."""

    data: replay.ReplayState
    count: int = 0

    @classmethod
    def empty(
        cls, capacity: int, obs_dim: int, action_dim: int, *, bonus: bool = False
    ) -> CountedBuffer:
        """An empty buffer, with a reward-bonus column where ``bonus`` (VIME's)."""
        return cls(replay.init(capacity, obs_dim, action_dim, bonus=bonus))


@dataclass
class RunState:
    """What every run carries, whichever loop trains it; all of it is checkpointed.

    Attributes:
        learner: the learner's state pytree (networks, optimisers, its PRNG key).
        eval_rng: the stream the evaluation episodes' resets are seeded from.
        runner: the training env runner's stream and counters (``EnvRunner.state``).
        env_step: env steps so far, every phase included.
        last_metrics: the last training call's mean metrics.
        next_log, next_eval, last_checkpoint: env steps of the next row and evaluation,
            and of the last checkpoint.
        last_eval: the last evaluation's mean return; best_eval: the best so far, whose
            actor policy-best holds.
        wall_time: seconds of training before the current process started.
        rows: rows of metrics.csv written.
        actor_updates, critic_updates: gradient steps of each so far (TD3's actor: one
            per policy_delay critic steps; Algorithm 1's exploration phase: critic only).
        first_actor_update: env steps taken when the first actor update ran (None
            before it).
        phase_steps: env steps taken in each phase (explore, policy, random, train).
    """

    learner: Any
    eval_rng: np.random.Generator
    runner: dict[str, Any]
    env_step: int = 0
    last_metrics: dict[str, Any] = field(default_factory=dict)
    next_log: int = 0
    next_eval: int = 0
    last_checkpoint: int = 0
    last_eval: float | None = None
    best_eval: float | None = None
    wall_time: float = 0.0
    rows: int = 0
    actor_updates: int = 0
    critic_updates: int = 0
    first_actor_update: int | None = None
    phase_steps: dict[str, int] = field(default_factory=dict)


class LoopState(Protocol):
    """What the session reads of a loop's own state (a dataclass the loop defines)."""

    cycle: int  # Algorithm 1's cycles completed; 0 in a loop without cycles

    exploration_parts: int  # parts of exploration/ written (0 in a loop that records none)

    def take_exploration(self) -> dict[str, np.ndarray] | None:
        """The exploration recorded since the last call, as arrays, and forget it; None
        where there is none."""


# A loop state's field with this metadata is left out of the checkpoint while it is None
# (its dataclass default): a part only some runs have (VIME's bonus) leaves the
# checkpoints of the others as they were, and theirs restore with the default.
OPTIONAL_PART = {"checkpoint": "omit while None"}


def checkpoint_contents(run: RunState, loop_state: LoopState) -> dict[str, Any]:
    """The run's and the loop's state as a checkpoint stores them: buffers packed."""
    loop = {
        f.name: _packed(getattr(loop_state, f.name))
        for f in dataclasses.fields(loop_state)
        if not (f.metadata == OPTIONAL_PART and getattr(loop_state, f.name) is None)
    }
    return {"run": dict(vars(run)), "loop": loop}


def restore_contents(contents: dict[str, Any], loop_class: type) -> tuple[RunState, Any]:
    """The inverse of ``checkpoint_contents``: arrays back on the device."""
    run = dict(contents["run"])
    run["learner"] = jax.device_put(run["learner"])
    loop = {k: _unpacked(v) for k, v in contents["loop"].items()}
    return RunState(**run), loop_class(**loop)


def _packed(value: Any) -> Any:
    if isinstance(value, CountedBuffer):
        return {"counted_buffer": checkpoint.pack_buffer(value.data), "count": value.count}
    return value


def _unpacked(value: Any) -> Any:
    if isinstance(value, dict) and "counted_buffer" in value:
        return CountedBuffer(checkpoint.unpack_buffer(value["counted_buffer"]), value["count"])
    return value
