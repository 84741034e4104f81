"""What every training loop runs in: the run's state, learning, logging, evaluation and
checkpoints.

A loop (``polyrl_ddpg`` or ``off_policy``) owns the order of env steps and updates and
its own typed state; the ``TrainingSession`` it runs in holds the learner, counts the
steps, writes a metrics row every ``log_every`` steps, evaluates every ``eval_every``
steps, draws the progress bar and checkpoints when the loop says the env is between
episodes.

The loops act with ``behaviour.behaviour_policy``, one jitted call per env step, and
pipeline acting and learning: a loop hands a finished block to ``learn_later`` and calls ``flush``
right after dispatching the next step's action, so that the block's updates run on the
device while the host steps the env.

Learning is two jitted calls per block of k steps: ``polyrl.replay.add`` (in place, its
buffer donated), then the learner's ``train_in_place`` of k * updates_per_step updates
(its learner state donated too). They stay two calls on purpose (``polyrl.replay.add``
says why). Each block's updates draw from the blocks before it. With k = 1 (one update
per env step) the actor acting on a step has had as many updates as in the unpipelined
order (Stable-Baselines3's), each drawn one step behind in the data; with k > 1 only a
block's first step acts before the previous block's updates, and the others wait for
them. With one update per env step on a CPU, the env step and the host's share of the
loop leave the critical path (figures in docs/benchmarks.md).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import numpy as np
from tqdm import tqdm

from polyrl import replay
from polyrl.agents import Learner
from polyrl.agents.policy_file import RUN_POLICIES, save_policy
from polyrl.envs.flat_observation import observation_layout
from polyrl.settings import TrainConfig
from polyrl.training import checkpoint
from polyrl.training.accounting import accounting, count_updates
from polyrl.training.behaviour import acting_view
from polyrl.training.compile_clock import compile_seconds
from polyrl.training.divergence import check_metrics
from polyrl.training.evaluation import Evaluator, films
from polyrl.training.interruption import StopRequest
from polyrl.training.rollout import EnvRunner, TransitionBlock
from polyrl.training.run_dir import CHECKPOINT, RunDirectory
from polyrl.training.run_state import CountedBuffer, LoopState, RunState, checkpoint_contents

TrainFn = Any  # a learner's train_in_place or train_critic_in_place


@dataclass(frozen=True)
class RunEvent:
    """What a run's callback is told: an evaluation (with its returns) or a checkpoint.

    Attributes:
        kind: ``evaluation`` or ``checkpoint``.
        env_step: env steps so far.
        returns: the evaluation episodes' returns (K,); None at a checkpoint.
        mean_return: their mean; at a checkpoint, the last evaluation's.
        video: the mp4 of the evaluation's first episode, where it was filmed
            (``capture_video``); None otherwise.
    """

    kind: str
    env_step: int
    returns: np.ndarray | None
    mean_return: float | None
    video: Path | None = None


# callback(event) -> False stops the run cleanly (anything else lets it go on).
Callback = Callable[[RunEvent], Any]


class TrainingSession:
    """Runs the bookkeeping of one training run around a loop.

    Args:
        config: the run's resolved config.
        run_dir: where its files go.
        run: the run's state (fresh or restored from a checkpoint).
        loop_state: the loop's own state, checkpointed beside ``run``; its
            ``take_exploration()`` gives what to add to exploration/ at a checkpoint.
        learner: the learner's functions (``polyrl.agents.get_learner``).
        runner: the training env runner, restored to ``run.runner``.
        evaluator: the evaluation envs and their stream.
        progress: whether to draw a progress bar (on stderr).
        callback: called at each evaluation and checkpoint; returning False stops the
            run at the next step (``stop_reason`` then says why).
        stop_request: set by SIGINT or SIGTERM (``polyrl.training.lifecycle``): the
            session checkpoints at the next checkpointable point if it comes soon, and the
            loop stops.
    """

    def __init__(
        self,
        config: TrainConfig,
        run_dir: RunDirectory,
        run: RunState,
        loop_state: LoopState,
        learner: Learner,
        runner: EnvRunner,
        evaluator: Evaluator,
        progress: bool = True,
        callback: Callback | None = None,
        stop_request: StopRequest | None = None,
    ) -> None:
        self.loop = config.loop
        self.callback = callback
        self.stop_reason: str | None = None
        self.stop_request = stop_request or StopRequest()
        self.run_dir = run_dir
        self.run = run
        self.loop_state = loop_state
        self.learner = learner
        self.runner = runner
        self.evaluator = evaluator
        self._config_dict = config.to_dict()
        # Critic steps per actor step: TD3 delays its actor, DDPG and SAC do not.
        self._actor_every = int(getattr(config.agent, "policy_delay", 1))
        self._started = time.perf_counter()
        self._wall_offset = run.wall_time  # seconds trained before this process
        self._interval_start = (run.env_step, time.perf_counter(), compile_seconds())
        self._excluded = 0.0  # evaluation seconds in the current interval
        self._queued: tuple[CountedBuffer, TransitionBlock, TrainFn] | None = None
        self.sps: float | None = None
        self._bar = tqdm(
            total=self.loop.steps,
            initial=run.env_step,
            unit="step",
            dynamic_ncols=True,
            disable=not progress,
            desc=f"{self.loop.explorer}-{self.loop.agent} {self.loop.env}",
        )

    @property
    def steps_left(self) -> int:
        """Env steps still to take: none once the callback or a signal has stopped the run."""
        if self.stop_reason or self.stop_request.stop_now():
            return 0
        return self.loop.steps - self.run.env_step

    # --- learning -------------------------------------------------------------------------

    def store_and_learn(
        self, buffer: CountedBuffer, block: TransitionBlock, train: TrainFn
    ) -> None:
        """Add ``block`` to ``buffer``; once it holds more than ``learning_starts``
        transitions, follow with len(block) * ``updates_per_step`` updates ``train`` (a
        learner's ``train_in_place`` or ``train_critic_in_place``) drawn from it. Both
        calls are dispatched without waiting for the device.

        A buffer with a bonus column (the plain loop's with VIME) takes the block's bonus
        from the loop's ``bonus`` first, computed before the block is in it, and the
        bonus's model trains on the buffer after (``polyrl.training.vime_bonus``); those
        calls wait for the device, so that their cost is measured whole."""
        batch = block.take()
        n = int(batch.reward.shape[0])
        if n == 0:
            return
        count = min(buffer.count + n, buffer.data.capacity)
        # A buffer with a bonus column (VIME's) takes the block's bonus with it.
        reward_bonus = self._reward_bonus if buffer.data.bonus is not None else None
        bonus = None if reward_bonus is None else reward_bonus.block_bonus(batch, self.runner.steps)
        buffer.data = replay.add(buffer.data, batch, bonus)
        if count > self.loop.learning_starts:
            updates = n * self.loop.updates_per_step
            self.run.learner, self.run.last_metrics = train(self.run.learner, buffer.data, updates)
            # Every transition is added as its block ends, before it learns.
            actor = train is not self.learner.train_critic_in_place
            count_updates(
                self.run, updates, actor=actor, every=self._actor_every, steps=self.runner.steps
            )
        buffer.count = count
        if reward_bonus is not None:  # the dynamics model learns from the buffer, block in
            reward_bonus.train_on(buffer, self.runner.steps)

    def learn_later(self, buffer: CountedBuffer, block: TransitionBlock, train: TrainFn) -> None:
        """``store_and_learn`` at the next ``flush``: after the next step's action has been
        dispatched, so that the updates run while the env steps."""
        self.flush()
        self._queued = (buffer, block, train)

    def flush(self) -> None:
        """Dispatch the learning ``learn_later`` queued, if any."""
        if self._queued is not None:
            queued, self._queued = self._queued, None
            self.store_and_learn(*queued)

    # --- counting, logging, checkpoints ---------------------------------------------------

    def after_block(self, n_steps: int, phase: str) -> None:
        """Count ``n_steps`` new env steps; log and evaluate where an interval ended."""
        run = self.run
        run.env_step += n_steps
        run.phase_steps[phase] = run.phase_steps.get(phase, 0) + n_steps
        self._bar.update(n_steps)
        if run.env_step >= min(run.next_eval, run.next_log, self.loop.steps):
            self._check_learning()  # before an evaluation or a row records a diverged learner
        evaluated = False
        if run.env_step >= run.next_eval or run.env_step >= self.loop.steps:
            self._evaluate(films(self.loop, run.next_eval, last=run.env_step >= self.loop.steps))
            evaluated = True
            while run.next_eval <= run.env_step:
                run.next_eval += self.loop.eval_every
        if run.env_step >= run.next_log or run.env_step >= self.loop.steps:
            self._log_row(phase, evaluated)
            while run.next_log <= run.env_step:
                run.next_log += self.loop.log_every

    def at_episode_boundary(self) -> None:
        """The training env is between episodes: checkpoint if one is due, or if a signal
        asked the run to stop (which it then does)."""
        if self.stop_request.requested:
            if not self.stop_request.stop_now():  # a safe point, in time: resume from here
                self.save_checkpoint()
                self.stop_request.checkpointed = True
            return
        if self.run.env_step - self.run.last_checkpoint >= self.loop.checkpoint_every:
            self.save_checkpoint()

    def save_checkpoint(self) -> None:
        """Write the exploration recorded since the last checkpoint, then the checkpoint (the
        data files never lag behind it).

        Learning still queued stays queued: the loop's state holds its block, and the
        loop queues it again when it resumes.
        """
        run = self.run
        self._check_learning()  # a diverged learner never replaces a good checkpoint
        run.runner = self.runner.state()
        previous, run.last_checkpoint = run.last_checkpoint, run.env_step  # saved with it
        run.wall_time = self.wall_time()
        try:
            exploration = self.loop_state.take_exploration()
            if exploration is not None:
                self.run_dir.append_exploration(self.loop_state.exploration_parts, **exploration)
                self.loop_state.exploration_parts += 1
            contents = checkpoint_contents(run, self.loop_state)
            checkpoint.save(self.run_dir.file(CHECKPOINT), self._config_dict, contents)
        except BaseException:  # a file that did not fit: the last checkpoint is the one before
            run.last_checkpoint = previous
            raise
        self.run_dir.flush()
        self.run_dir.write_status(
            "running", env_step=run.env_step, last_eval=run.last_eval, **self.accounting()
        )
        self._tell(RunEvent("checkpoint", run.env_step, None, run.last_eval))

    @property
    def _reward_bonus(self) -> Any:
        """The loop's reward bonus (the plain loop's ``VimeReward``), None without one."""
        return getattr(self.loop_state, "bonus", None)

    def accounting(self) -> dict[str, int | None]:
        """Updates and env steps per phase so far (``polyrl.training.accounting``)."""
        explorer = getattr(self.loop_state, "explorer", None)  # the plain loop's strategy
        return accounting(self.run, self.runner.invalid_actions, explorer, self._reward_bonus)

    def close(self) -> None:
        self._bar.close()
        self.run_dir.close()
        self.evaluator.close()

    def wall_time(self) -> float:
        return self._wall_offset + time.perf_counter() - self._started

    def _check_learning(self) -> None:
        """Raise ``DivergedError`` where the last training call's metrics are not finite."""
        metrics = {k: float(v) for k, v in jax.device_get(self.run.last_metrics).items()}
        check_metrics(metrics, self.run.env_step)

    def _evaluate(self, film: bool) -> None:
        """Evaluate the actor, its first episode filmed where ``film``; rendering and
        encoding count as evaluation time, left out of the interval's sps."""
        # Updates still running asynchronously belong to training, not to the evaluation.
        jax.block_until_ready(self.run.learner)
        start, compiled = time.perf_counter(), compile_seconds()
        # The actor alone is handed to each step's call (behaviour.acting_view says why).
        actor = acting_view(self.run.learner, self.learner.acting_fields)
        video = self.run_dir.video(self.run.env_step) if film else None
        returns = self.evaluator.evaluate(self.learner.act, actor, self.run.eval_rng, video)
        self.run.last_eval = float(returns.mean())
        self.run_dir.tensorboard.write_evaluation(self.run.env_step, returns)
        if self.run.best_eval is None or self.run.last_eval > self.run.best_eval:
            self.run.best_eval = self.run.last_eval
            self.save_policy("best")
        self._tell(RunEvent("evaluation", self.run.env_step, returns, self.run.last_eval, video))
        # Compilation during the evaluation is already left out through the compile clock.
        self._excluded += (time.perf_counter() - start) - (compile_seconds() - compiled)
        self._bar.set_postfix(eval=f"{self.run.last_eval:.1f}", refresh=False)

    def _tell(self, event: RunEvent) -> None:
        stopped = self.callback is not None and self.callback(event) is False
        # A stop asked at the budget's last step stops nothing: the run trained it whole.
        if stopped and event.env_step < self.loop.steps:
            self.stop_reason = f"the callback stopped the run at its {event.kind} at env step "
            self.stop_reason += str(event.env_step)

    def save_policy(self, which: str) -> None:
        """Write the actor as the run's policy file ``which`` (final or best)."""
        save_policy(
            self.run_dir.path,
            RUN_POLICIES[which],
            self.run.learner,
            env_id=self.loop.env,
            env_kwargs=self.loop.env_kwargs,
            wrappers=self.loop.wrappers,
            extra={"env_step": self.run.env_step, "eval_return": self.run.last_eval},
            observation_layout=observation_layout(self.runner.env),
        )

    def _log_row(self, phase: str, evaluated: bool) -> None:
        run = self.run
        finished = self.runner.take_finished()
        returns = [r for _, r, _ in finished]
        self.run_dir.tensorboard.write_episodes(finished)
        metrics = {k: float(v) for k, v in jax.device_get(run.last_metrics).items()}
        self.sps = self._interval_sps()
        self.run_dir.append_metrics(
            {
                "env_step": run.env_step,
                "phase": phase,
                "cycle": self.loop_state.cycle,
                "episode": self.runner.episodes,
                "eval_return": run.last_eval if evaluated else None,
                "train_return": float(np.mean(returns)) if returns else None,
                "critic_loss": metrics.get("critic_loss"),
                "actor_loss": metrics.get("actor_loss"),
                "sps": self.sps,
                "wall_time": self.wall_time(),
                **({} if self._reward_bonus is None else self._reward_bonus.take_metrics()),
                **self.accounting(),
            }
        )
        run.rows += 1
        postfix = {"sps": f"{self.sps:.0f}"}
        if run.last_eval is not None:
            postfix["eval"] = f"{run.last_eval:.1f}"
        self._bar.set_postfix(postfix)

    def _interval_sps(self) -> float:
        """Env steps per second since the last row, without compile and evaluation time."""
        step0, time0, compile0 = self._interval_start
        now, compiled = time.perf_counter(), compile_seconds()
        busy = (now - time0) - (compiled - compile0) - self._excluded
        self._interval_start, self._excluded = (self.run.env_step, now, compiled), 0.0
        return (self.run.env_step - step0) / max(busy, 1e-9)
