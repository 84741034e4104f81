"""An SB3 baseline run's trained model, acting through the interface of polyrl's policies.

``train_sb3`` saves the model to the run's model.zip; ``load_sb3_policy`` loads it with
the SB3 class the run's config.json names (``loop.agent``) and wraps it so that it acts
as ``polyrl.agents.policy_file.Policy`` does: ``act``, ``predict``, ``obs_dim``,
``action_dim``, ``env_id``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm

from polyrl.checks import require_choice
from polyrl.envs.flat_observation import flatten_observation
from polyrl.integrations import SB3_MODEL
from polyrl.integrations.sb3_learners import SB3_LEARNERS
from polyrl.integrations.sb3_model_file import load_model
from polyrl.settings import TrainConfig
from polyrl.training.run_dir import RunDirectory


class SB3Policy:
    """A Stable-Baselines3 model acting on flat observations.

    Attributes:
        learner: the run's agent (``sb3-ddpg``, ``sb3-td3``, ``sb3-sac`` or ``sb3-trpo``).
        obs_dim, action_dim: lengths of the flat observation and of the action.
        action_low, action_high: the action box, float32 arrays (action_dim,), env units.
        env_id, env_kwargs: the task, ``gymnasium.make(env_id, **env_kwargs)``, as the
            run's config.json records it.
        wrappers: the run's gymnasium wrappers, in order (``polyrl.envs.wrappers``).
        model: the SB3 model itself.
        path: the model.zip it was loaded from.
    """

    def __init__(
        self,
        model: BaseAlgorithm,
        *,
        learner: str,
        env_id: str,
        path: Path,
        env_kwargs: dict[str, Any] | None = None,
        observation_layout: tuple[tuple[str, int], ...] | None = None,
        wrappers: list[dict[str, Any]] | None = None,
    ) -> None:
        self.model = model
        self.learner = learner
        self.env_id = env_id
        self.env_kwargs: dict[str, Any] = dict(env_kwargs or {})
        self.wrappers: list[dict[str, Any]] = [dict(w) for w in wrappers or []]
        self.path = path
        self.observation_layout = observation_layout
        self.obs_dim = int(np.prod(model.observation_space.shape))
        self.action_dim = int(np.prod(model.action_space.shape))
        self.action_low = np.asarray(model.action_space.low, np.float32).reshape(-1)
        self.action_high = np.asarray(model.action_space.high, np.float32).reshape(-1)

    def act(self, obs: Any) -> np.ndarray:
        """SB3's deterministic actions, float32, inside the action box.

        Args:
            obs: one observation (obs_dim,) or a batch (B, obs_dim); for a task that
                observes a Dict, one Dict observation as the env gives it.

        Returns:
            (action_dim,) for one observation, (B, action_dim) for a batch.
        """
        return self.predict(obs)[0]

    def predict(
        self,
        obs: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """SB3's own ``predict`` on the shapes ``act`` takes: ``(action, None)``; with
        ``deterministic=False``, a sample of the model's policy."""
        if isinstance(obs, Mapping):  # a Dict task's own observation, laid flat as trained
            if self.observation_layout is None:
                raise ValueError(
                    f"this policy (trained on {self.env_id}) takes flat observations of "
                    f"{self.obs_dim} values, not a dict"
                )
            obs = flatten_observation(obs, self.observation_layout)
        x = np.asarray(obs, dtype=np.float32)
        if x.ndim not in (1, 2) or x.shape[-1] != self.obs_dim:
            raise ValueError(
                f"obs must have shape ({self.obs_dim},) or (B, {self.obs_dim}) for this "
                f"policy (trained on {self.env_id}), got shape {x.shape}"
            )
        batch = x if x.ndim == 2 else x[None]
        # SB3 takes observations in the shape of its observation space.
        shaped = batch.reshape(len(batch), *self.model.observation_space.shape)
        actions, _ = self.model.predict(
            shaped, state=state, episode_start=episode_start, deterministic=deterministic
        )
        actions = np.asarray(actions, np.float32).reshape(len(batch), self.action_dim)
        return (actions if x.ndim == 2 else actions[0]), None

    def __repr__(self) -> str:
        return (
            f"SB3Policy({self.learner}, {self.env_id}, obs_dim={self.obs_dim}, "
            f"action_dim={self.action_dim}, path={str(self.path)!r})"
        )


def load_sb3_policy(run_dir: str | os.PathLike) -> SB3Policy:
    """The trained model of the SB3 run in ``run_dir``.

    The model is loaded without unpickling anything from model.zip
    (``polyrl.integrations.sb3_model_file``), so a run directory from anyone is safe to
    load.

    Raises:
        ValueError: where ``run_dir`` has no config.json naming an SB3 agent, no
            model.zip (runs from before SB3 runs saved their model have none), or a
            model.zip that ``sb3_model_file.load_model`` refuses.
    """
    run = RunDirectory(run_dir)
    data = run.read_config()
    loop = data.get("loop", {}) if isinstance(data, dict) else {}
    agent = require_choice("SB3 agent of the run", str(loop.get("agent")), SB3_LEARNERS)
    path = run.file(SB3_MODEL)
    if not path.is_file():
        raise ValueError(
            f"{run.path} is an {agent} run without {SB3_MODEL}: its model was not saved "
            "(SB3 runs save it when training completes)"
        )
    config = TrainConfig.from_dict(data)
    model = load_model(path, config)  # nothing in the file is unpickled
    return SB3Policy(
        model,
        learner=agent,
        env_id=config.loop.env,
        path=path,
        env_kwargs=dict(config.loop.env_kwargs),
        wrappers=config.loop.wrappers,
        observation_layout=run.observation_layout(),
    )
