"""A task as a report names it: the env id, and its env kwargs and wrappers where a run
gives any.

Runs of one env id with different env kwargs (a sparse task's threshold, a maze's layout)
or different wrappers are different tasks: a report that grouped them by the id alone
would compare methods across tasks. So the report groups runs by their label:

    Hopper-v5                                        no kwargs, no wrappers
    polyrl/SparseHopper-v0 {"env_kwargs": {"threshold": 2.0}}

The part after the first space is canonical JSON (keys sorted), so one setting gives one
label wherever it is read; an env id never holds a space, so ``task_env`` reads a label
back into what makes its env.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any


def task_label(
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    wrappers: Sequence[Mapping[str, Any]] | None = None,
) -> str:
    """``env_id`` alone where ``env_kwargs`` and ``wrappers`` are empty, else the id, a
    space and canonical JSON of those given."""
    given: dict[str, Any] = {}
    if env_kwargs:
        given["env_kwargs"] = dict(env_kwargs)
    if wrappers:
        given["wrappers"] = [dict(w) for w in wrappers]
    if not given:
        return env_id
    return f"{env_id} {json.dumps(given, sort_keys=True)}"


def task_env(label: str) -> tuple[str, dict[str, Any], list[dict[str, Any]]]:
    """What ``task_label`` made ``label`` from: (env id, env kwargs, wrappers)."""
    env_id, _, rest = label.partition(" ")
    given = json.loads(rest) if rest else {}
    return env_id, dict(given.get("env_kwargs", {})), list(given.get("wrappers", []))


def config_task(loop_or_explore: Mapping[str, Any]) -> str:
    """The label of a run's task from its config's ``env``, ``env_kwargs`` and ``wrappers``
    (a training run's ``loop`` section, or a pure-exploration run's config)."""
    return task_label(
        str(loop_or_explore["env"]),
        loop_or_explore.get("env_kwargs") or {},
        loop_or_explore.get("wrappers") or [],
    )
