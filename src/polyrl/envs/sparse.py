"""Sparse-reward locomotion tasks: reward 1 on every step on which the torso is at least a
threshold ahead of its start along x, else 0.

The 2021 form of PolyRL is evaluated on MuJoCo tasks whose dense reward is replaced by a
sparse one: on each step the reward is 1 when the torso's x position has moved at least
``threshold`` forward (in +x, the direction the dense reward pays for) from where the
episode started, else 0. The dynamics, the observation and ``terminated`` (falling, for
the tasks that can fall) are those of the gymnasium v5 task underneath.

The info dict of every step adds ``dense_reward`` (the v5 task's reward for that step)
and ``x_displacement`` (torso x minus its value after reset, in metres).

Default thresholds: 1 m for Swimmer, Hopper, Walker2d and Ant, as in the sparse MuJoCo
tasks commonly used for exploration studies, and 5 m for HalfCheetah, as in VIME's
SparseHalfCheetah (HalfCheetah cannot fall, so it is asked to go farther). Set another with
``gymnasium.make(id, threshold=...)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.envs.mujoco.ant_v5 import AntEnv
from gymnasium.envs.mujoco.half_cheetah_v5 import HalfCheetahEnv
from gymnasium.envs.mujoco.hopper_v5 import HopperEnv
from gymnasium.envs.mujoco.swimmer_v5 import SwimmerEnv
from gymnasium.envs.mujoco.walker2d_v5 import Walker2dEnv
from gymnasium.utils import EzPickle

from polyrl.checks import require_non_negative


class SparseDisplacementReward:
    """Mixin over a gymnasium v5 MuJoCo task whose ``qpos[0]`` is the torso's x position.

    Args:
        threshold: forward displacement (metres, >= 0) from which a step is rewarded;
            None takes the class's ``default_threshold``.
        **kwargs: passed to the v5 task (``frame_skip``, ``reset_noise_scale``, ...).
    """

    default_threshold: float = 1.0

    def __init__(self, threshold: float | None = None, **kwargs: Any) -> None:
        chosen = self.default_threshold if threshold is None else threshold
        self.threshold = require_non_negative("threshold", chosen)
        super().__init__(**kwargs)
        # The v5 task records its own constructor arguments for pickling and copying;
        # record ours instead, so that a copy is the same sparse task.
        EzPickle.__init__(self, threshold=self.threshold, **kwargs)
        self._start_x = float(self.data.qpos[0])

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = super().reset(seed=seed, options=options)
        self._start_x = float(self.data.qpos[0])
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, dense_reward, terminated, truncated, info = super().step(action)
        displacement = float(self.data.qpos[0]) - self._start_x
        reward = 1.0 if displacement >= self.threshold else 0.0
        info = {**info, "dense_reward": float(dense_reward), "x_displacement": displacement}
        return obs, reward, terminated, truncated, info


class SparseSwimmerEnv(SparseDisplacementReward, SwimmerEnv):
    """``polyrl/SparseSwimmer-v0``: Swimmer-v5 with the sparse reward; default threshold 1 m."""

    default_threshold = 1.0


class SparseHopperEnv(SparseDisplacementReward, HopperEnv):
    """``polyrl/SparseHopper-v0``: Hopper-v5 with the sparse reward; default threshold 1 m."""

    default_threshold = 1.0


class SparseHalfCheetahEnv(SparseDisplacementReward, HalfCheetahEnv):
    """``polyrl/SparseHalfCheetah-v0``: HalfCheetah-v5 with the sparse reward; default
    threshold 5 m."""

    default_threshold = 5.0


class SparseWalker2dEnv(SparseDisplacementReward, Walker2dEnv):
    """``polyrl/SparseWalker2d-v0``: Walker2d-v5 with the sparse reward; default threshold
    1 m."""

    default_threshold = 1.0


class SparseAntEnv(SparseDisplacementReward, AntEnv):
    """``polyrl/SparseAnt-v0``: Ant-v5 with the sparse reward; default threshold 1 m."""

    default_threshold = 1.0
