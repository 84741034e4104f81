"""A warm-up strategy, then the policy: PolyRL in place of SAC's uniform-random warm-up.

SAC begins by acting uniformly at random for its first ``start_steps`` env steps (10,000
in the 2021 form's settings), and only then samples its own stochastic policy. SAC-PolyRL
keeps everything else and fills those first steps with a PolyRL chain instead. A training
loop needs nothing more than this strategy: it passes SAC's sampled action as the policy's
action at every step, and ``act`` returns the warm-up strategy's action for the first
``steps`` steps of each env and SAC's own action afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from polyrl.checks import require_choice
from polyrl.explore.base import (
    Strategy,
    explorer_names,
    make_explorer,
    register,
    strategy_values,
)
from polyrl.explore.params import StrategyParams, setting


@dataclass(frozen=True)
class WarmupParams(StrategyParams):
    strategy: str = setting("polyrl-2021", "the warm-up strategy (uniform is SAC's own warm-up)")
    steps: int = setting(10_000, "warm-up length per env", unit="env steps", low=0)
    params: dict[str, Any] = setting(
        {},
        "the warm-up strategy's own parameters (a table; a table under a strategy's name "
        "holds that strategy's alone)",
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        options = [n for n in explorer_names() if n != "warmup"]
        require_choice("warm-up strategy", self.strategy, options)
        # One file can give each warm-up strategy of a grid its own values; the run keeps
        # those of its own strategy only (explore.base.strategy_values).
        object.__setattr__(self, "params", strategy_values(self.params, self.strategy))


@register("warmup", WarmupParams)
class WarmupThenPolicy(Strategy):
    """``strategy`` acts for the first ``steps`` steps of each env, then the policy alone.

    Attributes:
        inner: the warm-up strategy.
        steps_taken: env steps taken so far, per env, (B,) int.
    """

    name = "warmup"

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        params = self.params
        self.steps = params.steps
        self.inner = make_explorer(
            params.strategy,
            low=self.low,
            high=self.high,
            dim=self.low.shape[0],
            batch_size=self.batch_size,
            seed=self.rng,
            **params.params,
        )
        self.steps_taken = np.zeros(self.batch_size, dtype=np.int64)
        self._invalid = np.zeros(self.batch_size, dtype=bool)

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.inner.reset(mask)

    def act(self, policy_action: np.ndarray, obs: np.ndarray) -> np.ndarray:
        policy = np.clip(
            np.asarray(policy_action, dtype=np.float64).reshape(self.batch_size, -1),
            self.low,
            self.high,
        )
        warm = self.steps_taken < self.steps
        action = policy
        self._invalid = np.zeros(self.batch_size, dtype=bool)
        if warm.any():
            action = np.where(warm[:, None], self.inner.act(policy_action, obs), policy)
            self._invalid = self.inner.invalid & warm
        self.steps_taken += 1
        return action

    @property
    def invalid(self) -> np.ndarray:
        """The warm-up strategy's invalid actions, where it acted at the last ``act``."""
        return self._invalid

    def end_episode(self, mask: np.ndarray) -> None:
        self.inner.end_episode(mask)
