"""Starting and resuming a training run in its run directory.

``start_run`` trains a config from scratch into a new run directory; ``resume_run``
continues one from its last checkpoint. Both refuse bad input before writing anything,
and both leave status.json saying how the run ended: completed; interrupted by SIGINT or
SIGTERM (``polyrl.training.interruption``); or failed, with the error and traceback, a
diverged run saying so (``polyrl.training.divergence``). Each holds the run directory's
lock (``polyrl.training.run_lock``) for the whole run: a second process is refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from polyrl.agents import get_learner
from polyrl.training import checkpoint
from polyrl.training.config import TrainConfig
from polyrl.training.divergence import DivergedError
from polyrl.training.environment import agent_spec, make_env
from polyrl.training.evaluation import Evaluator
from polyrl.training.external_learners import is_external
from polyrl.training.interruption import RunInterrupted, stop_on_signals
from polyrl.training.loops import LOOP_STATES, LOOPS
from polyrl.training.memory import require_memory
from polyrl.training.rollout import EnvRunner
from polyrl.training.run_dir import CHECKPOINT, RunDirectory
from polyrl.training.run_lock import held
from polyrl.training.run_state import RunState, checkpoint_contents, restore_contents
from polyrl.training.seeding import Streams
from polyrl.training.session import Callback, TrainingSession, behaviour_policy
from polyrl.training.untrained import warn_if_untrained


@dataclass(frozen=True)
class RunResult:
    """How a run ended."""

    path: Path
    env_step: int
    last_eval: float | None  # mean evaluation return at the end
    sps: float | None  # env steps per second over the last interval


def start_run(
    config: TrainConfig,
    out: str | Path,
    *,
    force: bool = False,
    progress: bool = True,
    callback: Callback | None = None,
) -> RunResult:
    """Train ``config`` into the new run directory ``out``.

    Refused (ValueError, nothing written) where ``out`` already holds a run, unless
    ``force``, which removes that run's files first. ``callback`` is told of every
    evaluation and checkpoint (``polyrl.training.session.RunEvent``); returning False stops
    the run cleanly: status completed, with ``stopped`` saying why, and resumable later.
    Refused (``RunBusyError``) where another process is training in ``out``.
    """
    run_dir = RunDirectory(out)
    with held(run_dir.path, "--out"):  # a live run is refused before its files are read
        return _start_locked(config, run_dir, force, progress, callback)


def _start_locked(
    config: TrainConfig,
    run_dir: RunDirectory,
    force: bool,
    progress: bool,
    callback: Callback | None,
) -> RunResult:
    env, evaluator = _build_envs(config)  # an unusable env is refused here
    if run_dir.holds_run_files() and not force:
        env.close()
        evaluator.close()
        status = run_dir.status() or {}
        if status.get("state") == "completed":
            raise ValueError(
                f"--out {str(run_dir.path)!r} holds a completed run; choose another "
                "directory or pass --force to overwrite it"
            )
        # Not live (this process holds its lock): "running" means its process died.
        state = status.get("state", "no status").replace("running", "its process died")
        raise ValueError(
            f"--out {str(run_dir.path)!r} holds an unfinished run ({state}); continue it "
            f"with --resume {str(run_dir.path)!r}, or pass --force to start it over"
        )
    try:
        state = _fresh_state(config, env)  # the strategies check themselves on the task's box
    except BaseException:
        env.close()
        evaluator.close()
        raise
    warn_if_untrained(config.loop)
    if force:
        run_dir.clear()
    run_dir.write_config(config.to_dict())
    return _train(config, run_dir, state, env, evaluator, progress, callback)


def resume_run(
    out: str | Path, *, progress: bool = True, callback: Callback | None = None
) -> RunResult:
    """Continue the run in ``out`` from its last checkpoint (from the start if it has none);
    a run its callback stopped goes on to its full budget.

    Refused (ValueError, nothing written) where ``out`` is not a run directory, its config
    is invalid, or its checkpoint is corrupt or belongs to another config; and
    (``RunBusyError``) where another process is training it.
    """
    run_dir = RunDirectory(out)
    if not run_dir.path.is_dir():
        raise ValueError(f"--resume {str(run_dir.path)!r}: no such run directory")
    with held(run_dir.path, "--resume"):
        return _resume_locked(run_dir, progress, callback)


def _resume_locked(run_dir: RunDirectory, progress: bool, callback: Callback | None) -> RunResult:
    config_dict = run_dir.read_config()
    if "stable_baselines3" in config_dict:  # written by polyrl.integrations.sb3_baselines
        raise ValueError(
            f"--resume {str(run_dir.path)!r} is a Stable-Baselines3 run "
            f"({config_dict.get('loop', {}).get('agent')}), and SB3 runs do not resume: "
            "train it again with --force"
        )
    config = TrainConfig.from_dict(config_dict)
    if config.to_dict() != config_dict:
        raise ValueError(f"{run_dir.file('config.json')} does not hold a resolved config")
    status = run_dir.status() or {}
    env, evaluator = _build_envs(config)
    try:
        # The checkpoint is read into a fresh state of the same config: no class is ever
        # looked up by name from the file (polyrl.training.checkpoint).
        state = _fresh_state(config, env)
        template = checkpoint_contents(*state)
        saved = checkpoint.load(run_dir.file(CHECKPOINT), config_dict, template)
    except BaseException:
        env.close()
        evaluator.close()
        raise
    if saved is None:
        run_dir.keep_metrics(0)
        run_dir.keep_exploration(0)
    else:
        state = restore_contents(saved, LOOP_STATES[config.loop.algorithm])
        if status.get("state") == "completed" and "stopped" not in status:
            env.close()
            evaluator.close()
            return RunResult(run_dir.path, state[0].env_step, state[0].last_eval, None)
        run_dir.keep_metrics(state[0].rows)
        run_dir.keep_exploration(state[1].exploration_parts)
    return _train(config, run_dir, state, env, evaluator, progress, callback)


def _build_envs(config: TrainConfig) -> tuple[Any, Evaluator]:
    loop = config.loop
    env = make_env(loop.env, loop.env_kwargs)
    evaluator = Evaluator(
        lambda: make_env(loop.env, loop.env_kwargs), loop.eval_episodes, loop.eval_max_steps
    )
    return env, evaluator


def _fresh_state(config: TrainConfig, env: Any) -> tuple[RunState, Any]:
    """A new run's state and its loop's: initial networks, empty buffers, strategies,
    all seeded from the run's named streams."""
    loop = config.loop
    if is_external(loop.agent):
        raise ValueError(
            f"{loop.agent} runs Stable-Baselines3's own loop, through polyrl.api.train "
            "(polyrl train --agent ...); it keeps no checkpoint to resume from"
        )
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
    session = TrainingSession(
        config, run_dir, run, loop_state, learner, runner, evaluator, progress, callback
    )
    policy = behaviour_policy(learner, Streams(loop.seed).jax_key("policy"))
    run_dir.write_status("running", env_step=run.env_step)
    run_dir.tensorboard.write_settings(config.to_dict())
    stop = session.stop_request
    try:
        with stop_on_signals(stop):
            LOOPS[loop.algorithm].run(session, loop_state, policy)
            if stop.requested and run.env_step < loop.steps:
                raise RunInterrupted(stop.signal_name or "SIGINT")
            session.flush()  # a block still queued where the callback stopped the run
            runner.abandon_episode()
            session.save_checkpoint()
            session.save_policy("final")
            final = {"eval_return": run.last_eval, "best_eval_return": run.best_eval}
            run_dir.tensorboard.write_hparams(
                config.to_dict(), {k: v for k, v in final.items() if v is not None}
            )
    except RunInterrupted as err:
        err.env_step, err.path = run.env_step, run_dir.path
        err.resumes_from = None if err.at_once else run.last_checkpoint
        run_dir.write_status(
            "interrupted", env_step=run.env_step, signal=err.signal_name, error=str(err)
        )
        raise
    except DivergedError as err:
        run_dir.write_failure(err, env_step=run.env_step, diverged_at=err.env_step)
        raise
    except BaseException as err:
        run_dir.write_failure(err, env_step=run.env_step)
        raise
    finally:
        session.close()
        env.close()
    stopped = {"stopped": session.stop_reason} if session.stop_reason else {}
    accounting = session.accounting()
    run_dir.write_status(
        "completed", env_step=run.env_step, last_eval=run.last_eval, **stopped, **accounting
    )
    return RunResult(run_dir.path, run.env_step, run.last_eval, session.sps)
