"""A whole run's configuration, typed and validated: its loop, its learner's config and
its strategy's parameters."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from polyrl.agents.config import DEFAULT_REWARD_SCALE, LearnerConfig
from polyrl.checks import unknown_name_message
from polyrl.explore.base import make_params
from polyrl.explore.params import StrategyParams
from polyrl.settings.learners import declaration, learner_config
from polyrl.settings.loop import LOOP_FIELDS, LoopConfig, current_loop_names


@dataclass(frozen=True)
class TrainConfig:
    """A whole run.

    Attributes:
        loop: the loop's settings, its choices made (``polyrl.settings.choice``).
        agent: the learner's config dataclass (an external learner: its own settings
            where it declares them, else its twin's), e.g.
            ``polyrl.agents.DDPGConfig``.
        explorer: the strategy's validated parameters, e.g.
            ``polyrl.explore.noise.GaussianParams``.
    """

    loop: LoopConfig
    agent: LearnerConfig
    explorer: StrategyParams

    @property
    def family(self) -> str:
        """``jax`` (polyrl's own learner) or the other library's (``sb3``)."""
        return self.loop.family

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data; ``from_dict`` inverts it."""
        agent = dataclasses.asdict(self.agent)
        agent = {k: list(v) if isinstance(v, tuple) else v for k, v in agent.items()}
        if agent["reward_scale"] == DEFAULT_REWARD_SCALE:
            # An unscaled learner keeps the config.json it had before reward_scale existed,
            # so that those runs resume and compare equal to it.
            del agent["reward_scale"]
        loop = dataclasses.asdict(self.loop)
        if not loop["env_kwargs"]:
            # A run with none keeps the config.json it had before env_kwargs existed, so
            # that those runs resume and compare equal to it.
            del loop["env_kwargs"]
        if not loop["wrappers"]:  # likewise a run without wrappers
            del loop["wrappers"]
        if not loop["capture_video"] and loop["video_every"] == 1:
            # Likewise a run that films nothing, with the config.json of before filming.
            del loop["capture_video"], loop["video_every"]
        return {"loop": loop, "agent": agent, "explorer": dataclasses.asdict(self.explorer)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """Rebuild and revalidate a config written by ``to_dict`` (a run's config.json, a
        sweep manifest's entry)."""
        return build_config(data.get("loop", {}), data.get("agent", {}), data.get("explorer", {}))


def build_config(
    loop: dict[str, Any], agent: dict[str, Any], explorer: dict[str, Any]
) -> TrainConfig:
    """A validated ``TrainConfig`` from the three parts' values (missing ones: defaults).

    Raises ValueError naming the bad value, its allowed range and, for unknown names, the
    closest valid ones.
    """
    return complete_config(make_loop_config(loop), agent, explorer)


def make_loop_config(values: dict[str, Any]) -> LoopConfig:
    """The ``LoopConfig`` of ``values`` (old names read as their current ones), its
    choices made; an unknown key is refused with the closest names."""
    values = current_loop_names(values)
    for key in values:
        if key not in LOOP_FIELDS:
            raise ValueError(unknown_name_message("loop setting", key, LOOP_FIELDS))
    return LoopConfig(**values)


def complete_config(
    loop: LoopConfig, agent: dict[str, Any], explorer: dict[str, Any]
) -> TrainConfig:
    """The run of ``loop`` with its learner's and its strategy's values, validated, and
    refused where its learner cannot run it (``LearnerDeclaration.check``)."""
    learner = declaration(loop.agent)
    agent_config = learner_config(learner.name, **agent)
    if learner.check is not None:
        learner.check(loop, agent_config)
    params = make_params(loop.explorer, **explorer)
    return TrainConfig(loop=loop, agent=agent_config, explorer=params)
