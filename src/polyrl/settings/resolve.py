"""From a run's layers of settings to its validated ``TrainConfig``: merged once, its
choices made once, every value validated where it enters.

A preset serves every learner and strategy: its learner values apply where the chosen
learner has the field, its strategy values are given per strategy name. What a config
file or the given values set must exist for the chosen learner and strategy
(``resolve_config``); a sweep's base and axes serve every point of its grid, so there
they apply to the points that can take them (``resolve_sweep_point``). A learner of
another library refuses, by name, what it cannot express where a file or a flag gives it;
a sweep's values it cannot express do not apply to its points.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from polyrl.envs.making import check_env_steps
from polyrl.explore.base import strategy_values
from polyrl.settings.learners import LearnerDeclaration, declaration
from polyrl.settings.loop import LoopConfig
from polyrl.settings.merge import MergedSettings, Sections, merge_layers
from polyrl.settings.schema import agent_fields, explorer_params
from polyrl.settings.train_config import TrainConfig, complete_config, make_loop_config


def resolve_config(
    preset: Sections, file_values: Sections | None = None, given: Sections | None = None
) -> TrainConfig:
    """Preset < file < given, each a dict of the three sections; every value of the file
    and the given ones must apply to the chosen learner and strategy.

    Raises ValueError naming the first bad value, before anything is written.
    """
    config, _ = _resolve(merge_layers(preset, file_values, given), lenient=False)
    return config


def resolve_sweep_point(preset: Sections, values: Sections) -> tuple[TrainConfig, frozenset[str]]:
    """The config of one point of a sweep (its base and axis ``values`` over ``preset``)
    and the keys of ``values`` that do not apply to its learner or strategy
    (``agent.X``, ``explorer.X`` or a loop setting), which were left out."""
    return _resolve(merge_layers(preset, None, values), lenient=True)


def _resolve(merged: MergedSettings, lenient: bool) -> tuple[TrainConfig, frozenset[str]]:
    loop = make_loop_config(merged.loop)  # the run's choices are made here
    learner = declaration(loop.agent)
    unused: set[str] = set()
    refused = sorted(k for k in merged.given_loop if k in learner.refused_loop)
    if refused and lenient:  # the preset's value, as where nothing was given
        unused.update(refused)
        defaults = {f.name: f.default for f in dataclasses.fields(LoopConfig)}
        loop = dataclasses.replace(
            loop, **{k: merged.preset_loop.get(k, defaults[k]) for k in refused}
        )
    agent = _agent_values(merged, learner, lenient, unused)
    explorer = _explorer_values(merged, loop.explorer, lenient, unused)
    if not lenient:
        given_agent = [k for k in merged.agent if k in learner.refused_agent]
        _refuse_inexpressible(learner, refused, given_agent)
    config = complete_config(loop, agent, explorer)
    check_env_steps(config.loop.env, config.loop.env_kwargs, config.loop.wrappers)
    return config, frozenset(unused)


def _agent_values(
    merged: MergedSettings, learner: LearnerDeclaration, lenient: bool, unused: set[str]
) -> dict[str, Any]:
    """The learner's values: the preset's where it has the field, then the given ones."""
    fields = agent_fields(learner.name)
    values = {k: v for k, v in merged.preset_agent.items() if k in fields}
    for key, value in merged.agent.items():
        if lenient and (key not in fields or key in learner.refused_agent):
            unused.add(f"agent.{key}")
            continue
        values[key] = value  # an unknown one is refused by name in build_config
    return values


def _explorer_values(
    merged: MergedSettings, strategy: str, lenient: bool, unused: set[str]
) -> dict[str, Any]:
    """The strategy's values, layer by layer, so that a file's [explorer.NAME] table is
    overridden by a plain value of the layer above it, as every other value is."""
    params = explorer_params(strategy)
    preset, *layers = merged.explorer_layers
    values = {k: v for k, v in strategy_values(preset, strategy).items() if k in params}
    for layer in layers:
        for key, value in strategy_values(layer, strategy).items():
            if lenient and key not in params:
                unused.add(f"explorer.{key}")
                continue
            values[key] = value  # an unknown one is refused by name in make_params
    return values


def _refuse_inexpressible(
    learner: LearnerDeclaration, loop_keys: list[str], agent_keys: list[str]
) -> None:
    """Refuse, by name, the given settings the learner has no name for."""
    bad = [(k, learner.refused_loop[k]) for k in loop_keys]
    bad += [(k, learner.refused_agent[k]) for k in agent_keys]
    if bad:
        listed = "; ".join(f"{k} (--{k.replace('_', '-')}): {why}" for k, why in bad)
        raise ValueError(f"{learner.name} cannot take these settings, drop them: {listed}")
