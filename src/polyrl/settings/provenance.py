"""Where each of a run's settings comes from, and the run's settings as a config file that
says so (``polyrl train --print-config``).

A resolved value comes from the command line (or the given keyword arguments), the config
file, the preset, or the declared default. A value of the ``paper`` preset says more: the
paper's text, the authors' code or our choice, with its note (``presets.PAPER_SOURCES``);
another preset's value says ``preset NAME``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

from polyrl.explore.base import strategy_values
from polyrl.settings.loop import current_loop_names
from polyrl.settings.merge import Sections
from polyrl.settings.presets import PAPER_SOURCES, PRESETS
from polyrl.settings.train_config import TrainConfig

GIVEN = "command line"
FILE = "config file"
DEFAULT = "default"


def preset_source(preset: str, key: str) -> str:
    """The source of preset ``preset``'s value ``key`` (``loop.steps``, ``agent.tau``,
    ``explorer.polyrl.angle_std``): ``SOURCE: note`` for ``paper``, else ``preset NAME``."""
    if preset == "paper" and key in PAPER_SOURCES:
        sourced = PAPER_SOURCES[key]
        return f"{sourced.source}: {sourced.note}"
    return f"preset {preset}"


def config_sources(
    config: TrainConfig,
    preset: str,
    file_values: Sections | None = None,
    given: Sections | None = None,
) -> dict[str, str]:
    """``section.name`` -> where the resolved ``config``'s value comes from, for every
    setting of its three parts; ``preset``, ``file_values`` and ``given`` are the layers
    it was resolved from (``resolve.resolve_config``)."""
    layers = [file_values or {}, given or {}]
    values = PRESETS[preset]
    strategy = config.loop.explorer
    sources: dict[str, str] = {}

    def source(section: str, name: str, in_preset: bool, preset_key: str) -> str:
        for layer, where in zip(reversed(layers), (GIVEN, FILE), strict=True):
            taken = layer.get(section, {})
            if section == "loop":
                taken = current_loop_names(taken)
            elif section == "explorer":
                taken = strategy_values(taken, strategy)
            if name in taken:
                return where
        return preset_source(preset, preset_key) if in_preset else DEFAULT

    for name in _fields(config.loop):
        in_preset = name in current_loop_names(values.get("loop", {}))
        sources[f"loop.{name}"] = source("loop", name, in_preset, f"loop.{name}")
    for name in _fields(config.agent):
        in_preset = name in values.get("agent", {})
        sources[f"agent.{name}"] = source("agent", name, in_preset, f"agent.{name}")
    preset_explorer = strategy_values(values.get("explorer", {}), strategy)
    for name in _fields(config.explorer):
        key = f"explorer.{strategy}.{name}"
        sources[f"explorer.{name}"] = source("explorer", name, name in preset_explorer, key)
    return sources


def config_toml(
    config: TrainConfig,
    preset: str,
    file_values: Sections | None = None,
    given: Sections | None = None,
) -> str:
    """The resolved ``config`` as a config file, each setting's source beside it as a
    comment (``config_sources``). It holds what the run's config.json would hold
    (``TrainConfig.to_dict``: a setting left out there at its default, as an unscaled
    ``reward_scale`` or empty ``env_kwargs``, is left out here too). Read back with
    ``--config`` (over the same preset) it gives the same run: the learner and the
    strategy are the [agent] and [explorer] tables' names, and a setting without a value
    (None) is a comment."""
    sources = config_sources(config, preset, file_values, given)
    lines = [
        f"# The settings of a run of preset {preset!r}, each with its source: the",
        "# command line, the config file, the preset or the default; the paper preset's",
        "# own values say paper (its text), authors' code (where the text is silent) or",
        "# ours (where both are), with the words or the reason.",
    ]
    written = config.to_dict()
    loop = dict(written["loop"])
    wrappers = loop.pop("wrappers", [])
    agent, explorer = loop.pop("agent"), loop.pop("explorer")
    for name, value in loop.items():
        lines.append(_line(name, value, sources[f"loop.{name}"]))
    for section, name in (("agent", agent), ("explorer", explorer)):
        lines += ["", f"[{section}]", _line("name", name, sources[f"loop.{section}"])]
        for key, value in written[section].items():
            lines.append(_line(key, value, sources[f"{section}.{key}"]))
    for wrapper in wrappers:
        lines += ["", "[[wrapper]]", f"name = {_toml(wrapper['name'])}"]
        lines.append(f"kwargs = {_toml(wrapper.get('kwargs', {}))}")
    return "\n".join(lines) + "\n"


def _fields(part: Any) -> list[str]:
    return [f.name for f in dataclasses.fields(part)]


def _line(name: str, value: Any, source: str) -> str:
    if value is None:  # TOML has no null: the setting is left unset
        return f"# {name} is unset  # {source}"
    return f"{name} = {_toml(value)}  # {source}"


def _toml(value: Any) -> str:
    """``value`` as a TOML value (inline tables for dicts)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        items = (f"{json.dumps(str(k))} = {_toml(v)}" for k, v in value.items())
        return "{ " + ", ".join(items) + " }" if value else "{}"
    raise ValueError(f"cannot write {value!r} ({type(value).__name__}) as TOML")
