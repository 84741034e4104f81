"""Tasks: the gymnasium v5 MuJoCo tasks, their sparse-reward variants, the gather tasks and
a 2-D maze.

Importing this package (which ``import polyrl`` does) registers the polyrl gymnasium ids
without importing MuJoCo or the environment modules:

- ``polyrl/Maze2D-v0`` (``polyrl.envs.maze.Maze2DEnv``),
- ``polyrl/SparseSwimmer-v0``, ``polyrl/SparseHopper-v0``, ``polyrl/SparseHalfCheetah-v0``,
  ``polyrl/SparseWalker2d-v0``, ``polyrl/SparseAnt-v0`` (``polyrl.envs.sparse``),
- ``polyrl/SwimmerGather-v0``, ``polyrl/AntGather-v0`` (``polyrl.envs.gather``).

``known_env_ids()`` lists every task polyrl knows, ``task_info(id)`` describes one and
``position_xy(env)`` reads the agent's 2-D position for state-coverage maps and
``maze_map_of(env or id)`` a maze task's grid of walls (``MazeMap``, for Maze2D and
gymnasium-robotics' PointMaze and AntMaze) to count and draw those positions on. ``make(id)``
is ``gymnasium.make`` with MuJoCo's C warnings sent to Python's ``warnings`` module as
``MujocoWarning`` and MuJoCo's deprecation of gymnasium's HalfCheetah model dropped;
polyrl makes every env through it.
"""

from polyrl.envs.catalog import (
    SuccessThreshold,
    TaskInfo,
    known_env_ids,
    success_threshold,
    task_info,
)
from polyrl.envs.maze_map import GOAL_EPISODES, GOAL_STEPS, MazeMap, maze_map_of
from polyrl.envs.position import position_xy
from polyrl.envs.quiet import MujocoWarning, make, route_mujoco_warnings
from polyrl.envs.registration import MAZE_ID, SPARSE_TASKS, register_envs

__all__ = [
    "GOAL_EPISODES",
    "GOAL_STEPS",
    "MAZE_ID",
    "SPARSE_TASKS",
    "MazeMap",
    "MujocoWarning",
    "SuccessThreshold",
    "TaskInfo",
    "known_env_ids",
    "make",
    "maze_map_of",
    "position_xy",
    "register_envs",
    "route_mujoco_warnings",
    "success_threshold",
    "task_info",
]
