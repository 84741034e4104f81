"""The names a report gives the methods of one task's runs: strategy + learner, with the
settings that tell runs of that pair apart.

It lives below the reporting layer so that a suite file can name its methods (its
``[report] primary``) the way the report of its runs will, before any run exists.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any


def method_labels(runs: list[tuple[str, dict[str, Any]]]) -> list[str]:
    """The method label of each of ``runs`` of one task, each given as (its strategy +
    learner, ``RunRecord.label``; its resolved config, config.json's sections): the pair,
    with the settings that differ between runs of that pair where any do. A report groups
    runs into methods by it (``polyrl.reporting.methods``) and a suite names its methods
    with it before a run exists (``polyrl.experiments.suites``)."""
    pairs: dict[str, list[int]] = defaultdict(list)
    for i, (pair, _) in enumerate(runs):
        pairs[pair].append(i)
    labels = [""] * len(runs)
    for pair, indices in pairs.items():
        settings = [config_settings(runs[i][1]) for i in indices]
        varying = _telling_keys(
            settings,
            sorted(
                k for k in set().union(*settings) if len({repr(s.get(k)) for s in settings}) > 1
            ),
        )
        for i, s in zip(indices, settings, strict=True):
            extra = ", ".join(f"{k.rpartition('.')[2]}={s.get(k)}" for k in varying)
            labels[i] = f"{pair} ({extra})" if extra else pair
    return labels


def config_settings(config: dict[str, Any]) -> dict[str, object]:
    """Every setting of a resolved config (config.json's sections) but its seed, as flat
    ``section.key`` entries (the ``env_kwargs`` one per keyword: ``loop.env_kwargs.NAME``)."""
    out = {}
    for section, values in config.items():
        if not isinstance(values, dict):
            continue
        for k, v in values.items():
            if (section, k) == ("loop", "env_kwargs"):  # each kwarg its own setting
                out.update({f"{section}.{k}.{name}": x for name, x in v.items()})
            elif (section, k) != ("loop", "seed"):
                out[f"{section}.{k}"] = v
    return out


def _telling_keys(settings: list[dict[str, object]], varying: list[str]) -> list[str]:
    """The varying settings that name the methods apart: one that varies only with the
    others (a warm-up's parameter table that goes with its strategy, say) adds nothing
    to a label and is dropped; tables go first, so that a plain value names the method."""

    def groups(keys: list[str]) -> int:
        return len({tuple(repr(s.get(k)) for k in keys) for s in settings})

    keys = list(varying)
    for key in sorted(varying, key=lambda k: (not isinstance(settings[0].get(k), dict), k)):
        rest = [k for k in keys if k != key]
        if rest and groups(rest) == groups(keys):
            keys = rest
    return keys
