"""Making a task, refusing ids, keyword arguments and spaces that polyrl cannot train on."""

from __future__ import annotations

import difflib
import functools
import json
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from polyrl.checks import import_module_named
from polyrl.envs.flat_observation import flatten_dict_observations
from polyrl.envs.kwargs import check_env_kwargs
from polyrl.envs.quiet import make
from polyrl.envs.wrappers import Wrapper, apply_wrappers, check_wrappers


def check_env_id(env_id: str) -> None:
    """Refuse an id gymnasium does not know, suggesting the closest registered ones.

    ``module:Env-v0`` is gymnasium's own form for an env outside its registry: the module
    is imported (registering ``Env-v0``, as gymnasium.make does), then the id is looked up.
    """
    if env_id.count(":") > 1:
        raise ValueError(f"env {env_id!r} must be an id or module:id, with one ':'")
    module, _, name = env_id.rpartition(":")
    if module:
        import_module_named(f"env {env_id!r}", module)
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


def check_env(
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    wrappers: Sequence[Wrapper] = (),
) -> None:
    """Refuse an unknown id (``check_env_id``), a keyword argument the env does not
    accept, naming what it accepts where its constructor tells (``envs.kwargs``), or a
    wrapper that cannot be imported or is given a keyword it does not take
    (``envs.wrappers``)."""
    check_env_id(env_id)
    check_env_kwargs(env_id, env_kwargs or {})
    check_wrappers(wrappers)


def check_env_steps(
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    wrappers: Sequence[Wrapper] = (),
) -> None:
    """``check_env``, then, where keyword arguments or wrappers are given, make the env
    with them, reset it and take one step: a value of an accepted name but the wrong kind
    (a string where the env multiplies by a number) fails only once the env uses it, which
    would otherwise be at a run's first step, after its files are written."""
    check_env(env_id, env_kwargs, wrappers)
    if env_kwargs or wrappers:
        given = {"kwargs": dict(env_kwargs or {}), "wrappers": list(wrappers)}
        _steps_with(env_id, json.dumps(given, sort_keys=True, default=repr))


@functools.lru_cache(maxsize=64)  # a sweep's points share a few envs and kwargs
def _steps_with(env_id: str, given_json: str) -> None:
    given = json.loads(given_json)
    kwargs, wrappers = given["kwargs"], given["wrappers"]
    env = make_env(env_id, kwargs, wrappers)
    try:
        env.reset(seed=0)
        low, high = env.action_space.low, env.action_space.high
        env.step(((low + high) / 2).astype(env.action_space.dtype))
    except Exception as err:  # the env's own code: any error it raises is the kwargs'
        with_wrappers = f" and wrappers {[w['name'] for w in wrappers]}" if wrappers else ""
        raise ValueError(
            f"env {env_id!r} with env_kwargs {kwargs}{with_wrappers} fails on its first "
            "reset and step, "
            f"{type(err).__name__}: {err}"
        ) from None
    finally:
        env.close()


def wrap_made(env: gym.Env, wrappers: Sequence[Wrapper] = ()) -> gym.Env:
    """A made env as polyrl's runs see it: ``wrappers`` in order, then a Dict of Box
    observations laid flat (a goal-conditioned task's). SB3's ``make_vec_env`` takes it
    as its ``wrapper_class``, so an SB3 run sees the env as a polyrl run does."""
    return flatten_dict_observations(apply_wrappers(env, wrappers))


def make_env(
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    wrappers: Sequence[Wrapper] = (),
) -> gym.Env:
    """``gymnasium.make(env_id, **env_kwargs)`` wrapped by ``wrappers`` in order
    (``polyrl.envs.wrappers``), refused unless both spaces are finite-bounded Boxes; a
    Dict of Box observations is laid flat after the wrappers
    (``polyrl.envs.flat_observation``), so a wrapper sees the env's own observations.

    The loop feeds the learner flat float32 observations and acts in the action box, so
    discrete spaces and unbounded actions cannot be used.
    """
    kwargs = dict(env_kwargs or {})
    check_env(env_id, kwargs, wrappers)
    try:
        env = make(env_id, **kwargs)
    except (gym.error.Error, TypeError) as err:  # refused where check_env could not tell
        raise ValueError(f"cannot make env {env_id!r} with env_kwargs {kwargs}: {err}") from None
    try:
        env = wrap_made(env, wrappers)
    except TypeError as err:  # a value of the wrong kind, where the signature could not tell
        raise ValueError(f"env {env_id!r}: a wrapper refused its kwargs: {err}") from None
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
