"""Wrappers by name: gymnasium wrappers a run applies to its task, in order, wherever the
task is made (training, evaluation, ``polyrl explore``, ``polyrl evaluate``, policy files,
SB3 runs).

A wrapper is a table of its import path and its keyword arguments, as config.json holds it:

    {"name": "gymnasium.wrappers:TimeLimit", "kwargs": {"max_episode_steps": 100}}

``name`` is ``module:Class`` (or ``module:function``): a callable taking the env as its
first argument and returning the wrapped env. Its keyword arguments are checked against
its signature before anything is made, so a misspelt one is refused with the closest.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import gymnasium

from polyrl.checks import import_module_named, unknown_name_message
from polyrl.envs.kwargs import check_env_kwargs_values

WRAPPER_KEYS = ("name", "kwargs")

Wrapper = dict[str, Any]  # {"name": "module:Class", "kwargs": {...}}


def check_wrapper_values(wrappers: Any) -> list[Wrapper]:
    """``wrappers`` as a list of ``{"name": str, "kwargs": dict}`` of JSON values, refusing
    anything else with what is wrong, naming the wrapper's place in the list."""
    if not isinstance(wrappers, Sequence) or isinstance(wrappers, str | bytes):
        raise ValueError(
            "wrappers must be a list of tables with name = 'module:Class' and kwargs, got "
            f"{wrappers!r}"
        )
    out = []
    for i, table in enumerate(wrappers):
        where = f"wrappers[{i}]"
        if not isinstance(table, Mapping):
            raise ValueError(
                f"{where} must be a table with name = 'module:Class' and kwargs, got {table!r}"
            )
        for key in table:
            if key not in WRAPPER_KEYS:
                raise ValueError(f"{where}: " + unknown_name_message("key", key, WRAPPER_KEYS))
        name = table.get("name")
        module, sep, attribute = name.partition(":") if isinstance(name, str) else ("", "", "")
        if not (sep and module and attribute.isidentifier()):
            raise ValueError(
                f"{where} name must be 'module:Class' (e.g. 'gymnasium.wrappers:TimeLimit'), "
                f"got {name!r}"
            )
        try:
            kwargs = check_env_kwargs_values(table.get("kwargs", {}))
        except ValueError as err:
            raise ValueError(f"{where} ({name}) kwargs: {err}") from None
        out.append({"name": name, "kwargs": kwargs})
    return out


def wrapper_callable(name: str) -> Callable[..., gymnasium.Env]:
    """The callable ``module:Class`` names, importing its module; a ValueError says why
    it cannot be had (no such module, no such name, not callable)."""
    module, _, attribute = name.partition(":")
    imported = import_module_named(f"wrapper {name!r}", module)
    found = getattr(imported, attribute, None)
    if found is None:
        public = [n for n in dir(imported) if not n.startswith("_")]
        raise ValueError(
            f"wrapper {name!r}: " + unknown_name_message(f"name in {module}", attribute, public)
        )
    if not callable(found):
        raise ValueError(f"wrapper {name!r} is a {type(found).__name__}, not a wrapper class")
    return found


def check_wrappers(wrappers: Sequence[Wrapper]) -> None:
    """Refuse a wrapper that cannot be imported or a keyword argument it does not take,
    naming the closest and every one it takes (where its signature says)."""
    for table in check_wrapper_values(wrappers):
        accepted = _keyword_parameters(wrapper_callable(table["name"]))
        if accepted is None:
            continue  # it takes **kwargs: its own code decides
        for key in table["kwargs"]:
            if key not in accepted:
                raise ValueError(
                    f"wrapper {table['name']!r}: "
                    + unknown_name_message("keyword argument", key, accepted)
                )


def apply_wrappers(env: gymnasium.Env, wrappers: Sequence[Wrapper]) -> gymnasium.Env:
    """``env`` wrapped by each of ``wrappers`` in order, the first innermost."""
    for table in wrappers:
        env = wrapper_callable(table["name"])(env, **table["kwargs"])
        if not isinstance(env, gymnasium.Env):
            raise ValueError(
                f"wrapper {table['name']!r} returned a {type(env).__name__}, not a gymnasium env"
            )
    return env


def _keyword_parameters(wrapper: Callable[..., Any]) -> list[str] | None:
    """The names a caller can give ``wrapper`` after the env, None where it takes any."""
    try:
        signature = inspect.signature(wrapper)
    except (TypeError, ValueError):  # a builtin without a signature: it decides
        return None
    params = list(signature.parameters.values())[1:]  # the first is the env
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return [p.name for p in params if p.kind in kinds]
