"""What both training loops share: their state, logging, evaluation and checkpoints.

A loop (``polyrl_ddpg`` or ``off_policy``) owns the order of env steps and updates; the
``TrainingSession`` it runs in counts the steps, writes a metrics row every ``log_every``
steps, evaluates every ``eval_every`` steps, draws the progress bar and checkpoints when
the loop says the env is between episodes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import jax
import numpy as np
from tqdm import tqdm

from polyrl import replay
from polyrl.train import checkpoint
from polyrl.train.compile_clock import compile_seconds
from polyrl.train.config import TrainConfig
from polyrl.train.evaluation import Evaluator
from polyrl.train.rollout import EnvRunner, TransitionBlock
from polyrl.train.run_dir import CHECKPOINT, RunDirectory


@dataclass
class LoopState:
    """Everything that changes as a run trains; all of it is checkpointed.

    Attributes:
        learner: the learner's state pytree (networks, optimisers, its PRNG key).
        buffers: replay buffers by name (``exploration`` is B^e, ``replay`` is B^d).
        buffer_counts: how many transitions each buffer holds, tracked on the host so
            that deciding whether to train needs no device sync.
        explorers: exploration strategies by name.
        eval_rng: the stream the evaluation episodes' resets are seeded from.
        runner_state: the training env runner's stream and counters (``EnvRunner.state``).
        pending: transitions collected but not yet added to a buffer.
        env_step: env steps so far, every phase included.
        cycle: Algorithm 1 episodes (exploration + DDPG phase) completed.
        exploration_steps: exploration-phase steps so far.
        recorded: kept (action, obs, env_step, cycle) blocks of exploration phases.
        last_metrics: the last training call's mean metrics.
        next_log, next_eval, last_checkpoint: env steps of the next row and evaluation,
            and of the last checkpoint.
        last_eval: the last evaluation's mean return.
        wall_time: seconds of training before the current process started.
        rows: rows of metrics.csv written.
    """

    learner: Any
    buffers: dict[str, Any]
    buffer_counts: dict[str, int]
    explorers: dict[str, Any]
    eval_rng: np.random.Generator
    runner_state: dict[str, Any] = field(default_factory=dict)
    pending: TransitionBlock | None = None
    env_step: int = 0
    cycle: int = 0
    exploration_steps: int = 0
    recorded: list[dict[str, np.ndarray]] = field(default_factory=list)
    last_metrics: dict[str, Any] = field(default_factory=dict)
    next_log: int = 0
    next_eval: int = 0
    last_checkpoint: int = 0
    last_eval: float | None = None
    wall_time: float = 0.0
    rows: int = 0


class TrainingSession:
    """Runs the bookkeeping of one training run around a loop.

    Args:
        config: the run's resolved config.
        run_dir: where its files go.
        state: the loop state (fresh or restored from a checkpoint).
        learner: the learner's functions (``polyrl.agents.get_learner``).
        runner: the training env runner, restored to ``state.runner_state``.
        evaluator: the evaluation envs and their stream.
        progress: whether to draw a progress bar (on stderr).
    """

    def __init__(
        self,
        config: TrainConfig,
        run_dir: RunDirectory,
        state: LoopState,
        learner: Any,
        runner: EnvRunner,
        evaluator: Evaluator,
        progress: bool = True,
    ) -> None:
        self.loop = config.loop
        self.run_dir = run_dir
        self.state = state
        self.learner = learner
        self.runner = runner
        self.evaluator = evaluator
        self._config_dict = config.to_dict()
        self._started = time.perf_counter()
        self._wall_offset = state.wall_time  # seconds trained before this process
        self._interval_start = (self.state.env_step, time.perf_counter(), compile_seconds())
        self._excluded = 0.0  # evaluation seconds in the current interval
        self.sps: float | None = None
        self._donated: dict[Any, Any] = {}
        self._bar = tqdm(
            total=self.loop.steps,
            initial=state.env_step,
            unit="step",
            dynamic_ncols=True,
            disable=not progress,
            desc=f"{self.loop.explorer}-{self.loop.agent} {self.loop.env}",
        )

    @property
    def steps_left(self) -> int:
        return self.loop.steps - self.state.env_step

    # --- called by the loops --------------------------------------------------------------

    def store_and_learn(self, buffer: str, block: TransitionBlock, train: Any) -> None:
        """Add ``block`` to buffer ``buffer``; once that buffer holds more than
        ``learning_starts`` transitions, follow with len(block) * ``updates_per_step``
        updates ``train`` (the learner's ``train`` or ``train_critic``) drawn from it.
        Both calls are dispatched without waiting for the device."""
        state = self.state
        batch = block.take()
        n = int(batch.reward.shape[0])
        if n == 0:
            return
        count = min(state.buffer_counts[buffer] + n, state.buffers[buffer].capacity)
        state.buffers[buffer] = replay.add(state.buffers[buffer], batch)
        if count > self.loop.learning_starts:
            state.learner, state.last_metrics = self._donating(train)(
                state.learner, state.buffers[buffer], n * self.loop.updates_per_step
            )
        state.buffer_counts[buffer] = count

    def record_exploration(self, block: TransitionBlock) -> None:
        """Keep every ``record_exploration_every``-th exploration step of ``block`` (before
        it is taken) for exploration.npz."""
        state, n = self.state, block.size
        index = np.arange(state.exploration_steps, state.exploration_steps + n)
        keep = index % self.loop.record_exploration_every == 0
        if keep.any():
            record = {
                "action": block.action[:n][keep].copy(),
                "obs": block.obs[:n][keep].copy(),
                "env_step": (state.env_step + np.arange(n))[keep],
                "cycle": np.full(int(keep.sum()), state.cycle),
            }
            if block.position is not None:
                record["position"] = block.position[:n][keep].copy()
            state.recorded.append(record)
        state.exploration_steps += n

    def after_block(self, n_steps: int, phase: str) -> None:
        """Count ``n_steps`` new env steps; log and evaluate where an interval ended."""
        state = self.state
        state.env_step += n_steps
        self._bar.update(n_steps)
        evaluated = False
        if state.env_step >= state.next_eval or state.env_step >= self.loop.steps:
            self._evaluate()
            evaluated = True
            while state.next_eval <= state.env_step:
                state.next_eval += self.loop.eval_every
        if state.env_step >= state.next_log or state.env_step >= self.loop.steps:
            self._log_row(phase, evaluated)
            while state.next_log <= state.env_step:
                state.next_log += self.loop.log_every

    def at_episode_boundary(self) -> None:
        """The training env is between episodes: checkpoint if one is due."""
        if self.state.env_step - self.state.last_checkpoint >= self.loop.checkpoint_every:
            self.save_checkpoint()

    def save_checkpoint(self) -> None:
        """Write exploration.npz then checkpoint.pkl (the data files never lag behind it)."""
        state = self.state
        state.runner_state = self.runner.state()
        state.last_checkpoint = state.env_step
        state.wall_time = self.wall_time()
        self.write_exploration()
        contents = checkpoint_contents(state)
        checkpoint.save(self.run_dir.file(CHECKPOINT), self._config_dict, contents)
        self.run_dir.flush()
        self.run_dir.write_status("running", env_step=state.env_step)

    def write_exploration(self) -> None:
        blocks = self.state.recorded
        if not blocks:
            return
        self.run_dir.write_exploration(
            **{k: np.concatenate([b[k] for b in blocks]) for k in sorted(blocks[0])}
        )

    def close(self) -> None:
        self._bar.close()
        self.run_dir.close()
        self.evaluator.close()

    def wall_time(self) -> float:
        return self._wall_offset + time.perf_counter() - self._started

    def _donating(self, train: Any) -> Any:
        """``train`` with the learner state's buffers handed over to its result.

        The loop never reads a learner state again once it is trained from, but for a
        step's action dispatched just before (its read is waited for), so the updates
        write in place instead of into fresh memory on every call.
        """
        if train not in self._donated:
            self._donated[train] = jax.jit(train, static_argnums=2, donate_argnums=0)
        return self._donated[train]

    # --- rows and evaluation --------------------------------------------------------------

    def _evaluate(self) -> None:
        # Updates still running asynchronously belong to training, not to the evaluation.
        jax.block_until_ready(self.state.learner)
        start, compiled = time.perf_counter(), compile_seconds()
        self.state.last_eval = self.evaluator.evaluate(
            self.learner.act, self.state.learner, self.state.eval_rng
        )
        # Compilation during the evaluation is already left out through the compile clock.
        self._excluded += (time.perf_counter() - start) - (compile_seconds() - compiled)
        self._bar.set_postfix(eval=f"{self.state.last_eval:.1f}", refresh=False)

    def _log_row(self, phase: str, evaluated: bool) -> None:
        state = self.state
        returns = self.runner.take_returns()
        metrics = {k: float(v) for k, v in jax.device_get(state.last_metrics).items()}
        self.sps = self._interval_sps()
        self.run_dir.append_metrics(
            {
                "env_step": state.env_step,
                "phase": phase,
                "cycle": state.cycle,
                "episode": self.runner.episodes,
                "eval_return": state.last_eval if evaluated else None,
                "train_return": float(np.mean(returns)) if returns else None,
                "critic_loss": metrics.get("critic_loss"),
                "actor_loss": metrics.get("actor_loss"),
                "sps": self.sps,
                "wall_time": self.wall_time(),
            }
        )
        state.rows += 1
        postfix = {"sps": f"{self.sps:.0f}"}
        if state.last_eval is not None:
            postfix["eval"] = f"{state.last_eval:.1f}"
        self._bar.set_postfix(postfix)

    def _interval_sps(self) -> float:
        """Env steps per second since the last row, without compile and evaluation time."""
        step0, time0, compile0 = self._interval_start
        now, compiled = time.perf_counter(), compile_seconds()
        busy = (now - time0) - (compiled - compile0) - self._excluded
        self._interval_start, self._excluded = (self.state.env_step, now, compiled), 0.0
        return (self.state.env_step - step0) / max(busy, 1e-9)


def checkpoint_contents(state: LoopState) -> dict[str, Any]:
    """``state`` as a checkpoint stores it: buffers packed, the rest as it is."""
    contents = dict(vars(state))
    contents["buffers"] = {k: checkpoint.pack_buffer(b) for k, b in state.buffers.items()}
    return contents


def restore_state(contents: dict[str, Any]) -> LoopState:
    """The inverse of ``checkpoint_contents``: arrays back on the device."""
    contents = dict(contents)
    contents["buffers"] = {k: checkpoint.unpack_buffer(b) for k, b in contents["buffers"].items()}
    contents["learner"] = jax.device_put(contents["learner"])
    return LoopState(**contents)
