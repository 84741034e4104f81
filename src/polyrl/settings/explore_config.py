"""A pure-exploration run's settings (``polyrl explore``, and the coverage runs of a
study): one strategy alone on one task, no learning."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from polyrl.checks import require_int_at_least, require_positive, require_seed
from polyrl.envs.kwargs import check_env_kwargs_values
from polyrl.envs.making import check_env
from polyrl.envs.wrappers import check_wrapper_values
from polyrl.explore import make_params
from polyrl.explore.params import StrategyParams

EXPLORE_COMMAND = "explore"  # config.json's "command" of such a run


@dataclass(frozen=True)
class ExploreConfig:
    """One strategy alone on one task.

    Attributes:
        env: the gymnasium id (or module:id), its action space a Box.
        env_kwargs: keyword arguments of the task.
        wrappers: gymnasium wrappers of the task, in order (``polyrl.envs.wrappers``).
        explorer: the strategy's name.
        params: its validated parameters (``polyrl.explore.make_params``).
        steps: env steps to take, >= 2.
        seed: the run's seed; its ``explorer`` and ``env`` streams drive the strategy and
            the episodes' resets, as a training run's do.
        state_cell: the cell side of the state-space coverage, position units.
    """

    env: str
    explorer: str
    params: StrategyParams
    steps: int
    seed: int = 0
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict, hash=False)
    wrappers: list[dict[str, Any]] = dataclasses.field(default_factory=list, hash=False)
    state_cell: float = 0.05

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "env_kwargs", check_env_kwargs_values(self.env_kwargs))
        set_(self, "wrappers", check_wrapper_values(self.wrappers))
        set_(self, "steps", require_int_at_least("steps", self.steps, 2))
        set_(self, "seed", require_seed("seed", self.seed))
        set_(self, "state_cell", require_positive("cell", self.state_cell))
        check_env(self.env, self.env_kwargs, self.wrappers)

    @classmethod
    def make(
        cls, explorer: str, params: dict[str, Any] | None = None, **values: Any
    ) -> ExploreConfig:
        """The config of strategy ``explorer`` with its ``params`` validated."""
        return cls(explorer=explorer, params=make_params(explorer, **(params or {})), **values)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data, as the run's config.json begins; ``from_dict`` inverts it."""
        data = {
            "command": EXPLORE_COMMAND,
            "env": self.env,
            "env_kwargs": dict(self.env_kwargs),
            "explorer": self.explorer,
            "explorer_params": dataclasses.asdict(self.params),
            "steps": self.steps,
            "seed": self.seed,
            "state_cell": self.state_cell,
        }
        if self.wrappers:  # a run without keeps the config.json of before wrappers
            data["wrappers"] = [dict(w) for w in self.wrappers]
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ExploreConfig:
        """Rebuild and revalidate a config written by ``to_dict``."""
        return cls.make(
            data["explorer"], data.get("explorer_params", {}), env=data["env"],
            env_kwargs=data.get("env_kwargs", {}), wrappers=data.get("wrappers", []),
            steps=data["steps"],
            seed=data.get("seed", 0), state_cell=data.get("state_cell", 0.05),
        )  # fmt: skip
