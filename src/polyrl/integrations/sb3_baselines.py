"""Stable-Baselines3 learners as baselines that write polyrl's run directory.

``train_sb3`` trains SB3's DDPG, TD3 or SAC, or sb3-contrib's TRPO (the paper's other
reference learner), on one gymnasium task and writes its run directory through
``polyrl.training.run_dir.RunDirectory``, exactly as polyrl's own loop does: config.json (the
resolved settings), metrics.csv (a row every ``log_every`` steps, the columns of
``polyrl.training.run_dir.METRICS_COLUMNS``, blank where a value does not apply),
status.json and, at the end, model.zip (the trained model, ``SB3_MODEL``, which
``polyrl.load`` reads back), each written atomically. It is evaluated by polyrl's own
``Evaluator`` on the run's ``eval_env`` stream, as a JAX run is. ``train_sb3_config``
runs one from a polyrl ``TrainConfig``, so that an SB3 run and a JAX run of one config
share their settings (``polyrl.integrations.sb3_settings``).

Exploration (strategy parameters in the env's action units, as in polyrl's loops):
- ``sb3-ddpg`` / ``sb3-td3``: the strategy ``explorer`` as SB3 action noise through
  ``PolyRLActionNoise``; with no explorer, Gaussian noise σ = 0.1 (the 2021 baselines').
- ``sb3-sac``: ``explorer`` replaces SAC's uniform-random warm-up (the first
  ``random_steps`` steps), as SAC-PolyRL does; afterwards SAC samples its own policy.
  With no explorer, uniform actions. ``explorer="gsde"`` is SB3's own gSDE instead
  (``use_sde=True``, its ``sde_sample_freq``), from the first step on
  (``use_sde_at_warmup``).
- ``sb3-trpo``: on-policy, it explores through its Gaussian policy; no explorer.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import stable_baselines3
import torch
from stable_baselines3.common.env_util import make_vec_env
from tqdm import tqdm

from polyrl.checks import require_choice, require_int_at_least, unknown_name_message
from polyrl.envs import route_mujoco_warnings
from polyrl.envs.kwargs import check_env_kwargs_values
from polyrl.explore import Explorer, explorer_names, make_explorer
from polyrl.explore.base import make_params
from polyrl.explore.gsde import GSDE_AGENT, gsde_refusal
from polyrl.integrations.sb3 import action_noise_for
from polyrl.integrations.sb3_models import AGENTS, TRAINED, SACWithWarmup, save_model
from polyrl.integrations.sb3_run_recorder import RunRecorder
from polyrl.integrations.sb3_settings import sb3_arguments
from polyrl.training.config import TrainConfig
from polyrl.training.environment import check_env, make_env
from polyrl.training.evaluation import Evaluator
from polyrl.training.external_learners import DEFAULT_EXPLORERS, not_applied
from polyrl.training.run_dir import RunDirectory
from polyrl.training.seeding import Streams

__all__ = ["AGENTS", "SACWithWarmup", "train_sb3", "train_sb3_config"]


def _check_hyperparams(agent: str, hyperparams: dict[str, Any]) -> None:
    allowed = set(inspect.signature(AGENTS[agent].__init__).parameters) - {
        "self",
        "policy",
        "env",
        "seed",
        "device",
        "action_noise",
        "verbose",
        "_init_setup_model",
    }
    for key in hyperparams:
        if key not in allowed:
            raise ValueError(unknown_name_message(f"{agent} hyperparameter", key, allowed))


def train_sb3_config(
    config: TrainConfig, out: Path, *, force: bool = False, progress: bool = True
) -> None:
    """Train the SB3 run ``config`` describes (its agent an ``sb3-*`` one) into ``out``.

    Its settings map onto SB3's as ``polyrl.integrations.sb3_settings`` lists; config.json
    holds ``config`` itself (the learner settings a JAX run of the twin records), the SB3
    keyword arguments they became, and what SB3 left unused (``not_applied``).
    """
    loop = config.loop
    arguments = sb3_arguments(config)
    record = config.to_dict()
    record["not_applied"] = not_applied(record)
    train_sb3(
        loop.agent,
        loop.env,
        env_kwargs=dict(loop.env_kwargs),
        steps=loop.steps,
        seed=loop.seed,
        out=out,
        eval_every=loop.eval_every,
        eval_episodes=loop.eval_episodes,
        eval_max_steps=loop.eval_max_steps,
        log_every=loop.log_every,
        # TRPO, on-policy, has no warm-up (its config's random_steps is 0).
        random_steps=None if loop.agent == "sb3-trpo" else loop.random_steps,
        hyperparams=arguments.hyperparams,
        explorer=arguments.explorer,
        explorer_params=arguments.explorer_params,
        config_record=record,
        force=force,
        progress=progress,
    )


def train_sb3(
    agent: str,
    env_id: str,
    *,
    steps: int,
    seed: int,
    out: Path,
    eval_every: int,
    eval_episodes: int,
    eval_max_steps: int = 1000,
    log_every: int | None = None,
    random_steps: int | None = None,
    hyperparams: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    explorer: str | None = None,
    explorer_params: dict[str, Any] | None = None,
    config_record: dict[str, Any] | None = None,
    force: bool = False,
    progress: bool = True,
) -> None:
    """Train the SB3 learner ``agent`` on ``env_id`` and write a run directory in ``out``.

    Args:
        agent: ``sb3-ddpg``, ``sb3-td3``, ``sb3-sac`` or ``sb3-trpo``.
        env_id: a gymnasium id with a Box action space, or ``module:id``.
        steps: env steps to train for, >= 1.
        seed: the run's seed, split into polyrl's named streams
            (``polyrl.training.seeding``): ``networks`` seeds SB3, which draws its networks,
            its sampling and its training env's resets from that one seed; ``explorer``
            the exploration strategy; ``eval_env`` the evaluation episodes' resets;
            ``random_actions`` the uniform actions of the first ``random_steps``.
        out: the run directory; refused where it holds a run already, unless ``force``.
        eval_every: env steps between evaluations of the deterministic policy, >= 1; the
            last step is evaluated too.
        eval_episodes: episodes per evaluation, >= 1.
        eval_max_steps: steps per evaluation episode at most, >= 1.
        log_every: env steps between metrics rows, >= 1 (default ``eval_every``).
        random_steps: the first env steps act uniformly at random (SAC with an
            ``explorer``: by it), the policy afterwards; None: SB3's own rule (random
            during ``learning_starts``). Off-policy learners only.
        hyperparams: keyword arguments of the SB3 class (``learning_rate``,
            ``batch_size``, ``policy_kwargs``, ...); unknown names are refused.
        env_kwargs: keyword arguments of the task, for the training and evaluation envs
            alike (``make_vec_env``'s ``env_kwargs``); JSON values, checked against the
            env's constructor where it tells.
        explorer: a polyrl strategy name, used as described in the module docstring.
        explorer_params: the strategy's parameters.
        config_record: what config.json records as the run's config (by default its
            arguments, in the sections of polyrl's runs).
        force: remove the run files already in ``out`` first.
        progress: show a tqdm progress bar.

    Raises:
        ValueError: on any bad input, before anything is written.
    """
    require_choice("agent", agent, AGENTS)
    steps = require_int_at_least("steps", steps, 1)
    seed = require_int_at_least("seed", seed, 0)
    eval_every = require_int_at_least("eval_every", eval_every, 1)
    eval_episodes = require_int_at_least("eval_episodes", eval_episodes, 1)
    eval_max_steps = require_int_at_least("eval_max_steps", eval_max_steps, 1)
    log_every = require_int_at_least("log_every", log_every or eval_every, 1)
    if random_steps is not None:
        random_steps = require_int_at_least("random_steps", random_steps, 0)
        if agent == "sb3-trpo":
            raise ValueError("sb3-trpo is on-policy and takes no random_steps; leave it unset")
    # SB3 adds entries to policy_kwargs in place; the caller's dict stays as it was.
    hyperparams = copy.deepcopy(dict(hyperparams or {}))
    explorer_params = dict(explorer_params or {})
    _check_hyperparams(agent, hyperparams)
    if explorer is not None:
        require_choice("explorer", explorer, explorer_names())
        if agent == "sb3-trpo":
            raise ValueError(
                "sb3-trpo explores through its own Gaussian policy and takes no explorer; "
                "leave explorer unset"
            )
        if explorer == "gsde" and agent != GSDE_AGENT:
            raise ValueError(gsde_refusal(agent))
    elif explorer_params:
        raise ValueError("explorer_params given without an explorer")
    env_kwargs = check_env_kwargs_values(env_kwargs or {})
    check_env(env_id, env_kwargs)

    run_dir = RunDirectory(out)
    if run_dir.holds_run_files() and not force:
        raise ValueError(
            f"out {str(run_dir.path)!r} holds a run already; choose another directory or "
            "pass force=True to overwrite it"
        )
    streams = Streams(seed)
    sb3_seed = int(streams.sequence("networks").generate_state(1)[0] >> 1)
    route_mujoco_warnings()  # make_vec_env calls gymnasium.make itself
    env = make_vec_env(env_id, n_envs=1, seed=sb3_seed, env_kwargs=env_kwargs)
    if not isinstance(env.action_space, gymnasium.spaces.Box):
        raise ValueError(f"env {env_id!r} must have a Box action space, got {env.action_space}")
    low, high = env.action_space.low, env.action_space.high
    dim = int(np.prod(env.action_space.shape))
    explorer_rng = streams.generator("explorer")

    kwargs: dict[str, Any] = copy.deepcopy(hyperparams)
    warmup: Explorer | None = None
    if explorer == "gsde":
        random_steps = None  # SB3's rule, under which gSDE acts from the first step
    if agent != "sb3-trpo":
        kwargs.update(random_steps=random_steps, random_rng=streams.generator("random_actions"))
    if agent in ("sb3-ddpg", "sb3-td3"):
        name = explorer or DEFAULT_EXPLORERS[agent]
        params = explorer_params if explorer else {"sigma": 0.1}
        kwargs["action_noise"] = action_noise_for(
            env, seed=explorer_rng, explorer=name, half_width=(high - low) / 2.0, **params
        )
    elif explorer == "gsde":
        # gSDE's parameters are SAC's own; resolved here so that config.json records them.
        explorer_params = dataclasses.asdict(make_params("gsde", **explorer_params))
        kwargs.update(use_sde=True, use_sde_at_warmup=True, **explorer_params)
    elif agent == "sb3-sac" and explorer is not None:
        warmup = make_explorer(
            explorer, low=low, high=high, dim=dim, seed=explorer_rng, **explorer_params
        )
        kwargs["warmup"] = warmup
    model = TRAINED[agent]("MlpPolicy", env, seed=sb3_seed, device="cpu", verbose=0, **kwargs)
    # The steps before the policy acts: SB3's learning_starts unless random_steps is given.
    warm_steps = getattr(model, "learning_starts", 0) if random_steps is None else random_steps
    warm_steps = 0 if explorer == "gsde" else warm_steps
    if "action_noise" in kwargs:
        exploration = f"{kwargs['action_noise']!r} with {params}"
        if warm_steps:
            exploration += f", after {warm_steps} steps of uniform random actions"
    elif explorer == "gsde":
        exploration = f"gSDE, SAC's state-dependent exploration, {explorer_params}, from step 1"
    elif agent == "sb3-sac":
        first = f"for the first {warm_steps} steps, then SAC's own policy samples"
        warm = f"{explorer} {explorer_params}" if explorer else "uniform random actions"
        exploration = f"warm-up: {warm} {first}"
    else:
        exploration = "TRPO's Gaussian policy"

    # The sections of polyrl's own runs, so that reports read both alike.
    config = config_record or {
        "loop": {
            "env": env_id,
            **({"env_kwargs": env_kwargs} if env_kwargs else {}),  # as polyrl's runs write it
            "agent": agent,
            "explorer": explorer or DEFAULT_EXPLORERS[agent],
            "seed": seed,
            "steps": steps,
            "eval_every": eval_every,
            "eval_episodes": eval_episodes,
            "eval_max_steps": eval_max_steps,
            "log_every": log_every,
            "random_steps": warm_steps,
        },
        "agent": hyperparams,
        "explorer": explorer_params,
    }
    config = {
        **config,
        "stable_baselines3_kwargs": _as_json(hyperparams),
        "exploration": exploration,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
    }
    evaluator = Evaluator(lambda: make_env(env_id, env_kwargs), eval_episodes, eval_max_steps)
    if force:
        run_dir.clear()
    run_dir.write_config(config)
    run_dir.write_status("running", env_step=0)
    bar = tqdm(total=steps, desc=f"{agent} on {env_id}", unit="step", disable=not progress)
    recorder = RunRecorder(
        run_dir,
        evaluator,
        streams.generator("eval_env"),
        steps=steps,
        eval_every=eval_every,
        log_every=log_every,
        random_steps=warm_steps,
        warmup=warmup,
        bar=bar,
    )
    try:
        model.learn(total_timesteps=steps, callback=recorder, log_interval=None)
        save_model(model, run_dir)
    except BaseException as err:
        run_dir.write_failure(err, env_step=model.num_timesteps)
        raise
    finally:
        bar.close()
        run_dir.close()
        env.close()
        evaluator.close()
    run_dir.write_status(
        "completed",
        env_step=model.num_timesteps,
        last_eval=recorder.last_eval,
        **recorder.accounting(),
    )


def _as_json(value: Any) -> Any:
    """SB3 keyword arguments as JSON data (tuples as lists)."""
    if isinstance(value, dict):
        return {k: _as_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_as_json(v) for v in value]
    return value
