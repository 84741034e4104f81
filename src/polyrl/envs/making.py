"""Making a task, refusing ids, keyword arguments and spaces that polyrl cannot train on."""

from __future__ import annotations

import difflib
import functools
import importlib
import json
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from polyrl.envs.flat_observation import flatten_dict_observations
from polyrl.envs.kwargs import check_env_kwargs
from polyrl.envs.quiet import make


def check_env_id(env_id: str) -> None:
    """Refuse an id gymnasium does not know, suggesting the closest registered ones.

    ``module:Env-v0`` is gymnasium's own form for an env outside its registry: the module
    is imported (registering ``Env-v0``, as gymnasium.make does), then the id is looked up.
    """
    if env_id.count(":") > 1:
        raise ValueError(f"env {env_id!r} must be an id or module:id, with one ':'")
    module, _, name = env_id.rpartition(":")
    if module:
        try:
            importlib.import_module(module)
        except ImportError as err:
            raise ValueError(f"env {env_id!r}: cannot import module {module!r}: {err}") from None
        except Exception as err:  # the module's own code failed: say so in one line
            raise ValueError(
                f"env {env_id!r}: importing module {module!r} raised {type(err).__name__}: {err}"
            ) from None
    if name in gym.registry:
        return
    close = difflib.get_close_matches(name, list(gym.registry), n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    where = f" after importing {module!r}" if module else ""
    raise ValueError(
        f"unknown env {name!r}{where}{hint} (any id of gymnasium.registry with a Box action "
        "space, e.g. 'Hopper-v5', 'HalfCheetah-v5', 'Pendulum-v1', or module:id for an env "
        "that module registers)"
    )


def check_env(env_id: str, env_kwargs: Mapping[str, Any] | None = None) -> None:
    """Refuse an unknown id (``check_env_id``) or a keyword argument the env does not
    accept, naming what it accepts where its constructor tells (``envs.kwargs``)."""
    check_env_id(env_id)
    check_env_kwargs(env_id, env_kwargs or {})


def check_env_steps(env_id: str, env_kwargs: Mapping[str, Any] | None = None) -> None:
    """``check_env``, then, where keyword arguments are given, make the env with them,
    reset it and take one step: a value of an accepted name but the wrong kind (a string
    where the env multiplies by a number) fails only once the env uses it, which would
    otherwise be at a run's first step, after its files are written."""
    check_env(env_id, env_kwargs)
    if env_kwargs:
        _steps_with(env_id, json.dumps(dict(env_kwargs), sort_keys=True, default=repr))


@functools.lru_cache(maxsize=64)  # a sweep's points share a few envs and kwargs
def _steps_with(env_id: str, kwargs_json: str) -> None:
    kwargs = json.loads(kwargs_json)
    env = make_env(env_id, kwargs)
    try:
        env.reset(seed=0)
        low, high = env.action_space.low, env.action_space.high
        env.step(((low + high) / 2).astype(env.action_space.dtype))
    except Exception as err:  # the env's own code: any error it raises is the kwargs'
        raise ValueError(
            f"env {env_id!r} with env_kwargs {kwargs} fails on its first reset and step, "
            f"{type(err).__name__}: {err}"
        ) from None
    finally:
        env.close()


def make_env(env_id: str, env_kwargs: Mapping[str, Any] | None = None) -> gym.Env:
    """``gymnasium.make(env_id, **env_kwargs)``, refused unless both spaces are
    finite-bounded Boxes; a Dict of Box observations is laid flat
    (``polyrl.envs.flat_observation``).

    The loop feeds the learner flat float32 observations and acts in the action box, so
    discrete spaces and unbounded actions cannot be used.
    """
    kwargs = dict(env_kwargs or {})
    check_env(env_id, kwargs)
    try:
        env = make(env_id, **kwargs)
    except (gym.error.Error, TypeError) as err:  # refused where check_env could not tell
        raise ValueError(f"cannot make env {env_id!r} with env_kwargs {kwargs}: {err}") from None
    env = flatten_dict_observations(env)  # a goal-conditioned task's Dict, laid flat
    action_space, obs_space = env.action_space, env.observation_space
    if not isinstance(action_space, gym.spaces.Box):
        env.close()
        raise ValueError(
            f"env {env_id!r} has a {type(action_space).__name__} action space; polyrl "
            "trains on continuous control tasks, whose action space is a Box"
        )
    if not (np.all(np.isfinite(action_space.low)) and np.all(np.isfinite(action_space.high))):
        env.close()
        raise ValueError(f"env {env_id!r} has an unbounded action Box; its bounds must be finite")
    if not isinstance(obs_space, gym.spaces.Box):
        env.close()
        raise ValueError(
            f"env {env_id!r} has a {type(obs_space).__name__} observation space; the "
            "learners take flat Box observations"
        )
    return env
