"""How a strategy declares its parameters: once, as a frozen dataclass of settings.

Each field has its default, its bounds or choices, its unit and one help line. Defaults,
validation, the config files and ``polyrl train --help`` all read this declaration; a
strategy's own code reads its values from the validated instance.

Every value is checked against the field's declared type: a bool accepts only a bool, a
number only a number (an int where a float is declared is fine), a name only a string.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass
from functools import cache
from typing import Any, ClassVar

from polyrl.checks import require_bool, require_choice, require_finite, require_int_at_least


@dataclass(frozen=True)
class Setting:
    """What a parameter's declaration says besides its default."""

    help: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None


def setting(default: Any, help_text: str, **declared: Any) -> Any:
    """A field of a params dataclass: ``default`` and its ``Setting`` (unit, bounds, ...)."""
    if isinstance(default, dict):
        return dataclasses.field(
            default_factory=lambda: dict(default), metadata={"setting": Setting(help_text)}
        )
    return dataclasses.field(default=default, metadata={"setting": Setting(help_text, **declared)})


@dataclass(frozen=True)
class StrategyParams:
    """The base of every strategy's params: checks each value's type and bounds.

    ``trains_a_model`` is True for a strategy that trains a model of its own beside the
    learner (VIME's dynamics model): its runs cost more than the learner's alone, so the
    dry run's estimate times them apart.
    """

    trains_a_model: ClassVar[bool] = False
    # The unit of each axis ``tuning_axes`` reads that is no declared setting (a declared
    # one keeps its declared unit): a figure's axis labels and legend give it.
    tuning_axis_units: ClassVar[dict[str, str]] = {}

    @classmethod
    def tuning_axes(cls, values: dict[str, float]) -> dict[str, float]:
        """The axes a tuning study reads one configuration on: axis name -> its value,
        the last axis the one a figure draws along x.

        ``values`` gives the settings the study varies (parameter name -> its value in
        this configuration). By default each is an axis of its own, as given; a strategy
        whose settings mean more together (a chain's persistence is its length over its
        step) overrides this to read them in its own terms.
        """
        return dict(values)

    def __post_init__(self) -> None:
        hints = _type_hints(type(self))
        for field in dataclasses.fields(self):
            value = _checked(field.name, getattr(self, field.name), hints[field.name], field)
            object.__setattr__(self, field.name, value)


def declared(params_class: type) -> dict[str, Setting]:
    """Parameter name -> its ``Setting``."""
    return {f.name: f.metadata["setting"] for f in dataclasses.fields(params_class)}


def defaults(params_class: type) -> dict[str, Any]:
    """Parameter name -> its default."""
    out = {}
    for f in dataclasses.fields(params_class):
        out[f.name] = f.default_factory() if f.default is dataclasses.MISSING else f.default
    return out


def axis_unit(params_class: type[StrategyParams], axis: str) -> str:
    """The unit of tuning axis ``axis`` of ``params_class`` (``StrategyParams.tuning_axes``):
    the axis's own where it declares one, else the setting's declared unit, else ""."""
    if axis in params_class.tuning_axis_units:
        return params_class.tuning_axis_units[axis]
    setting = declared(params_class).get(axis)
    return setting.unit if setting is not None else ""


def help_line(params_class: type, name: str) -> str:
    """The parameter's help line with its unit and its allowed values."""
    s = declared(params_class)[name]
    text = s.help + (f", in {s.unit}" if s.unit else "")
    if s.choices:
        text += f"; one of {', '.join(s.choices)}"
    elif s.low is not None or s.high is not None:
        text += f"; {_bounds_text(s)}"
    return text


@cache
def _type_hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _checked(name: str, value: Any, hint: Any, field: dataclasses.Field) -> Any:
    s: Setting = field.metadata["setting"]
    args = typing.get_args(hint)
    if type(None) in args:
        if value is None:
            return None
        hint = next(a for a in args if a is not type(None))
    if hint is bool:
        return require_bool(name, value)
    if hint is str:
        if not isinstance(value, str):
            raise ValueError(f"{name} must be a name, got {value!r} ({type(value).__name__})")
        return require_choice(name, value, s.choices) if s.choices else value
    if typing.get_origin(hint) is dict or hint is dict:
        if not isinstance(value, dict):
            raise ValueError(f"{name} must be a table of settings, got {value!r}")
        return dict(value)
    if hint is int:
        if isinstance(value, float) and not value.is_integer():
            raise ValueError(f"{name} must be an integer, got {value!r}")
        low = -(2**63) if s.low is None else int(s.low)
        number = require_int_at_least(name, value, low)
        if s.high is not None and number > s.high:
            raise ValueError(f"{name} must be an integer <= {s.high:g}, got {value!r}")
        return number
    number = require_finite(name, value)
    below = s.low is not None and (number <= s.low if s.low_open else number < s.low)
    above = s.high is not None and (number >= s.high if s.high_open else number > s.high)
    if below or above:
        raise ValueError(f"{name} must be {_bounds_text(s)}, got {value!r}")
    return number


def _bounds_text(s: Setting) -> str:
    if s.high is None:
        return f"{'>' if s.low_open else '>='} {s.low:g}"
    if s.low is None:
        return f"{'<' if s.high_open else '<='} {s.high:g}"
    left, right = "(" if s.low_open else "[", ")" if s.high_open else "]"
    return f"in {left}{s.low:g}, {s.high:g}{right}"
