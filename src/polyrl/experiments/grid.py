"""Expanding a sweep into runs: one validated config and one directory name per point.

A point's values apply to the runs that can take them (``resolve_sweep_point``): a
strategy parameter does not apply to a strategy without it, and an ``sb3-*`` learner, an
axis value like any other, does not take what SB3 has no name for (Algorithm 1's phases,
say; its config.json lists them as not applied). A point is named by the axes that apply
to it, so a grid over explorer × persistence_length runs the Gaussian baseline once per
seed, not once per persistence length.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass
from typing import Any

from polyrl.experiments.sweep_file import SweepSpec, joint_names
from polyrl.settings import TrainConfig, get_preset, resolve_sweep_point

# The axes that name a run first, in this order; the others follow alphabetically.
_LEADING = ("env", "explorer", "agent")
# The most points a sweep expands to. Each point's config is resolved and validated
# before anything runs, and each becomes a run directory: 100,000 points are about 500
# times the dense suite's 210 runs.
MAX_POINTS = 100_000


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
    size = math.prod(len(spec.axes[n]) for n in names)
    if size > MAX_POINTS:
        axes = " x ".join(f"{len(spec.axes[n])} {n}" for n in names)
        raise ValueError(
            f"the sweep's grid has {size:,} points ({axes}); a sweep takes at most "
            f"{MAX_POINTS:,}: split it into several sweeps or shorten an axis"
        )
    runs: dict[str, RunPoint] = {}
    for values in itertools.product(*(spec.axes[n] for n in names)):
        point = _point(names, values)
        try:
            config, unused = resolve_sweep_point(get_preset(spec.preset), _values(spec, point))
        except ValueError as err:
            raise ValueError(f"sweep point {point}: {err}") from None
        applies = {axis: v for axis, v in point.items() if axis not in unused}
        name = run_name(applies)
        if name not in runs:
            runs[name] = RunPoint(name=name, point=applies, config=config)
    return list(runs.values())


def _point(axes: list[str], values: tuple[Any, ...]) -> dict[str, Any]:
    """Setting -> value for one combination of the axes' values; a joint axis gives each
    of its settings its own entry, so that a point reads as if each were an axis."""
    point: dict[str, Any] = {}
    for axis, value in zip(axes, values, strict=True):
        names = joint_names(axis)
        point.update(zip(names, value, strict=True) if len(names) > 1 else {axis: value})
    return point


def _values(spec: SweepSpec, point: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The sweep's base with the point's axes set: the values the point gives."""
    sections = {k: dict(v) for k, v in spec.base.items()}
    for axis, value in point.items():
        section, _, key = axis.rpartition(".")
        if section == "env_kwargs":
            kwargs = sections["loop"].get("env_kwargs", {})
            sections["loop"]["env_kwargs"] = {**kwargs, key: value}
        else:
            sections[section or "loop"][key] = value
    return sections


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
