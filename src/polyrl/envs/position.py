"""Where the agent is: a 2-D position per task, for state-coverage maps.

``position_xy(env)`` reads the position from the simulator state (``qpos`` for MuJoCo
tasks), not from the observation, which for most tasks leaves the torso position out:

- Swimmer, Ant, Humanoid: the torso's (x, y) on the ground plane, metres.
- Hopper, Walker2d, HalfCheetah move in the x–z plane and have no y: the torso's
  (x, z), forward position and height above the ground, metres.
- Reacher: the fingertip's (x, y), metres (the arm is fixed at the origin).
- Maze2D and Room2D: the point's (x, y), cells.
- gymnasium-robotics' PointMaze and AntMaze: the point's or the ant torso's (x, y), m.

The sparse variants and the gather tasks (``polyrl/SwimmerGather-v0``,
``polyrl/AntGather-v0``) read as the robot they are built on.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import gymnasium
import numpy as np

if TYPE_CHECKING:
    from gymnasium.envs.mujoco.mujoco_env import MujocoEnv


def position_xy(env: gymnasium.Env) -> np.ndarray:
    """The task's 2-D position (see the module docstring): float64 array (2,).

    ``env`` may be wrapped; the position is read from ``env.unwrapped``.

    Raises:
        ValueError: for an environment that is none of the tasks above.
    """
    base = env.unwrapped
    # Imported here, not at the top, so that importing polyrl.envs imports neither the
    # environment modules nor MuJoCo.
    from polyrl.envs.maze import Maze2DEnv

    if isinstance(base, Maze2DEnv):
        return base.position
    # gymnasium-robotics' mazes: the point's, or the ant's free joint's, qpos[0:2].
    for kind, inner in (("PointMazeEnv", "point_env"), ("AntMazeEnv", "ant_env")):
        if type(base).__name__ == kind:
            return np.array(getattr(base, inner).data.qpos[0:2], dtype=np.float64)
    from gymnasium.envs.mujoco.ant_v5 import AntEnv
    from gymnasium.envs.mujoco.half_cheetah_v5 import HalfCheetahEnv
    from gymnasium.envs.mujoco.hopper_v5 import HopperEnv
    from gymnasium.envs.mujoco.humanoid_v5 import HumanoidEnv
    from gymnasium.envs.mujoco.reacher_v5 import ReacherEnv
    from gymnasium.envs.mujoco.swimmer_v5 import SwimmerEnv
    from gymnasium.envs.mujoco.walker2d_v5 import Walker2dEnv

    if isinstance(base, AntEnv | HumanoidEnv):
        # A free joint: qpos[0:3] is the torso's world position.
        return np.array(base.data.qpos[0:2], dtype=np.float64)
    if isinstance(base, SwimmerEnv):
        return _slide_root(base, axes=(0, 1))
    if isinstance(base, HopperEnv | Walker2dEnv | HalfCheetahEnv):
        return _slide_root(base, axes=(0, 2))
    if isinstance(base, ReacherEnv):
        return _reacher_fingertip(base)
    raise ValueError(
        f"position_xy does not know {type(base).__name__}; it reads Swimmer, Reacher, Hopper, "
        "HalfCheetah, Walker2d, Humanoid and Ant (v5), their polyrl sparse and gather variants and "
        "polyrl/Maze2D-v0 (and Room2D-v0), and gymnasium-robotics' PointMaze and AntMaze"
    )


def _slide_root(base: MujocoEnv, axes: tuple[int, int]) -> np.ndarray:
    """Torso position for a torso moved by slide joints qpos[0] and qpos[1] along ``axes``.

    A slide joint moves its body from where the model places it by (qpos − qpos0), so the
    world coordinate is the torso's model position plus that offset.
    """
    model, qpos = base.model, base.data.qpos
    torso = model.body("torso").id
    return np.array(
        [model.body_pos[torso][axis] + qpos[k] - model.qpos0[k] for k, axis in enumerate(axes)],
        dtype=np.float64,
    )


def _reacher_fingertip(base: MujocoEnv) -> np.ndarray:
    """Fingertip (x, y) of the two-link planar arm, from its joint angles qpos[0:2]."""
    model, qpos = base.model, base.data.qpos
    origin = model.body_pos[model.body("body0").id]
    upper = model.body_pos[model.body("body1").id][0]  # link lengths along each body's x
    lower = model.body_pos[model.body("fingertip").id][0]
    a0, a01 = qpos[0], qpos[0] + qpos[1]
    return np.array(
        [
            origin[0] + upper * math.cos(a0) + lower * math.cos(a01),
            origin[1] + upper * math.sin(a0) + lower * math.sin(a01),
        ],
        dtype=np.float64,
    )
