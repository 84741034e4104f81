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
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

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
class SuccessThreshold:
    """When a run reached a task's goal, read from a return (an episode's, or the mean of
    an evaluation's episodes).

    Attributes:
        value: the threshold.
        strict: True: reached when the return is above ``value`` (a task that pays only on
            success: 0 with no reward, so any reward at all was the goal reached);
            False: reached when the return is at least ``value`` (a threshold given for
            any task, ``polyrl report --success-threshold TASK=VALUE``).
        why: one line saying what the threshold means on its task.
    """

    value: float
    strict: bool
    why: str = ""

    def __post_init__(self) -> None:
        if not math.isfinite(self.value):
            raise ValueError(f"a success threshold must be a finite number, got {self.value!r}")

    def reached(self, returns: Any) -> np.ndarray:
        """Whether each of ``returns`` reached the threshold (nan: no)."""
        r = np.asarray(returns, dtype=np.float64)
        return r > self.value if self.strict else r >= self.value

    def describe(self) -> str:
        """The rule in words, e.g. "return > 0"."""
        return f"return {'>' if self.strict else '≥'} {self.value:g}"


# A task whose every reward is 0 or 1, 1 paid only on success: any return above 0 is the
# goal reached, in one episode, and an evaluation's mean above 0 means one of its episodes
# reached it.
_PAYS_ON_SUCCESS = 0.0


def success_threshold(
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    wrappers: Any = (),
) -> SuccessThreshold | None:
    """The success threshold polyrl knows for ``env_id`` made with ``env_kwargs`` and
    ``wrappers``, without building the task; None where it knows none.

    The sparse locomotion tasks pay 1 on every step on which the torso is at least a
    threshold ahead of its start along x (any ``threshold`` kwarg moves the distance, not
    the rule), the maze and the room 1 on entering the goal,
    gymnasium-robotics' mazes 1 on each step within 0.45 of it (``reward_type="sparse"``,
    as registered; the dense reward is never 0, so it has none): on each, reached is a
    return above 0. A run with wrappers has none, since a wrapper may change what its
    return counts; nor have the gather tasks (-1 for a bomb: no one goal) or the dense tasks.
    """
    if wrappers:
        return None
    kwargs = dict(env_kwargs or {})
    if env_id in SPARSE_TASKS:
        why = "1 on each step past the task's distance: reached when any step was rewarded"
    elif env_id in (MAZE_ID, ROOM_ID):
        why = "1 on entering the goal cell: reached when the goal was entered"
    elif env_id in ROBOTICS_MAZES and kwargs.get("reward_type", "sparse") == "sparse":
        why = "1 on each step within 0.45 of the goal: reached when any step was within it"
    else:
        return None
    return SuccessThreshold(_PAYS_ON_SUCCESS, strict=True, why=why)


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
        success_threshold: when a return reached the task's goal (``success_threshold``),
            None where the task has no one goal.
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
    success_threshold: SuccessThreshold | None = None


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
            success_threshold=success_threshold(env_id),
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
