"""Stable-Baselines3 learners as baselines that write polyrl's run directory.

``train_sb3`` trains SB3's DDPG, TD3 or SAC, or sb3-contrib's TRPO (the paper's other
reference learner), from a resolved ``TrainConfig`` (an SB3 run and a JAX run of one
config share their settings: ``polyrl.integrations.sb3_settings``), and writes its run
directory through ``polyrl.training.run_dir.RunDirectory`` and the lifecycle every run
has (``polyrl.training.lifecycle``): config.json (the resolved settings), metrics.csv (a
row every ``log_every`` steps, the columns of ``polyrl.training.run_dir.METRICS_COLUMNS``,
blank where a value does not apply), status.json and, at the end, model.zip (the trained
model, ``SB3_MODEL``, which ``polyrl.load`` reads back), each written atomically. It is
evaluated by polyrl's own ``Evaluator`` on the run's ``eval_env`` stream, as a JAX run
is. ``polyrl.launch.start_run`` starts it, holding the run directory's lock.

Exploration (strategy parameters in the env's action units, as in polyrl's loops):
- ``sb3-ddpg`` / ``sb3-td3``: the strategy ``explorer`` as SB3 action noise through
  ``PolyRLActionNoise`` (by default Gaussian, its σ from the preset).
- ``sb3-sac``: ``explorer`` replaces SAC's uniform-random warm-up (the first
  ``random_steps`` steps), as SAC-PolyRL does; afterwards SAC samples its own policy.
  With no explorer, uniform actions. ``explorer="gsde"`` is SB3's own gSDE instead
  (``use_sde=True``, its ``sde_sample_freq``), from the first step on
  (``use_sde_at_warmup``).
- ``sb3-trpo``: on-policy, it explores through its Gaussian policy; with
  ``explorer="vime"``, VIME's bonus is added to each rollout's rewards before its
  advantages are computed (``polyrl.integrations.sb3_vime``), seeded from the run's
  ``explorer`` stream.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
import stable_baselines3
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.env_util import make_vec_env
from tqdm import tqdm

from polyrl.envs import route_mujoco_warnings
from polyrl.envs.flat_observation import observation_layout
from polyrl.envs.making import make_env
from polyrl.explore import Explorer, build_explorer
from polyrl.integrations.sb3 import action_noise_for
from polyrl.integrations.sb3_learners import not_applied
from polyrl.integrations.sb3_models import TRAINED, save_model
from polyrl.integrations.sb3_run_recorder import RunRecorder
from polyrl.integrations.sb3_settings import SB3Arguments, sb3_arguments
from polyrl.settings import TrainConfig
from polyrl.training.evaluation import evaluator_for
from polyrl.training.lifecycle import RunLifecycle, RunResult
from polyrl.training.run_dir import RunDirectory
from polyrl.training.seeding import Streams

__all__ = ["train_sb3"]


@dataclass(frozen=True)
class _Model:
    """An SB3 model ready to learn, and how it explores."""

    model: BaseAlgorithm
    warmup: Explorer | None  # SAC's warm-up strategy, told where episodes end
    warm_steps: int  # env steps before the policy acts (phase ``random``)
    exploration: str  # what config.json says of it
    bonus: Any = None  # TRPO's VIME bonus (sb3_vime.VimeBonus), a callback; None without


def train_sb3(
    config: TrainConfig, run_dir: RunDirectory, *, force: bool = False, progress: bool = True
) -> RunResult:
    """Train the SB3 run ``config`` describes (its agent an ``sb3-*`` one) into
    ``run_dir``, whose lock the caller holds; ``force`` removes the run files there first.

    Seeds: the run's ``networks`` stream seeds SB3, which draws its networks, its sampling
    and its training env's resets from that one seed; ``explorer`` seeds the strategy,
    ``eval_env`` the evaluation episodes' resets, ``random_actions`` the uniform actions of
    the first ``random_steps``. config.json holds ``config`` itself (the learner settings
    a JAX run of the twin records), the SB3 keyword arguments they became, and what SB3
    left unused (``not_applied``). SB3 runs keep no checkpoint: a signal stops one at
    once, interrupted, and it is trained again from the start.
    """
    loop = config.loop
    torch.set_num_threads(torch_threads())
    arguments = sb3_arguments(config)
    streams = Streams(loop.seed)
    sb3_seed = int(streams.sequence("networks").generate_state(1)[0] >> 1)
    route_mujoco_warnings()
    # The env as a polyrl run makes it (its wrappers, then a Dict task's observations laid
    # flat), inside SB3's Monitor, which must see where the wrappers end episodes.
    env = make_vec_env(
        lambda **kwargs: make_env(loop.env, kwargs, loop.wrappers), n_envs=1, seed=sb3_seed,
        env_kwargs=dict(loop.env_kwargs),
    )  # fmt: skip
    if not isinstance(env.action_space, gymnasium.spaces.Box):
        env.close()
        raise ValueError(f"env {loop.env!r} must have a Box action space, got {env.action_space}")
    built = _build_model(config, arguments, env, streams, sb3_seed)
    evaluator = evaluator_for(loop)
    if force:
        run_dir.clear()
    run_dir.write_config(
        _record(config, arguments, built.exploration), observation_layout(env.envs[0])
    )
    lifecycle = RunLifecycle(run_dir)
    bar = tqdm(total=loop.steps, desc=f"{loop.agent} on {loop.env}", unit="step",
               disable=not progress)  # fmt: skip
    recorder = RunRecorder(
        run_dir, evaluator, streams.generator("eval_env"), loop, built.warm_steps,
        built.warmup, bar, lifecycle.stop, bonus=built.bonus,
    )  # fmt: skip
    # The bonus first: a rollout's rewards have their bonus before anything else reads them.
    callback = recorder if built.bonus is None else CallbackList([built.bonus, recorder])
    model = built.model
    try:
        with lifecycle.running(lambda: model.num_timesteps, resumes_from=None):
            model.learn(total_timesteps=loop.steps, callback=callback, log_interval=None)
            lifecycle.interrupted_unless_done(model.num_timesteps, loop.steps)
            save_model(model, run_dir)
    finally:
        bar.close()
        run_dir.close()
        env.close()
        evaluator.close()
    accounting = recorder.accounting()
    lifecycle.completed(env_step=model.num_timesteps, last_eval=recorder.last_eval, **accounting)
    return RunResult(run_dir.path, model.num_timesteps, recorder.last_eval, None)


def torch_threads() -> int:
    """The torch threads an SB3 run trains on: ``OMP_NUM_THREADS`` where it is a positive
    integer (a sweep's workers run with it set to their ``--threads``), else one. torch's
    default, a thread per core, was 3-5x slower at the suites' networks on a loaded
    2-core machine (SAC with gSDE: 1.6 env steps/s, against 5.8-8 on one thread)."""
    value = os.environ.get("OMP_NUM_THREADS", "")
    return int(value) if value.isdigit() and int(value) >= 1 else 1


def _build_model(
    config: TrainConfig, arguments: SB3Arguments, env: Any, streams: Streams, sb3_seed: int
) -> _Model:
    """The SB3 model of ``config`` on ``env``, exploring as the module docstring says."""
    agent, explorer = config.loop.agent, arguments.explorer
    params = arguments.explorer_params
    # SB3 adds entries to policy_kwargs in place: the arguments stay as they were.
    kwargs: dict[str, Any] = copy.deepcopy(arguments.hyperparams)
    # TRPO, on-policy, has no warm-up; gSDE acts from the first step (SB3's rule).
    random_steps = None if agent == "sb3-trpo" or explorer == "gsde" else config.loop.random_steps
    if agent != "sb3-trpo":
        kwargs.update(random_steps=random_steps, random_rng=streams.generator("random_actions"))
    low, high = env.action_space.low, env.action_space.high
    warmup: Explorer | None = None
    if agent in ("sb3-ddpg", "sb3-td3"):
        kwargs["action_noise"] = action_noise_for(
            env, seed=streams.generator("explorer"), explorer=explorer,
            half_width=(high - low) / 2.0, **params,
        )  # fmt: skip
    elif explorer == "gsde":
        kwargs.update(use_sde=True, use_sde_at_warmup=True, **params)
    elif agent == "sb3-sac" and explorer is not None:
        warmup = build_explorer(
            explorer, config.explorer, low=low, high=high, dim=low.shape[0],
            seed=streams.generator("explorer"),
        )  # fmt: skip
        kwargs["warmup"] = warmup
    model = TRAINED[agent]("MlpPolicy", env, seed=sb3_seed, device="cpu", verbose=0, **kwargs)
    bonus = None
    if agent == "sb3-trpo" and explorer == "vime":
        from polyrl.integrations.sb3_vime import VimeBonus  # JAX: imported where it runs

        obs_dim = int(np.prod(env.observation_space.shape))
        bonus = VimeBonus(config.explorer, obs_dim, low.shape[0], streams.jax_key("explorer"))
    # The steps before the policy acts: SB3's learning_starts unless random_steps is given.
    warm_steps = getattr(model, "learning_starts", 0) if random_steps is None else random_steps
    warm_steps = 0 if explorer == "gsde" else warm_steps
    return _Model(
        model,
        warmup,
        warm_steps,
        _exploration(agent, explorer, params, kwargs, warm_steps),
        bonus,
    )


def _exploration(
    agent: str, explorer: str | None, params: dict[str, Any], kwargs: dict[str, Any], warm: int
) -> str:
    """How the run explores, in words, for its config.json."""
    if "action_noise" in kwargs:
        after = f", after {warm} steps of uniform random actions" if warm else ""
        return f"{kwargs['action_noise']!r} with {params}{after}"
    if explorer == "gsde":
        return f"gSDE, SAC's state-dependent exploration, {params}, from step 1"
    if agent == "sb3-sac":
        first = f"for the first {warm} steps, then SAC's own policy samples"
        warmup = f"{explorer} {params}" if explorer else "uniform random actions"
        return f"warm-up: {warmup} {first}"
    if explorer == "vime":
        return (
            f"TRPO's Gaussian policy, with VIME's bonus eta * (normalized information gain) "
            f"added to its rollouts' rewards, {params}"
        )
    return "TRPO's Gaussian policy"


def _record(config: TrainConfig, arguments: SB3Arguments, exploration: str) -> dict[str, Any]:
    """config.json of the run: its resolved config (the sections of polyrl's own runs, so
    that reports read both alike), what SB3 leaves unused and what it was given."""
    record = config.to_dict()
    record["not_applied"] = not_applied(record)
    return {
        **record,
        "stable_baselines3_kwargs": _as_json(arguments.hyperparams),
        "exploration": exploration,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
    }


def _as_json(value: Any) -> Any:
    """SB3 keyword arguments as JSON data (tuples as lists)."""
    if isinstance(value, dict):
        return {k: _as_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_as_json(v) for v in value]
    return value
