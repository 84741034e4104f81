"""The tasks polyrl knows, and what each one is: dimensions, bounds, length, reward.

``task_info`` builds the task once and reads the dimensions and action bounds from its
spaces (Humanoid's box is [-0.4, 0.4], not [-1, 1]) and the episode length from its
registration; what cannot be read from gymnasium (whether the reward is dense, what makes
a state invalid, which position ``position_xy`` returns) is written here.

Valid states: PolyRL restarts its action chain when the agent reaches an invalid state.
polyrl takes an invalid state to be one where gymnasium reports ``terminated``.
"""

from __future__ import annotations

import functools
import importlib.util
from dataclasses import dataclass

import gymnasium

from polyrl.checks import unknown_name_message
from polyrl.envs.quiet import make
from polyrl.envs.registration import GATHER_TASKS, MAZE_ID, ROOM_ID, SPARSE_TASKS

DENSE, SPARSE = "dense", "sparse"

_NEVER = "never: terminated is always False"
_MAZE_NEVER = "never: terminated means the goal was reached"
_HOPPER_FALLS = (
    "falls: torso height < 0.7 m, |torso angle| > 0.2 rad, or a state entry outside [-100, 100]"
)
_WALKER_FALLS = "falls: torso height outside [0.8, 2.0] m or |torso angle| > 1 rad"
_ANT_FALLS = "flips or jumps: torso height outside [0.2, 1.0] m, or a non-finite state"
_HUMANOID_FALLS = "falls: torso height outside [1.0, 2.0] m"
_GROUND_XY = "torso (x, y), m"
_PLANE_XZ = "torso (x, z): forward, height, m"

# id -> (what makes a state invalid, what position_xy returns).
_DENSE_TASKS: dict[str, tuple[str, str]] = {
    "Swimmer-v5": (_NEVER, _GROUND_XY),
    "Reacher-v5": (_NEVER, "fingertip (x, y), m"),
    "Hopper-v5": (_HOPPER_FALLS, _PLANE_XZ),
    "HalfCheetah-v5": (_NEVER, _PLANE_XZ),
    "Walker2d-v5": (_WALKER_FALLS, _PLANE_XZ),
    "Humanoid-v5": (_HUMANOID_FALLS, _GROUND_XY),
    "Ant-v5": (_ANT_FALLS, _GROUND_XY),
}
_MAZE_FACTS = (_MAZE_NEVER, "point (x, y), cells")
# gymnasium-robotics' goal-conditioned mazes (the robotics extra), listed where it is
# installed; each observes a Dict, laid flat (polyrl.envs.flat_observation).
ROBOTICS_MAZES = (
    "gymnasium_robotics:PointMaze_UMaze-v3",
    "gymnasium_robotics:PointMaze_Medium-v3",
    "gymnasium_robotics:PointMaze_Large-v3",
    "gymnasium_robotics:AntMaze_UMaze-v5",
    "gymnasium_robotics:AntMaze_Medium-v5",
    "gymnasium_robotics:AntMaze_Large-v5",
)
_ROBOTICS_FACTS = (
    "never: a continuing task (continuing_task=True), truncated at its step limit",
    "point or ant torso (x, y), m (the achieved goal)",
)
_ROBOTICS_RULE = (
    "1 on each step within 0.45 of the goal (info['success']: reached the goal), else 0; "
    "observes a Dict, laid flat: achieved_goal, desired_goal, observation"
)


@dataclass(frozen=True)
class TaskInfo:
    """What a task is, as ``polyrl envs`` prints it.

    Attributes:
        env_id: the gymnasium id.
        observation_dim: length of the (flat) observation vector.
        action_dim: length of the action vector.
        action_low, action_high: the action box's bounds, one per action dimension.
        max_episode_steps: the episode length limit from the registration (truncation).
        reward: "dense" or "sparse".
        reward_rule: one line saying when the reward is paid (sparse tasks), else "".
        has_invalid_states: whether the task can end in an invalid state (``terminated``).
        invalid_state: what makes a state invalid, in words.
        position: what ``polyrl.envs.position_xy`` returns for this task.
    """

    env_id: str
    observation_dim: int
    action_dim: int
    action_low: tuple[float, ...]
    action_high: tuple[float, ...]
    max_episode_steps: int | None
    reward: str
    reward_rule: str
    has_invalid_states: bool
    invalid_state: str
    position: str


def known_env_ids() -> list[str]:
    """Every task polyrl knows: the gymnasium v5 tasks, the sparse variants, the gather
    tasks, the maze and the room, and gymnasium-robotics' mazes where it is installed."""
    robotics = list(ROBOTICS_MAZES) if importlib.util.find_spec("gymnasium_robotics") else []
    return [*_DENSE_TASKS, *SPARSE_TASKS, *GATHER_TASKS, MAZE_ID, ROOM_ID, *robotics]


@functools.cache
def task_info(env_id: str) -> TaskInfo:
    """Describe ``env_id`` (one of ``known_env_ids()``), building the task once to read it.

    Raises:
        ValueError: for an id polyrl does not know, naming the closest known ones.
    """
    known = known_env_ids()
    if env_id not in known:
        raise ValueError(unknown_name_message("env id", env_id, known))
    if env_id in _DENSE_TASKS:
        invalid_state, position = _DENSE_TASKS[env_id]
        reward, rule = DENSE, ""
    elif env_id in SPARSE_TASKS:
        base_id = SPARSE_TASKS[env_id][1]
        invalid_state, position = _DENSE_TASKS[base_id]
        reward = SPARSE
    elif env_id in GATHER_TASKS:
        base_id = GATHER_TASKS[env_id][1]
        invalid_state, position = _DENSE_TASKS[base_id]
        reward = SPARSE
    elif env_id in ROBOTICS_MAZES:
        invalid_state, position = _ROBOTICS_FACTS
        reward, rule = SPARSE, _ROBOTICS_RULE
    else:
        invalid_state, position = _MAZE_FACTS
        reward, rule = SPARSE, "1 on entering the goal cell, which ends the episode"
    env = make(env_id)
    try:
        if env_id in SPARSE_TASKS:
            threshold = env.unwrapped.threshold  # type: ignore[attr-defined]
            rule = f"1 on a step with torso x − start x ≥ {threshold:g} m, else 0"
        elif env_id in GATHER_TASKS:
            rule = _gather_rule(env.unwrapped)
        obs_space, act_space = env.observation_space, env.action_space
        assert isinstance(act_space, gymnasium.spaces.Box)
        return TaskInfo(
            env_id=env_id,
            observation_dim=int(gymnasium.spaces.flatdim(obs_space)),
            action_dim=int(act_space.shape[0]),
            action_low=tuple(float(v) for v in act_space.low),
            action_high=tuple(float(v) for v in act_space.high),
            max_episode_steps=gymnasium.spec(env_id.rpartition(":")[2]).max_episode_steps,
            reward=reward,
            reward_rule=rule,
            has_invalid_states=invalid_state not in (_NEVER, _MAZE_NEVER, _ROBOTICS_FACTS[0]),
            invalid_state=invalid_state,
            position=position,
        )
    finally:
        env.close()


def _gather_rule(base: gymnasium.Env) -> str:
    """A gather task's reward rule, with its own catch range and object counts."""
    catch, apples, bombs, bins = (
        getattr(base, name) for name in ("catch_range", "n_apples", "n_bombs", "n_bins")
    )
    return (
        f"+1 for an apple, -1 for a bomb caught within {catch:g} m of the torso (x, y); the "
        f"object is then gone ({apples} apples, {bombs} bombs at reset); observes the robot, "
        f"then {bins} apple and {bins} bomb sensor bins"
    )
