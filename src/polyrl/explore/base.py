"""The protocol every exploration strategy follows, and the registry of strategies.

A strategy is seeded and batched over B environments. The training loop, ``polyrl
explore`` and the Stable-Baselines3 adapter all drive it the same way:

    explorer.reset()                                   # episode start, every env
    a = explorer.act(policy_action, obs)               # (B, d) behaviour actions
    explorer.invalid                                   # (B,) bool: whose a restarted
    explorer.end_episode(done)                         # (B,) bool: whose episode ended
    explorer.reset(done)                               # those envs start again

Each strategy declares its parameters once, as a params dataclass
(``polyrl.explore.params``), registered beside it. Strategies keep all their state in
plain attributes (numpy arrays and Generators), so a saved strategy resumes exactly.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from polyrl.chain.persistent import SeedLike
from polyrl.checks import require_int_at_least, unknown_name_message
from polyrl.explore.params import StrategyParams


@runtime_checkable
class Explorer(Protocol):
    """An exploration strategy over B environments with actions in [low, high]^d."""

    name: str
    batch_size: int
    low: np.ndarray
    high: np.ndarray

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Start new episodes for the envs in ``mask`` (B,) bool, all when None."""

    def act(self, policy_action: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """Behaviour actions (B, d) in the box, from the policy's actions (B, d) and the
        observations (B, obs_dim)."""

    def end_episode(self, mask: np.ndarray) -> None:
        """Told which envs' episodes just ended (terminated or truncated), (B,) bool."""

    @property
    def invalid(self) -> np.ndarray:
        """After ``act``: which envs' proposed actions left the box, (B,) bool.

        Only a chain with the paper's ``restart`` boundary reports any: it has replaced
        such an action by the start A_0 of a new chain. Algorithm 1 (lines 14-16) ends the
        episode there, so the env runner ends it and takes A_0 as the first action of the
        next (``polyrl.training.rollout``). Always False for strategies without walls.
        """


def as_generator(seed: SeedLike) -> np.random.Generator:
    """The Generator itself, or a new one seeded from ``seed``."""
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def episode_rows(mask: np.ndarray | None, batch_size: int) -> np.ndarray:
    """Indices of the envs a (B,) bool ``mask`` selects; every env when None."""
    if mask is None:
        return np.arange(batch_size)
    m = np.asarray(mask, dtype=bool)
    if m.shape != (batch_size,):
        raise ValueError(f"mask must have shape ({batch_size},), got {m.shape}")
    return np.flatnonzero(m)


class Strategy:
    """What every strategy keeps: its box [low, high]^d (float64 (d,) arrays), its batch B,
    its validated parameters and its random stream."""

    name = ""

    def __init__(
        self,
        *,
        low: np.ndarray,
        high: np.ndarray,
        batch_size: int,
        seed: SeedLike,
        params: StrategyParams,
    ) -> None:
        self.params = params
        self.low = np.asarray(low, dtype=np.float64)
        self.high = np.asarray(high, dtype=np.float64)
        self.batch_size = require_int_at_least("batch_size", batch_size, 1)
        self.rng = as_generator(seed)

    @property
    def dim(self) -> int:
        return int(self.low.shape[0])

    @property
    def invalid(self) -> np.ndarray:
        """No proposed action ever leaves the box (see ``Explorer.invalid``)."""
        return np.zeros(self.batch_size, dtype=bool)


def end_episodes(strategy: Explorer, mask: np.ndarray) -> None:
    """The episodes of the envs in ``mask`` (B,) bool ended, terminated or truncated: the
    strategy is told, then restarts them. The one rule of every path that steps an env
    with a strategy (the training loops, ``polyrl explore``, SB3's action noise)."""
    strategy.end_episode(mask)
    strategy.reset(mask)


@dataclass(frozen=True)
class Registered:
    """A strategy's class and the dataclass that declares its parameters."""

    factory: Callable[..., Explorer]
    params: type[StrategyParams]


_REGISTRY: dict[str, Registered] = {}


def register(name: str, params: type[StrategyParams]) -> Callable[[type], type]:
    """Register a strategy class under ``name``, with its parameters' declaration."""

    def deco(factory: type) -> type:
        _REGISTRY[name] = Registered(factory, params)
        return factory

    return deco


def explorer_names() -> list[str]:
    return sorted(_REGISTRY)


def is_strategy_table(key: str, value: Any) -> bool:
    """Whether ``key = value`` of an [explorer] table is a table of one strategy's own
    values (``[explorer.gaussian]``) rather than a parameter."""
    return key in _REGISTRY and isinstance(value, dict)


def strategy_values(values: dict[str, Any], name: str) -> dict[str, Any]:
    """The values of an [explorer] table that strategy ``name`` takes.

    Such a table holds parameters (``sigma = 0.3``) and, under a strategy's name, tables
    of that strategy's own values (``[explorer.gaussian] sigma = 0.4``), so that one file
    gives each strategy of a grid its own setting. The result is the plain values with
    ``name``'s table on top, the other strategies' tables left out; a preset's explorer
    values, all tables, go through it alike.
    """
    plain = {k: v for k, v in values.items() if not is_strategy_table(k, v)}
    own = values.get(name)
    return {**plain, **own} if is_strategy_table(name, own) else plain


def params_class(name: str) -> type[StrategyParams]:
    """The dataclass that declares strategy ``name``'s parameters."""
    return _registered(name).params


def make_params(name: str, **values: Any) -> StrategyParams:
    """Strategy ``name``'s validated parameters: its defaults with ``values`` applied."""
    cls = params_class(name)
    valid = [f.name for f in dataclasses.fields(cls)]
    for key in values:
        if key not in valid:
            raise ValueError(unknown_name_message(f"parameter of explorer {name!r}", key, valid))
    return cls(**values)


def make_explorer(
    name: str,
    *,
    low: np.ndarray | float,
    high: np.ndarray | float,
    dim: int,
    batch_size: int = 1,
    seed: int | np.random.Generator | None = None,
    **params: Any,
) -> Explorer:
    """Build the strategy ``name`` for B = ``batch_size`` envs; ``params`` are its own."""
    checked = make_params(name, **params)
    return build_explorer(
        name, checked, low=low, high=high, dim=dim, batch_size=batch_size, seed=seed
    )


def build_explorer(
    name: str,
    params: StrategyParams,
    *,
    low: np.ndarray | float,
    high: np.ndarray | float,
    dim: int,
    batch_size: int = 1,
    seed: int | np.random.Generator | None = None,
) -> Explorer:
    """Build the strategy ``name`` from its validated ``params`` (``make_params``; a run's
    ``TrainConfig.explorer``) for B = ``batch_size`` envs in the box [low, high]^dim."""
    registered = _registered(name)
    if not isinstance(params, registered.params):
        raise TypeError(
            f"explorer {name!r} takes {registered.params.__name__}, got {type(params).__name__}"
        )
    lo = np.broadcast_to(np.asarray(low, dtype=np.float64), (dim,)).copy()
    hi = np.broadcast_to(np.asarray(high, dtype=np.float64), (dim,)).copy()
    return registered.factory(low=lo, high=hi, batch_size=batch_size, seed=seed, params=params)


def _registered(name: str) -> Registered:
    if name not in _REGISTRY:
        raise ValueError(unknown_name_message("explorer", name, _REGISTRY))
    return _REGISTRY[name]
