"""The ``--wrapper MODULE:CLASS`` and ``--wrapper-kwargs KEY=VALUE ...`` options of the
commands that make a task: wrappers applied in the order given, each ``--wrapper-kwargs``
going to the ``--wrapper`` before it.

    --wrapper gymnasium.wrappers:TimeLimit --wrapper-kwargs max_episode_steps=100
"""

from __future__ import annotations

import argparse
from typing import Any

from polyrl.envs.kwargs import parse_env_kwarg

WRAPPER_HELP = (
    "a gymnasium wrapper applied to the task, MODULE:CLASS (e.g. "
    "gymnasium.wrappers:TimeLimit); repeatable, applied in the order given"
)
KWARGS_HELP = (
    "keyword arguments of the --wrapper before it, each VALUE a TOML literal: 0.5, true, "
    "'text' (quoted), [1, 2]"
)


class WrapperName(argparse.Action):
    """``--wrapper MODULE:CLASS``: one more wrapper, with no keyword arguments yet."""

    def __call__(self, parser: Any, namespace: Any, values: Any, option: Any = None) -> None:
        wrappers = list(getattr(namespace, self.dest, None) or [])
        setattr(namespace, self.dest, [*wrappers, {"name": values, "kwargs": {}}])


class WrapperKwargs(argparse.Action):
    """``--wrapper-kwargs KEY=VALUE ...``: keyword arguments of the last ``--wrapper``; one
    before any ``--wrapper``, a bad item or a key given twice is an argument error (exit 2,
    nothing run)."""

    def __call__(self, parser: Any, namespace: Any, values: Any, option: Any = None) -> None:
        wrappers = [dict(w) for w in getattr(namespace, self.dest, None) or []]
        if not wrappers:
            raise argparse.ArgumentError(self, "give --wrapper MODULE:CLASS before its kwargs")
        last = wrappers[-1]
        kwargs = dict(last["kwargs"])
        for item in values:
            try:
                key, value = parse_env_kwarg(item)
            except ValueError as err:
                raise argparse.ArgumentError(self, str(err).replace("env kwarg", "kwarg")) from None
            if key in kwargs:
                raise argparse.ArgumentError(self, f"kwarg {key!r} of {last['name']} given twice")
            kwargs[key] = value
        last["kwargs"] = kwargs
        setattr(namespace, self.dest, wrappers)


def add_wrappers(group: Any, dest: str, default: Any) -> None:
    """Add ``--wrapper`` and ``--wrapper-kwargs`` to ``group``, their list stored at
    ``dest`` as ``[{"name": ..., "kwargs": {...}}, ...]`` (``polyrl.envs.wrappers``)."""
    group.add_argument(
        "--wrapper", dest=dest, action=WrapperName, default=default, metavar="MODULE:CLASS",
        help=WRAPPER_HELP,
    )  # fmt: skip
    group.add_argument(
        "--wrapper-kwargs", dest=dest, nargs="+", action=WrapperKwargs, default=default,
        metavar="KEY=VALUE", help=KWARGS_HELP,
    )  # fmt: skip
