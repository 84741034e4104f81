"""Dict observations as one flat vector, so that goal-conditioned tasks train as any Box
task does.

A goal-conditioned task (gymnasium-robotics' mazes, say) observes a Dict of Boxes:
``observation``, ``achieved_goal``, ``desired_goal``. polyrl's learners take one flat
float vector, so ``make_env`` wraps such a task in ``FlatDictObservation``, gymnasium's
``FlattenObservation``: the parts laid end to end in the Dict space's own key order
(gymnasium sorts the keys of a Dict built from a plain dict: achieved_goal,
desired_goal, observation), each part raveled. The layout, (key, size) in that order, is
recorded in config.json and in policy files, so that a loaded policy takes the env's own
Dict observations (``flatten_observation``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

Layout = tuple[tuple[str, int], ...]  # (key, size) of each part, in the flat vector's order


class FlatDictObservation(gym.wrappers.FlattenObservation):
    """A task whose observations are a Dict of Boxes, observed as one flat Box.

    Attributes:
        layout: (key, size) of each part, in the flat vector's order.
    """

    def __init__(self, env: gym.Env) -> None:
        space = env.observation_space
        assert isinstance(space, gym.spaces.Dict)
        others = {k: type(s).__name__ for k, s in space.spaces.items()}
        others = {k: v for k, v in others.items() if v != "Box"}
        if others:
            env.close()
            raise ValueError(
                f"env {env.spec.id if env.spec else env!r} observes a Dict whose parts "
                f"{', '.join(f'{k} ({v})' for k, v in others.items())} are not Boxes; "
                "polyrl flattens Dicts of Boxes only"
            )
        super().__init__(env)
        self.layout: Layout = tuple(
            (str(k), int(np.prod(s.shape))) for k, s in space.spaces.items()
        )


def flatten_dict_observations(env: gym.Env) -> gym.Env:
    """``env`` observed flat where it observes a Dict (``FlatDictObservation``), else
    ``env`` itself."""
    if isinstance(env.observation_space, gym.spaces.Dict):
        return FlatDictObservation(env)
    return env


def observation_layout(env: gym.Env) -> Layout | None:
    """The layout of ``env``'s flattened Dict observations, None where they were not
    flattened (a Box task)."""
    while isinstance(env, gym.Wrapper):
        if isinstance(env, FlatDictObservation):
            return env.layout
        env = env.env
    return None


def flatten_observation(obs: Mapping[str, Any], layout: Sequence[Sequence[Any]]) -> np.ndarray:
    """A Dict observation laid out flat as ``layout`` says, float32 (sum of sizes,);
    refused (ValueError) where a part is missing or of another size."""
    parts = []
    for key, size in layout:
        if key not in obs:
            keys = ", ".join(str(k) for k, _ in layout)
            raise ValueError(f"the observation has no {key!r}; this policy takes {keys}")
        part = np.ravel(np.asarray(obs[key], dtype=np.float32))
        if part.size != size:
            raise ValueError(f"observation part {key!r} has {part.size} values, not {size}")
        parts.append(part)
    return np.concatenate(parts)
