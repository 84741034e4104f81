"""What a learner is built for, from a task's spaces, and the observations it stores."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from polyrl.agents import AgentSpec


def agent_spec(env: gym.Env) -> AgentSpec:
    """The shapes and action bounds a learner is built for, from ``env``'s spaces."""
    return AgentSpec.from_spaces(env.observation_space, env.action_space)


def flat_obs(obs: Any) -> np.ndarray:
    """An observation as the float32 row (obs_dim,) the learners and buffers store."""
    return np.asarray(obs, dtype=np.float32).reshape(-1)
