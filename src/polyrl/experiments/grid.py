"""Expanding a sweep into runs: one validated config and one directory name per point.

An ``sb3-*`` learner is an axis value like any other: its point is validated as the
``TrainConfig`` of an SB3 run (``polyrl.training.external_learners``). The base's and the
axes' settings SB3 has no name for (Algorithm 1's phases, say) do not apply to it, as a
strategy parameter does not apply to a strategy without it; its config.json lists them as
not applied.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from typing import Any

from polyrl.experiments.sweep_file import SweepSpec
from polyrl.explore.base import strategy_values
from polyrl.training.config import (
    LoopConfig,
    TrainConfig,
    agent_fields,
    explorer_params,
    resolve_config,
)
from polyrl.training.environment import check_env
from polyrl.training.external_learners import default_explorer, inexpressible, is_external
from polyrl.training.presets import get_preset

# The axes that name a run first, in this order; the others follow alphabetically.
_LEADING = ("env", "explorer", "agent")


@dataclass(frozen=True)
class RunPoint:
    """One run of a sweep: its directory name, its grid coordinates and its config."""

    name: str
    point: dict[str, Any]  # axis name -> value, only the axes that apply to this run
    config: TrainConfig


def expand(spec: SweepSpec) -> list[RunPoint]:
    """Every run of the grid, validated, in a stable order, without duplicates.

    Raises ValueError for the first point whose config is invalid, naming the point.
    """
    names = list(spec.axes)
    runs: dict[str, RunPoint] = {}
    for values in itertools.product(*(spec.axes[n] for n in names)):
        point = dict(zip(names, values, strict=True))
        sections = {k: dict(v) for k, v in spec.base.items()}
        for axis, value in point.items():
            section, _, key = axis.rpartition(".")
            if section == "env_kwargs":
                kwargs = sections["loop"].get("env_kwargs", {})
                sections["loop"]["env_kwargs"] = {**kwargs, key: value}
            else:
                sections[section or "loop"][key] = value
        loop = {**get_preset(spec.preset)["loop"], **sections["loop"]}
        agent = loop.get("agent", LoopConfig.agent)
        explorer = loop.get("explorer", default_explorer(agent, LoopConfig.explorer))
        applies = _applicable(point, agent, explorer)
        sections["agent"] = {k: v for k, v in sections["agent"].items() if _has_agent(agent, k)}
        sections["explorer"] = {
            k: v
            for k, v in strategy_values(sections["explorer"], explorer).items()
            if _has_param(explorer, k)
        }
        if is_external(agent):  # what SB3 cannot take does not apply to its points
            loop_keys, agent_keys = inexpressible(agent)
            sections["loop"] = {k: v for k, v in sections["loop"].items() if k not in loop_keys}
            sections["agent"] = {k: v for k, v in sections["agent"].items() if k not in agent_keys}
            unused = loop_keys | {f"agent.{k}" for k in agent_keys}
            applies = {k: v for k, v in applies.items() if k not in unused}
        try:
            config = resolve_config(get_preset(spec.preset), sections)
            check_env(config.loop.env, config.loop.env_kwargs)
        except ValueError as err:
            raise ValueError(f"sweep point {point}: {err}") from None
        name = run_name(applies)
        if name not in runs:
            runs[name] = RunPoint(name=name, point=applies, config=config)
    return list(runs.values())


def run_name(point: dict[str, Any]) -> str:
    """A directory name derived from the point: readable, unique and filesystem-safe."""
    lead = [str(point[k]) for k in _LEADING if k in point]
    rest = [
        f"{k.rpartition('.')[2]}={_fmt(v)}"
        for k, v in sorted(point.items())
        if k not in _LEADING and k != "seed"
    ]
    seed = [f"seed={point['seed']}"] if "seed" in point else []
    name = "__".join(lead + rest + seed) or "run"
    return re.sub(r"[^A-Za-z0-9._=+-]+", "_", name)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        return "x".join(_fmt(v) for v in value)
    return str(value)


def _has_agent(agent: str, key: str) -> bool:
    return key in agent_fields(agent)


def _has_param(explorer: str, key: str) -> bool:
    return key in explorer_params(explorer)


def _applicable(point: dict[str, Any], agent: str, explorer: str) -> dict[str, Any]:
    """The point without the axes its learner or strategy does not have."""
    out = {}
    for axis, value in point.items():
        section, _, key = axis.rpartition(".")
        if (section == "agent" and not _has_agent(agent, key)) or (
            section == "explorer" and not _has_param(explorer, key)
        ):
            continue
        out[axis] = value
    return out
