"""A policy file's JSON half, read and checked field by field before anything is built
from it or its parameters are read.

A policy file can come from anyone, so its JSON is treated as a config is: each field is
checked for its type and range, and the network it describes is bounded, so that a file
naming a network of 10^10 weights is refused in one line instead of exhausting memory
when the actor is built. The parameters' .msgpack is then read only if its size fits
that network.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from polyrl.agents.base import AgentSpec
from polyrl.checks import format_bytes, require_int_at_least, unknown_name_message
from polyrl.envs.wrappers import check_wrapper_values
from polyrl.version import __version__

FORMAT = "polyrl-policy"
FORMAT_VERSION = 1
JSON_CAP = 1 << 20  # a policy's JSON is about 1 kB; its ``extra`` is small metadata
# The most weights an actor of a policy file may have: 200 MB of float32, ~760 times the
# paper's (400, 300) actor on Humanoid (about 262,000).
MAX_PARAMS = 50_000_000
_MSGPACK_OVERHEAD = 64 * 1024  # msgpack's framing of the parameter tree


@dataclass(frozen=True)
class PolicyMetadata:
    """What a policy file's JSON says, checked.

    Attributes:
        learner: the learner that trained the actor.
        spec: observation and action sizes, and the action box (env units).
        hidden_sizes: widths of the actor's hidden layers, each >= 1.
        env_id, env_kwargs: the task it was trained on.
        extra: what the saver added.
        params_sha256: the SHA-256 of the parameters' .msgpack, hex.
        observation_layout: how a Dict observation is laid flat, where the task has one
            (``polyrl.envs.flat_observation``).
        wrappers: the gymnasium wrappers the task was trained with, in order
            (``polyrl.envs.wrappers``).
    """

    learner: str
    spec: AgentSpec
    hidden_sizes: tuple[int, ...]
    env_id: str
    env_kwargs: dict[str, Any]
    extra: dict[str, Any]
    params_sha256: str
    # A Dict-observing task's parts laid flat, (key, size) in order; None for a Box task.
    observation_layout: tuple[tuple[str, int], ...] | None = None
    wrappers: tuple[dict[str, Any], ...] = ()

    def max_params_bytes(self) -> int:
        """The most bytes the parameters' .msgpack of this network can take: its weights
        as float32 (two output heads, as SAC's mean and log-std, for every learner) and
        msgpack's framing."""
        return 4 * network_weights(self.spec, self.hidden_sizes) + _MSGPACK_OVERHEAD


def network_weights(spec: AgentSpec, hidden_sizes: tuple[int, ...]) -> int:
    """Weights and biases of an MLP actor obs_dim -> hidden_sizes -> 2 * action_dim."""
    widths = [spec.obs_dim, *hidden_sizes, 2 * spec.action_dim]
    return sum((a + 1) * b for a, b in itertools.pairwise(widths))


def read_metadata(json_path: Path, learners: Iterable[str]) -> PolicyMetadata:
    """The checked JSON of the policy file at ``json_path``, whose learner is one of
    ``learners``.

    Raises:
        ValueError: one line naming the file and the field, for a file over ``JSON_CAP``,
            that is not JSON, of another format or version, or with a field of the wrong
            type or range, or describing a network of over ``MAX_PARAMS`` weights.
    """
    data = _read_json(json_path)
    learner = data.get("learner")
    if learner not in set(learners):
        raise ValueError(f"{json_path}: {unknown_name_message('learner', learner, learners)}")
    try:
        metadata = _checked(data, learner)
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{json_path} is corrupt: {err}") from None
    weights = network_weights(metadata.spec, metadata.hidden_sizes)
    if weights > MAX_PARAMS:
        raise ValueError(
            f"{json_path} describes an actor of {weights:,} weights (hidden sizes "
            f"{list(metadata.hidden_sizes)}, obs_dim {metadata.spec.obs_dim}, action_dim "
            f"{metadata.spec.action_dim}); policy files hold at most {MAX_PARAMS:,}"
        )
    return metadata


def check_params_size(params_path: Path, metadata: PolicyMetadata) -> None:
    """Refuse a .msgpack larger than the network ``metadata`` describes can be, in one line,
    before it is read."""
    size, cap = params_path.stat().st_size, metadata.max_params_bytes()
    if size > cap:
        raise ValueError(
            f"{params_path} is {format_bytes(size)}, more than the parameters of the network "
            f"its JSON describes can take ({format_bytes(cap)}); it is not read"
        )


def _read_json(json_path: Path) -> dict[str, Any]:
    try:
        size = json_path.stat().st_size
        if size > JSON_CAP:
            raise ValueError(f"it is {format_bytes(size)}, over {format_bytes(JSON_CAP)}")
        data = json.loads(json_path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError) as err:
        raise ValueError(f"{json_path} cannot be read as a policy file: {err}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"{json_path} is not a polyrl policy file (no format {FORMAT!r})")
    version = data.get("format_version")
    if version != FORMAT_VERSION:
        raise ValueError(
            f"{json_path} has policy format version {version!r}; this polyrl "
            f"({__version__}) reads version {FORMAT_VERSION}"
        )
    return data


def _checked(data: dict[str, Any], learner: str) -> PolicyMetadata:
    """The fields of ``data``, each checked; raises KeyError, TypeError or ValueError."""
    obs_dim = require_int_at_least("obs_dim", _strict_int(data["obs_dim"]), 1)
    action_dim = require_int_at_least("action_dim", _strict_int(data["action_dim"]), 1)
    low = _bounds("action_low", data["action_low"], action_dim)
    high = _bounds("action_high", data["action_high"], action_dim)
    if any(lo > hi for lo, hi in zip(low, high, strict=True)):
        raise ValueError(f"action_low must not lie above action_high, got {low} and {high}")
    hidden = data["hidden_sizes"]
    if not isinstance(hidden, list) or not hidden:
        raise ValueError(f"hidden_sizes must be a non-empty list of integers, got {hidden!r}")
    sizes = tuple(require_int_at_least("hidden_sizes", _strict_int(h), 1) for h in hidden)
    env_id, env_kwargs, extra = data["env_id"], data["env_kwargs"], data.get("extra", {})
    for name, value, kind in (
        ("env_id", env_id, str),
        ("env_kwargs", env_kwargs, dict),
        ("extra", extra, dict),
        ("params_sha256", data.get("params_sha256"), str),
    ):
        if not isinstance(value, kind):
            raise TypeError(f"{name} must be a {kind.__name__}, got {value!r}")
    spec = AgentSpec(obs_dim=obs_dim, action_dim=action_dim, action_low=low, action_high=high)
    layout = _layout(data.get("observation_layout"), obs_dim)
    wrappers = tuple(check_wrapper_values(data.get("wrappers", [])))
    return PolicyMetadata(
        learner, spec, sizes, env_id, dict(env_kwargs), dict(extra), data["params_sha256"],
        layout, wrappers,
    )  # fmt: skip


def _layout(value: Any, obs_dim: int) -> tuple[tuple[str, int], ...] | None:
    """A layout of [key, size] pairs whose sizes add up to ``obs_dim``, or None."""
    if value is None:
        return None
    ok = isinstance(value, list) and all(
        isinstance(p, list) and len(p) == 2 and isinstance(p[0], str) for p in value
    )
    if not ok:
        raise ValueError(f"observation_layout must be a list of [key, size], got {value!r}")
    layout = tuple((k, require_int_at_least("observation_layout size", _strict_int(n), 1))
                   for k, n in value)  # fmt: skip
    if sum(n for _, n in layout) != obs_dim:
        raise ValueError(f"observation_layout's sizes {layout} do not add up to obs_dim {obs_dim}")
    return layout


def _strict_int(value: Any) -> int:
    """``value`` if it is a JSON integer: 3.0, 3.7 and "3" are not (the saver writes ints)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"expected an integer, got {value!r}")
    return value


def _bounds(name: str, value: Any, action_dim: int) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != action_dim:
        raise ValueError(f"{name} must be a list of {action_dim} numbers, got {value!r}")
    out = []
    for x in value:
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
            raise ValueError(f"{name} must hold finite numbers, got {x!r}")
        out.append(float(x))
    return tuple(out)
