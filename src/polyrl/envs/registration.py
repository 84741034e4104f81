"""The gymnasium ids that polyrl registers, and their registration.

Registration names each environment by an entry-point string, so registering imports
neither MuJoCo nor the modules that define the environments; gymnasium imports them on the
first ``gymnasium.make``. It runs on ``import polyrl``.
"""

from __future__ import annotations

from typing import Any

import gymnasium

from polyrl.envs.maze_layout import ROOM_LAYOUT  # a string: numpy only, no env module

MAZE_ID = "polyrl/Maze2D-v0"
# The same point mass in an open room (maze_layout.ROOM_LAYOUT) with short episodes: a
# sparse task that a learner can solve in minutes, the demo's.
ROOM_ID = "polyrl/Room2D-v0"

# Sparse id -> (entry point, the dense gymnasium task it is built on). Each takes the
# episode length of the task it is built on.
SPARSE_TASKS: dict[str, tuple[str, str]] = {
    "polyrl/SparseSwimmer-v0": ("polyrl.envs.sparse:SparseSwimmerEnv", "Swimmer-v5"),
    "polyrl/SparseHopper-v0": ("polyrl.envs.sparse:SparseHopperEnv", "Hopper-v5"),
    "polyrl/SparseHalfCheetah-v0": ("polyrl.envs.sparse:SparseHalfCheetahEnv", "HalfCheetah-v5"),
    "polyrl/SparseWalker2d-v0": ("polyrl.envs.sparse:SparseWalker2dEnv", "Walker2d-v5"),
    "polyrl/SparseAnt-v0": ("polyrl.envs.sparse:SparseAntEnv", "Ant-v5"),
}

# Gather id -> (entry point, the gymnasium robot it is built on); polyrl.envs.gather.
# Each is truncated at GATHER_EPISODE_STEPS, VIME's path length for SwimmerGather.
GATHER_TASKS: dict[str, tuple[str, str]] = {
    "polyrl/SwimmerGather-v0": ("polyrl.envs.gather:SwimmerGatherEnv", "Swimmer-v5"),
    "polyrl/AntGather-v0": ("polyrl.envs.gather:AntGatherEnv", "Ant-v5"),
}

MAZE_EPISODE_STEPS = 1000
GATHER_EPISODE_STEPS = 500
ROOM_EPISODE_STEPS = 200


def register_envs() -> None:
    """Register polyrl's gymnasium ids; ids already in the registry are left as they are.

    Safe to call any number of times (importing or reloading polyrl calls it again), and
    it never warns about overriding an id.
    """
    _register_once(MAZE_ID, "polyrl.envs.maze:Maze2DEnv", MAZE_EPISODE_STEPS)
    _register_once(
        ROOM_ID, "polyrl.envs.maze:Maze2DEnv", ROOM_EPISODE_STEPS, {"layout": ROOM_LAYOUT}
    )
    for env_id, (entry_point, base_id) in SPARSE_TASKS.items():
        _register_once(env_id, entry_point, gymnasium.spec(base_id).max_episode_steps)
    for env_id, (entry_point, _) in GATHER_TASKS.items():
        _register_once(env_id, entry_point, GATHER_EPISODE_STEPS)


def _register_once(
    env_id: str,
    entry_point: str,
    max_episode_steps: int | None,
    kwargs: dict[str, Any] | None = None,
) -> None:
    if env_id not in gymnasium.registry:
        gymnasium.register(
            id=env_id, entry_point=entry_point, max_episode_steps=max_episode_steps,
            kwargs=kwargs or {},
        )  # fmt: skip
