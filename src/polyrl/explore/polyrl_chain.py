"""PolyRL, first form: the persistent action chain drives the environment."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from polyrl.chain import BOUNDARIES, PersistentChain
from polyrl.chain.calibration import mean_bond_angle
from polyrl.chain.time_scale import chain_time_scale
from polyrl.explore.base import Strategy, register
from polyrl.explore.params import StrategyParams, setting

# The paper's chain in user terms, for the help lines: 1000-step episodes, the box [-1, 1].
_PAPER = chain_time_scale(0.08, 0.0004, episode_steps=1000, box_width=2.0)


@dataclass(frozen=True)
class PolyRLParams(StrategyParams):
    persistence_length: float = setting(
        0.08,
        "Lp, the chain's persistence length (paper: 0.08, so Lp / b0 = "
        f"{_PAPER.persistence_steps:g} steps of persistence)",
        unit="action units",
        low=0.0, low_open=True,
    )  # fmt: skip
    step_size: float = setting(
        0.0004,
        "b0, the bond length, how far the action moves a step (paper: 0.0004, "
        f"{_PAPER.relative_step:g} of the box width, {_PAPER.episode_contour:g} walked "
        "in a 1000-step episode)",
        unit="action units",
        low=0.0, low_open=True,
    )  # fmt: skip
    angle_std: float = setting(0.05, "σ of the bond angle", unit="radians", low=0.0)
    boundary: str = setting("reflect", "what a step out of the box does", choices=BOUNDARIES)
    calibrate: bool = setting(True, "exact persistence length (true) or the paper's rule")

    tuning_axis_units: ClassVar[dict[str, str]] = {"persistence_steps": "steps"}

    @classmethod
    def tuning_axes(cls, values: dict[str, float]) -> dict[str, float]:
        """Where a study varies Lp and b0 together, the chain's own terms: its persistence
        Lp / b0 in steps, then its step b0 (the last axis, a figure's x); Lp alone says
        little, since the same Lp persists for more steps with a shorter step. Otherwise
        each setting as given."""
        if not {"persistence_length", "step_size"} <= values.keys():
            return super().tuning_axes(values)
        rest = {k: v for k, v in values.items() if k not in ("persistence_length", "step_size")}
        # 12 significant digits: the ratio of two decimal values carries float rounding, and
        # a persistence meant as 3 steps (0.3 / 0.1) should read, and group, as 3, not as
        # 2.9999999999999996.
        steps = float(f"{values['persistence_length'] / values['step_size']:.12g}")
        return {**rest, "persistence_steps": steps, "step_size": values["step_size"]}

    def __post_init__(self) -> None:
        super().__post_init__()
        # A calibrated θ̄ exists only for σ <= sqrt(2 b0 / Lp): refused here, named.
        mean_bond_angle(
            self.step_size, self.persistence_length, self.angle_std, calibrate=self.calibrate
        )


@register("polyrl", PolyRLParams)
class PolyRLExplorer(Strategy):
    """Behaviour actions from a persistent chain in the action box, one chain per env.

    The policy's action is ignored: in Algorithm 1 the chain alone acts during the
    exploration phase. A chain restarts (new A_0, new H_1) when its env's episode ends,
    which is the paper's "invalid state: end the episode and restart the chain". With the
    ``restart`` boundary, a step out of the box restarts the chain too, and ``invalid``
    says so: the env runner then ends the episode (the paper's invalid action).
    """

    name = "polyrl"

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        params = self.params
        self.chain = PersistentChain(
            dim=self.low.shape[0],
            persistence_length=params.persistence_length,
            step_size=params.step_size,
            angle_std=params.angle_std,
            low=self.low,
            high=self.high,
            boundary=params.boundary,
            calibrate=params.calibrate,
            batch_size=self.batch_size,
            seed=self.rng,
        )

    def reset(self, mask: np.ndarray | None = None) -> None:
        # The first act() after a reset returns the new chain's start A_0.
        self.chain.reset(mask)

    def act(self, policy_action: np.ndarray, obs: np.ndarray) -> np.ndarray:
        return self.chain.step()

    def end_episode(self, mask: np.ndarray) -> None:
        pass

    @property
    def invalid(self) -> np.ndarray:
        # Only the restart boundary restarts a chain at a wall.
        return self.chain.restarted
