"""The sweep file: a TOML description of a grid of training runs.

    preset = "fast"                       # optional: paper, polyrl or fast (default paper,
                                          # as for polyrl train: settings.DEFAULT_PRESET)

    [base]                                # optional: as a `polyrl train --config` file
    steps = 20000
    [base.agent]
    batch_size = 64
    [base.explorer.pink]                  # one strategy's own values, beside the others'
    sigma = 0.3
    [[base.wrapper]]                      # a gymnasium wrapper of every run's task
    name = "gymnasium.wrappers:TimeLimit"
    kwargs = { max_episode_steps = 500 }

    [grid]                                # the axes; every combination is one run
    env = ["Hopper-v5", "Swimmer-v5"]
    explorer = ["polyrl", "gaussian"]
    agent = ["ddpg"]
    seed = { start = 0, stop = 5 }        # a list, or a range: stop excluded, step >= 1
    "explorer.persistence_length" = [0.04, 0.08]
    "agent.actor_lr" = [1e-3, 1e-4]
    "env_kwargs.threshold" = [0.5, 1.0]   # a keyword argument of the task
    eval_every = [5000]                   # any loop setting
    "explorer.persistence_length, explorer.step_size" = [[0.08, 0.004], [0.32, 0.016]]
                                          # a joint axis: settings that move together

    [track]                               # optional: every run in W&B (polyrl[track]),
    project = "polyrl"                    # grouped under the file's name unless given

An axis is a loop setting (``env``, ``explorer``, ``agent``, ``seed``, ``steps``, ...) or a
dotted ``agent.FIELD`` / ``explorer.PARAM`` / ``env_kwargs.KEY``; the task's keyword
arguments shared by every run sit in a ``[base.env_kwargs]`` table. Strategy parameters
apply to the strategies that have them: a grid over explorer × persistence_length runs
the Gaussian baseline once per seed, not once per persistence length. A joint axis names
several settings, comma-separated, and lists their values together, one list per point:
it spans what no product of single axes does, such as the chain's persistence Lp / b0 and
its step b0 varied apart from each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from polyrl.checks import unknown_name_message
from polyrl.integrations.wandb_tracking import Tracking
from polyrl.settings import DEFAULT_PRESET, LOOP_FIELDS, PRESETS, split_sections
from polyrl.settings.schema import all_agent_fields, all_explorer_params
from polyrl.settings.toml_file import read_toml

TOP_KEYS = ("preset", "base", "grid", "track")


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file."""

    path: Path
    preset: str
    base: dict[str, dict[str, Any]]  # sections loop / agent / explorer
    axes: dict[str, list[Any]] = field(default_factory=dict)  # axis name -> values
    track: dict[str, Any] | None = None  # the [track] table: W&B tracking of every run


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file; every problem is a ValueError that names it."""
    path = Path(path)
    return parse_sweep(read_toml(path, "sweep file"), path, f"sweep file {str(path)!r}")


def parse_sweep(data: dict[str, Any], path: Path, where: str) -> SweepSpec:
    """Check a sweep's parsed TOML ``data`` (read from ``path``); ``where`` names it in
    every error, which is a ValueError."""
    preset, base = parse_preset_and_base(data, TOP_KEYS, where)
    grid = data.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise ValueError(f"{where}: the [grid] table is missing or empty; give at least one axis")
    axes = {name: _axis_values(name, values, where) for name, values in grid.items()}
    named: dict[str, str] = {}  # setting -> the axis that sets it
    for name, values in axes.items():
        _check_joint_values(name, values, where)
        for part in joint_names(name):
            check_axis_name(part, where)
            if part in named:
                raise ValueError(f"{where}: axes {named[part]!r} and {name!r} both set {part!r}")
            named[part] = name
    track = data.get("track")
    if track is not None:
        Tracking.from_table(track, where)  # checked here, before anything runs
    return SweepSpec(path=path, preset=preset, base=base, axes=axes, track=track)


def parse_preset_and_base(
    data: dict[str, Any], top_keys: tuple[str, ...], where: str
) -> tuple[str, dict[str, dict[str, Any]]]:
    """A grid file's top-level keys checked against ``top_keys``, and its preset and
    [base] sections (loop / agent / explorer): what sweep and tune files share."""
    for key in data:
        if key not in top_keys:
            raise ValueError(f"{where}: " + unknown_name_message("top-level key", key, top_keys))
    preset = data.get("preset", DEFAULT_PRESET)
    if preset not in PRESETS:
        raise ValueError(f"{where}: " + unknown_name_message("preset", str(preset), PRESETS))
    base = data.get("base", {})
    if not isinstance(base, dict):
        raise ValueError(f"{where}: [base] must be a table, got {base!r}")
    return preset, split_sections(base, f"{where} [base]")


def valid_axis_names() -> list[str]:
    """Every name an axis may have."""
    agents = [f"agent.{f}" for f in all_agent_fields()]
    params = [f"explorer.{p}" for p in all_explorer_params()]
    return [*LOOP_FIELDS, *agents, *params, "env_kwargs.KEY"]


def check_axis_name(name: str, where: str) -> None:
    section, _, key = name.partition(".")
    if section == "env_kwargs" and key.isidentifier():
        return  # any keyword the task takes; checked against the task's when expanded
    if name not in valid_axis_names():
        raise ValueError(f"{where}: " + unknown_name_message("grid axis", name, valid_axis_names()))


def joint_names(axis: str) -> list[str]:
    """The settings an axis sets: one, or several for a joint axis (``"a.x, a.y"``)."""
    return [name.strip() for name in axis.split(",")]


def _check_joint_values(axis: str, values: list[Any], where: str) -> None:
    """A joint axis's values are lists with one value per setting it names."""
    names = joint_names(axis)
    if len(names) == 1:
        return
    if len(set(names)) != len(names):
        raise ValueError(f"{where}: joint axis {axis!r} names a setting twice")
    for value in values:
        if not isinstance(value, list) or len(value) != len(names):
            raise ValueError(
                f"{where}: joint axis {axis!r} sets {len(names)} settings, so each of its "
                f"values is a list of {len(names)} values, got {value!r}"
            )


def _axis_values(name: str, values: Any, where: str) -> list[Any]:
    if isinstance(values, dict):
        values = _range_values(name, values, where)
    elif not isinstance(values, list):
        values = [values]
    if not values:
        raise ValueError(f"{where}: axis {name!r} is empty, so the grid has no runs")
    return values


def _range_values(name: str, table: dict[str, Any], where: str) -> list[int]:
    """start, start + step, ... below stop: a counting-up range of integers, step >= 1."""
    if set(table) - {"start", "stop", "step"} or "stop" not in table:
        raise ValueError(
            f"{where}: axis {name!r} as a table must be a range "
            f"{{ start = A, stop = B, step = C }} (stop required), got {table!r}"
        )
    start, stop, step = table.get("start", 0), table["stop"], table.get("step", 1)
    # TOML booleans are Python bools, which range() would take as 0 and 1.
    for key, value in (("start", start), ("stop", stop), ("step", step)):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(
                f"{where}: range of axis {name!r} needs integers, got {key} = {value!r}"
            )
    if step < 1:
        raise ValueError(f"{where}: range of axis {name!r} needs step >= 1, got step = {step}")
    if stop <= start:
        raise ValueError(
            f"{where}: range of axis {name!r} is empty: stop = {stop} must be > start = "
            f"{start} (stop is excluded)"
        )
    return list(range(start, stop, step))
