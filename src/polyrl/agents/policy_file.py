"""Policy files: a trained actor on its own, portable, with what it needs to act.

A policy file is a pair of files side by side, written by ``save_policy``:

    {name}.msgpack   the actor's parameters, ``flax.serialization.to_bytes`` (no pickle)
    {name}.json      what the network is and what it was trained on: the learner, hidden
                     sizes, obs_dim, action_dim, the action box, the env id and keyword
                     arguments, the polyrl and format versions, the parameters' SHA-256

``load_policy`` rebuilds the actor from the JSON alone, with no checkpoint, no critic and
no optimiser state, and restores the parameters into it. Its deterministic actions are
those of the learner's own ``act(state, obs)`` for the state that was saved, bit for bit:
the same network applied to the same parameters under ``jax.jit``.

A training run writes two (``RUN_POLICIES``): ``policy-final`` at the end of the run and
``policy-best`` whenever an evaluation beats the best one so far.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
from flax import serialization

from polyrl import atomic
from polyrl.agents.base import AgentSpec
from polyrl.agents.networks import DeterministicActor, GaussianActor, scale_to_box
from polyrl.agents.policy_metadata import (
    FORMAT,
    FORMAT_VERSION,
    check_params_size,
    read_metadata,
)
from polyrl.agents.registry import get_learner, learner_names
from polyrl.envs.flat_observation import flatten_observation
from polyrl.envs.wrappers import check_wrapper_values
from polyrl.version import __version__

# Which policy of a run -> the name its files have in the run directory.
RUN_POLICIES: dict[str, str] = {"final": "policy-final", "best": "policy-best"}

# A name is a file stem in the directory given, never a path into another one.
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
_SUFFIXES = (".json", ".msgpack")


def _deterministic_action(spec: AgentSpec, hidden_sizes: tuple[int, ...]) -> tuple[nn.Module, Any]:
    """DDPG and TD3: the actor's output is the action (``agents.deterministic.act``)."""
    actor = DeterministicActor(hidden_sizes, spec.action_low, spec.action_high)
    return actor, actor.apply


def _squashed_mean_action(spec: AgentSpec, hidden_sizes: tuple[int, ...]) -> tuple[nn.Module, Any]:
    """SAC: the deterministic action is tanh of the Gaussian's mean, scaled to the box
    (``agents.sac.act``)."""
    actor = GaussianActor(hidden_sizes, spec.action_dim)

    def action(params: Any, obs: jax.Array) -> jax.Array:
        mean, _ = actor.apply(params, obs)
        return scale_to_box(jnp.tanh(mean), spec.action_low, spec.action_high)

    return actor, action


# Learner name -> (its actor network, the function params, obs (B, obs_dim) -> actions).
_ACTORS: dict[str, Callable[[AgentSpec, tuple[int, ...]], tuple[nn.Module, Any]]] = {
    "ddpg": _deterministic_action,
    "td3": _deterministic_action,
    "sac": _squashed_mean_action,
}


class Policy:
    """A trained actor rebuilt from a policy file; acts deterministically.

    Attributes:
        learner: the learner that trained it (``ddpg``, ``td3`` or ``sac``).
        obs_dim: length of the flat float32 observation it takes.
        action_dim: length of the action it returns.
        action_low, action_high: the action box, float32 arrays (action_dim,), env units.
        hidden_sizes: widths of the actor's hidden layers.
        env_id, env_kwargs: the task it was trained on, ``gymnasium.make(env_id,
            **env_kwargs)``.
        wrappers: the gymnasium wrappers it was trained with, applied in order to that
            env (``polyrl.envs.wrappers``); ``polyrl evaluate`` applies them.
        extra: what the saver added (for example the env step and evaluation return).
        path: the policy's JSON file.
    """

    def __init__(
        self,
        *,
        learner: str,
        spec: AgentSpec,
        hidden_sizes: tuple[int, ...],
        params: Any,
        env_id: str,
        env_kwargs: dict[str, Any],
        extra: dict[str, Any],
        path: Path,
        observation_layout: tuple[tuple[str, int], ...] | None = None,
        wrappers: Sequence[dict[str, Any]] = (),
    ) -> None:
        self.learner = learner
        self.obs_dim = spec.obs_dim
        self.action_dim = spec.action_dim
        self.action_low = np.asarray(spec.action_low, np.float32)
        self.action_high = np.asarray(spec.action_high, np.float32)
        self.hidden_sizes = hidden_sizes
        self.env_id = env_id
        self.env_kwargs = env_kwargs
        self.wrappers = [dict(w) for w in wrappers]
        self.extra = extra
        self.path = path
        self.observation_layout = observation_layout
        _, action = _ACTORS[learner](spec, hidden_sizes)
        self._params = jax.device_put(params)
        self._action = jax.jit(action)

    def act(self, obs: Any) -> np.ndarray:
        """Deterministic actions, float32, inside the action box.

        Args:
            obs: one observation (obs_dim,) or a batch (B, obs_dim); cast to float32. For a
                task that observes a Dict, one Dict observation as the env gives it, laid
                flat as in training (``observation_layout``).

        Returns:
            (action_dim,) for one observation, (B, action_dim) for a batch: bit for bit
            what the learner's ``act`` gives for the same batch (one observation is a
            batch of one; XLA's kernels, and so the last bits, depend on the batch size).

        Raises:
            ValueError: where ``obs`` has another shape.
        """
        if isinstance(obs, Mapping):
            if self.observation_layout is None:
                raise ValueError(
                    f"this policy (trained on {self.env_id}) takes flat observations of "
                    f"{self.obs_dim} values, not a dict"
                )
            obs = flatten_observation(obs, self.observation_layout)
        x = np.asarray(obs, dtype=np.float32)
        if x.ndim not in (1, 2) or x.shape[-1] != self.obs_dim:
            raise ValueError(
                f"obs must have shape ({self.obs_dim},) or (B, {self.obs_dim}) for this "
                f"policy (trained on {self.env_id}), got shape {x.shape}"
            )
        actions = np.asarray(self._action(self._params, x if x.ndim == 2 else x[None]))
        return actions if x.ndim == 2 else actions[0]

    def predict(
        self,
        obs: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """Stable-Baselines3's ``predict``: ``(act(obs), None)``; ``state`` and
        ``episode_start`` are ignored, as the actor has no recurrent state.

        Raises:
            ValueError: for ``deterministic=False``: a policy file holds the deterministic
                actor only, not the exploration the learner trained with.
        """
        del state, episode_start
        if not deterministic:
            raise ValueError(
                "a polyrl policy file acts deterministically only; call predict with "
                "deterministic=True"
            )
        return self.act(obs), None

    def __repr__(self) -> str:
        return (
            f"Policy({self.learner}, {self.env_id}, obs_dim={self.obs_dim}, "
            f"action_dim={self.action_dim}, path={str(self.path)!r})"
        )


def _learner_name(learner_state: Any) -> str:
    """Which learner a state belongs to, from the class of the config it carries."""
    config = getattr(learner_state, "config", None)
    for name in learner_names():
        if type(config) is get_learner(name).config_class:
            if name not in _ACTORS:
                raise ValueError(f"learner {name!r} has no policy-file format yet")
            return name
    raise ValueError(
        "learner_state must be the state of a polyrl learner "
        f"({', '.join(learner_names())}), got {type(learner_state).__name__}"
    )


def _require_json(name: str, value: Any) -> None:
    """Refuse what the policy's JSON cannot hold (NaN included), before anything is written."""
    try:
        json.dumps(value, allow_nan=False)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be JSON-serialisable, got {value!r}: {err}") from None


def save_policy(
    directory: str | os.PathLike,
    name: str,
    learner_state: Any,
    *,
    env_id: str,
    env_kwargs: dict[str, Any],
    extra: dict[str, Any] | None = None,
    observation_layout: Sequence[tuple[str, int]] | None = None,
    wrappers: Sequence[dict[str, Any]] = (),
) -> Path:
    """Write the actor of ``learner_state`` as the policy file ``directory/name``.

    Writes ``{name}.msgpack`` and then ``{name}.json``, each atomically; the JSON holds
    the parameters' SHA-256, so a pair from two different saves is refused on loading.

    Args:
        directory: where the files go (created if missing).
        name: the file stem, e.g. ``policy-final`` (letters, digits, ``_ . -``).
        learner_state: a DDPG, TD3 or SAC state from ``polyrl.agents``.
        env_id: the gymnasium id the policy acts in.
        env_kwargs: keyword arguments of ``gymnasium.make`` for that env (JSON-able).
        extra: more JSON-able facts to keep, e.g. ``{"env_step": ..., "eval_return": ...}``.
        observation_layout: how the task's Dict observations were laid flat, (key, size)
            in order (``polyrl.envs.flat_observation``), so that the policy takes them.
        wrappers: the gymnasium wrappers of the env, in order (``polyrl.envs.wrappers``).

    Returns:
        The path of ``{name}.json``, which ``load_policy`` takes.

    Raises:
        ValueError: on bad input, before anything is written.
    """
    if not isinstance(name, str) or not _NAME.fullmatch(name) or name.endswith(_SUFFIXES):
        raise ValueError(
            f"name must be a file stem of letters, digits and _ . - (no suffix), got {name!r}"
        )
    if not isinstance(env_id, str) or not env_id:
        raise ValueError(f"env_id must be a non-empty gymnasium id, got {env_id!r}")
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"env_kwargs must be a dict, got {env_kwargs!r}")
    _require_json("env_kwargs", env_kwargs)
    wrappers = check_wrapper_values(wrappers)
    _require_json("extra", extra or {})
    learner = _learner_name(learner_state)
    spec: AgentSpec = learner_state.spec
    data = serialization.to_bytes(learner_state.actor_params)
    metadata = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "polyrl_version": __version__,
        "learner": learner,
        "hidden_sizes": list(learner_state.config.hidden_sizes),
        "obs_dim": spec.obs_dim,
        "action_dim": spec.action_dim,
        "action_low": list(spec.action_low),
        "action_high": list(spec.action_high),
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "extra": extra or {},
        "params_sha256": hashlib.sha256(data).hexdigest(),
    }
    if wrappers:  # a policy without keeps the file of before wrappers
        metadata["wrappers"] = wrappers
    if observation_layout is not None:
        metadata["observation_layout"] = [[str(k), int(n)] for k, n in observation_layout]
    directory = Path(directory)
    atomic.write_bytes(directory / f"{name}.msgpack", data)
    json_path = directory / f"{name}.json"
    atomic.write_json(json_path, metadata)
    return json_path


def policy_stem(path: str | os.PathLike) -> Path:
    """``path`` without a ``.json`` or ``.msgpack`` suffix: the policy file it names."""
    path = Path(path)
    return path.with_suffix("") if path.suffix in _SUFFIXES else path


def _same_shapes(template: Any, params: Any) -> bool:
    shapes = jax.tree.map(lambda a: (np.shape(a), np.asarray(a).dtype), params)
    expected = jax.tree.map(lambda a: (np.shape(a), np.asarray(a).dtype), template)
    return jax.tree.structure(params) == jax.tree.structure(template) and shapes == expected


def load_policy(path: str | os.PathLike) -> Policy:
    """The policy in a policy file, ready to act.

    Args:
        path: the policy's ``.json`` or ``.msgpack`` file, or their common stem.

    Raises:
        ValueError: where the files are missing, of another format or version, do not
            belong together, or hold parameters of another network.
    """
    stem = policy_stem(path)
    json_path = stem.with_name(stem.name + ".json")
    params_path = stem.with_name(stem.name + ".msgpack")
    for needed in (json_path, params_path):
        if not needed.is_file():
            raise ValueError(f"{str(path)!r} is not a policy file: {needed} does not exist")
    metadata = read_metadata(json_path, _ACTORS)
    check_params_size(params_path, metadata)
    data = params_path.read_bytes()
    if hashlib.sha256(data).hexdigest() != metadata.params_sha256:
        raise ValueError(
            f"{params_path} does not belong to {json_path}: its SHA-256 differs from the "
            "one the JSON records (the two were written by different saves)"
        )
    spec, hidden_sizes = metadata.spec, metadata.hidden_sizes
    actor, _ = _ACTORS[metadata.learner](spec, hidden_sizes)
    template = actor.init(jax.random.PRNGKey(0), jnp.zeros((1, spec.obs_dim), jnp.float32))
    try:
        params = serialization.from_bytes(template, data)
    except (ValueError, TypeError, KeyError) as err:
        raise ValueError(
            f"{params_path} does not fit the network {json_path} describes: {err}"
        ) from None
    if not _same_shapes(template, params):
        raise ValueError(
            f"{params_path} holds parameters of other shapes than the {metadata.learner} "
            f"actor {json_path} describes (hidden sizes {list(hidden_sizes)}, "
            f"obs_dim {spec.obs_dim}, action_dim {spec.action_dim})"
        )
    return Policy(
        learner=metadata.learner,
        spec=spec,
        hidden_sizes=hidden_sizes,
        params=params,
        env_id=metadata.env_id,
        env_kwargs=metadata.env_kwargs,
        extra=metadata.extra,
        path=json_path,
        observation_layout=metadata.observation_layout,
        wrappers=metadata.wrappers,
    )
