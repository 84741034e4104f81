"""What each learner and strategy accepts, read from their declarations: the names and
defaults that config files, sweep axes, keyword arguments and ``--help`` are checked
against."""

from __future__ import annotations

import dataclasses
from functools import cache
from typing import Any

from polyrl.agents.config import SETTING_HELP
from polyrl.explore import explorer_names
from polyrl.explore.base import params_class
from polyrl.explore.params import defaults, help_line
from polyrl.settings.learners import declaration, learner_config, learner_names


def described_field(default: Any, help_text: str) -> Any:
    """A setting's dataclass field with its help line in its metadata, where the command
    line's ``--help`` and ``agent_setting_help`` read it (a loop setting, an external
    learner's own)."""
    return dataclasses.field(default=default, metadata={"help": help_text})


def agent_fields(agent: str) -> dict[str, Any]:
    """Field name -> default of learner ``agent``'s config (an external learner: its own
    settings where it declares them, else its twin's)."""
    return dataclasses.asdict(learner_config(agent))


def agent_setting_help(name: str) -> str:
    """The help line of learner setting ``name``: polyrl's learners' shared line, else the
    line an external learner's own settings give it."""
    if name in SETTING_HELP:
        return SETTING_HELP[name]
    for agent in learner_names():
        settings = declaration(agent).settings
        fields = {} if settings is None else {f.name: f for f in dataclasses.fields(settings)}
        if name in fields:
            return fields[name].metadata["help"]
    raise ValueError(f"no learner has a setting named {name!r}")


def explorer_params(explorer: str) -> dict[str, Any]:
    """Parameter name -> default of strategy ``explorer``, from its declaration."""
    return defaults(params_class(explorer))


def explorer_param_help(explorer: str) -> dict[str, str]:
    """Parameter name -> its help line (unit and allowed values included)."""
    cls = params_class(explorer)
    return {name: help_line(cls, name) for name in explorer_params(explorer)}


@cache
def all_agent_fields() -> tuple[str, ...]:
    """Every field any learner's config has (an external learner's own included), sorted."""
    return tuple(sorted({f for a in learner_names() for f in agent_fields(a)}))


@cache
def all_explorer_params() -> tuple[str, ...]:
    """Every parameter any strategy has, sorted."""
    return tuple(sorted({p for e in explorer_names() for p in explorer_params(e)}))
