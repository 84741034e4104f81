"""A run of polyrl's own learners in its run directory: started fresh, resumed from its
last checkpoint, or its state restored to look at.

``start`` and ``resume`` are the JAX family's entries of ``polyrl.launch``, which holds
the run directory's lock around them (``polyrl.training.run_lock``). Both refuse bad input
before writing anything, and the run's status says how it ended
(``polyrl.training.lifecycle``). ``restore_run`` reads a run's checkpoint back into its
typed state.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from polyrl.agents import get_learner
from polyrl.envs.flat_observation import observation_layout
from polyrl.envs.making import make_env
from polyrl.settings import TrainConfig
from polyrl.training import checkpoint
from polyrl.training.behaviour import behaviour_policy
from polyrl.training.environment import agent_spec
from polyrl.training.evaluation import Evaluator, evaluator_for
from polyrl.training.lifecycle import RunLifecycle, RunResult
from polyrl.training.loops import LOOP_STATES, LOOPS
from polyrl.training.memory import require_memory
from polyrl.training.rollout import EnvRunner
from polyrl.training.run_dir import CHECKPOINT, RunDirectory
from polyrl.training.run_state import RunState, checkpoint_contents, restore_contents
from polyrl.training.seeding import Streams
from polyrl.training.session import Callback, TrainingSession


@dataclass(frozen=True)
class RestoredRun:
    """A run's state as its checkpoint holds it.

    Attributes:
        config: the run's config (its config.json).
        run: the session's state (learner, evaluation stream, counters).
        loop: the loop's own state (``polyrl.training.loops.LOOP_STATES``): its buffers,
            its strategy, its cycle.
    """

    config: TrainConfig
    run: RunState
    loop: Any


def start(
    config: TrainConfig,
    run_dir: RunDirectory,
    *,
    force: bool = False,
    progress: bool = True,
    callback: Callback | None = None,
) -> RunResult:
    """Train ``config`` into the new run directory ``run_dir``, whose lock the caller holds.

    Refused (ValueError, nothing written) where the task cannot be made or the run cannot
    be allocated; ``force`` removes the run files already there first.
    """
    env, evaluator = _build_envs(config)  # an unusable env is refused here
    try:
        state = fresh_state(config, env)  # the strategies check themselves on the task's box
    except BaseException:
        env.close()
        evaluator.close()
        raise
    if force:
        run_dir.clear()
    run_dir.write_config(config.to_dict(), observation_layout(env))
    return _train(config, run_dir, state, env, evaluator, progress, callback)


def resume(
    config: TrainConfig,
    run_dir: RunDirectory,
    *,
    progress: bool = True,
    callback: Callback | None = None,
) -> RunResult:
    """Continue the run in ``run_dir`` (its config ``config``, the caller holding its lock)
    from its last checkpoint, from the start if it has none; a run its callback stopped
    goes on to its full budget.

    Refused (ValueError, nothing written) where its checkpoint is corrupt or belongs to
    another config.
    """
    status = run_dir.status() or {}
    env, evaluator = _build_envs(config)
    run_dir.remove_temporaries()  # of the writes a kill cut short
    try:
        state = _restored(config, run_dir, env)
    except BaseException:
        env.close()
        evaluator.close()
        raise
    if state is None:
        run_dir.keep_metrics(0)
        run_dir.keep_exploration(0)
        state = fresh_state(config, env)
    else:
        if status.get("state") == "completed" and "stopped" not in status:
            env.close()
            evaluator.close()
            return RunResult(run_dir.path, state[0].env_step, state[0].last_eval, None)
        run_dir.keep_metrics(state[0].rows)
        run_dir.keep_exploration(state[1].exploration_parts)
    return _train(config, run_dir, state, env, evaluator, progress, callback)


def restore_run(out: str | Path) -> RestoredRun:
    """The state of the run in ``out`` at its last checkpoint.

    Raises ValueError where ``out`` holds no checkpoint, or one that is corrupt or belongs
    to another config.
    """
    run_dir = RunDirectory(out)
    config = TrainConfig.from_dict(run_dir.read_config())
    env = make_env(config.loop.env, config.loop.env_kwargs, config.loop.wrappers)
    try:
        state = _restored(config, run_dir, env)
    finally:
        env.close()
    if state is None:
        raise ValueError(f"{run_dir.file(CHECKPOINT)} does not exist: the run has no checkpoint")
    return RestoredRun(config, *state)


def fresh_state(config: TrainConfig, env: Any) -> tuple[RunState, Any]:
    """A new run's state and its loop's: initial networks, empty buffers, strategies,
    all seeded from the run's named streams."""
    loop = config.loop
    streams = Streams(loop.seed)
    spec = agent_spec(env)
    require_memory(config, spec)  # before a buffer or network too large is allocated
    learner_state = get_learner(loop.agent).init(streams.jax_key("networks"), spec, config.agent)
    # Minibatch sampling runs on its own stream, apart from the weight initialisation.
    learner_state = learner_state.replace(key=streams.jax_key("replay"))
    run = RunState(
        learner=learner_state,
        eval_rng=streams.generator("eval_env"),
        runner={
            "rng": streams.generator("env"),
            "episodes": 0,
            "steps": 0,
            "invalid_actions": 0,
            "finished": [],
        },
        next_log=loop.log_every,
        next_eval=loop.eval_every,
    )
    return run, LOOPS[loop.algorithm].init(config, spec, streams)


def _restored(config: TrainConfig, run_dir: RunDirectory, env: Any) -> tuple[RunState, Any] | None:
    """The run's state at its checkpoint, None where it has none. The checkpoint is read
    into a fresh state of the same config: no class is ever looked up by name from the
    file (``polyrl.training.checkpoint``)."""
    template = checkpoint_contents(*fresh_state(config, env))
    saved = checkpoint.load(run_dir.file(CHECKPOINT), config.to_dict(), template)
    if saved is None:
        return None
    return restore_contents(saved, LOOP_STATES[config.loop.algorithm])


def _build_envs(config: TrainConfig) -> tuple[Any, Evaluator]:
    loop = config.loop
    env = make_env(loop.env, loop.env_kwargs, loop.wrappers)
    try:
        evaluator = evaluator_for(loop)
    except BaseException:
        env.close()
        raise
    return env, evaluator


def _train(
    config: TrainConfig,
    run_dir: RunDirectory,
    state: tuple[RunState, Any],
    env: Any,
    evaluator: Evaluator,
    progress: bool,
    callback: Callback | None,
) -> RunResult:
    loop = config.loop
    run, loop_state = state
    learner = get_learner(loop.agent)
    runner = EnvRunner(env, np.random.default_rng())
    runner.restore(run.runner)
    lifecycle = RunLifecycle(run_dir)
    session = TrainingSession(
        config, run_dir, run, loop_state, learner, runner, evaluator, progress, callback,
        stop_request=lifecycle.stop,
    )  # fmt: skip
    policy = behaviour_policy(learner, Streams(loop.seed).jax_key("policy"))
    run_dir.tensorboard.write_settings(config.to_dict())
    try:
        with lifecycle.running(lambda: run.env_step, lambda: run.last_checkpoint):
            LOOPS[loop.algorithm].run(session, loop_state, policy)
            lifecycle.interrupted_unless_done(run.env_step, loop.steps)
            session.flush()  # a block still queued where the callback stopped the run
            runner.abandon_episode()
            session.save_checkpoint()
            session.save_policy("final")
            final = {"eval_return": run.last_eval, "best_eval_return": run.best_eval}
            run_dir.tensorboard.write_hparams(
                config.to_dict(), {k: v for k, v in final.items() if v is not None}, run.env_step
            )
    finally:
        session.close()
        env.close()
    stopped = {"stopped": session.stop_reason} if session.stop_reason else {}
    lifecycle.completed(
        env_step=run.env_step, last_eval=run.last_eval, **stopped, **session.accounting()
    )
    return RunResult(run_dir.path, run.env_step, run.last_eval, session.sps)
