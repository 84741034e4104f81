"""What each learner and strategy accepts, read from their declarations: the names and
defaults that config files, sweep axes, keyword arguments and ``--help`` are checked
against."""

from __future__ import annotations

import dataclasses
from functools import cache
from typing import Any

from polyrl.agents.config import config_for
from polyrl.agents.config import learner_names as jax_learner_names
from polyrl.explore import explorer_names
from polyrl.explore.base import params_class
from polyrl.explore.params import defaults, help_line
from polyrl.settings.learners import settings_learner


def agent_fields(agent: str) -> dict[str, Any]:
    """Field name -> default of learner ``agent``'s config (an external learner: its
    twin's)."""
    return dataclasses.asdict(config_for(settings_learner(agent)))


def explorer_params(explorer: str) -> dict[str, Any]:
    """Parameter name -> default of strategy ``explorer``, from its declaration."""
    return defaults(params_class(explorer))


def explorer_param_help(explorer: str) -> dict[str, str]:
    """Parameter name -> its help line (unit and allowed values included)."""
    cls = params_class(explorer)
    return {name: help_line(cls, name) for name in explorer_params(explorer)}


@cache
def all_agent_fields() -> tuple[str, ...]:
    """Every field any learner's config has, sorted."""
    return tuple(sorted({f for a in jax_learner_names() for f in agent_fields(a)}))


@cache
def all_explorer_params() -> tuple[str, ...]:
    """Every parameter any strategy has, sorted."""
    return tuple(sorted({p for e in explorer_names() for p in explorer_params(e)}))
