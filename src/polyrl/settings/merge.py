"""The one merge of a run's settings: a preset, then a config file, then the given values
(flags, keyword arguments, a sweep point), each overriding the one before.

A layer is three sections, ``loop``, ``agent`` and ``explorer``. Loop values merge key by
key (the env's keyword arguments too), under their current names. The other two cannot be
merged before the run's choices are made: a preset's learner values apply where the chosen
learner has the field, and an [explorer] section's values depend on the chosen strategy
(its ``[explorer.NAME]`` tables). So the merge keeps what the choice needs apart, and
``polyrl.settings.resolve`` finishes it once the choices are made.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from polyrl.settings.loop import current_loop_names

Sections = dict[str, dict[str, Any]]


@dataclass(frozen=True)
class MergedSettings:
    """A run's layers merged.

    Attributes:
        loop: the loop values, preset < file < given.
        preset_loop: the preset's loop values alone.
        given_loop: the loop keys the file or the given values set.
        preset_agent: the preset's learner values (for any learner that has the field).
        agent: the file's and the given learner values, which the chosen learner must take.
        explorer_layers: each layer's [explorer] section, preset first.
    """

    loop: dict[str, Any]
    preset_loop: dict[str, Any]
    given_loop: frozenset[str]
    preset_agent: dict[str, Any]
    agent: dict[str, Any]
    explorer_layers: tuple[dict[str, Any], ...]


def merge_layers(
    preset: Sections, file_values: Sections | None = None, given: Sections | None = None
) -> MergedSettings:
    """The three layers merged (each a dict of the three sections; None: empty)."""
    layers = [preset, file_values or {}, given or {}]
    loop: dict[str, Any] = {}
    for layer in layers:
        values = current_loop_names(layer.get("loop", {}))
        kwargs, before = values.get("env_kwargs"), loop.get("env_kwargs", {})
        loop.update(values)
        if isinstance(kwargs, dict) and isinstance(before, dict):  # merged key by key
            loop["env_kwargs"] = {**before, **kwargs}
    given_loop = {k for layer in layers[1:] for k in current_loop_names(layer.get("loop", {}))}
    agent = {k: v for layer in layers[1:] for k, v in layer.get("agent", {}).items()}
    return MergedSettings(
        loop=loop,
        preset_loop=current_loop_names(preset.get("loop", {})),
        given_loop=frozenset(given_loop),
        preset_agent=dict(preset.get("agent", {})),
        agent=agent,
        explorer_layers=tuple(dict(layer.get("explorer", {})) for layer in layers),
    )
