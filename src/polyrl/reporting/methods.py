"""Runs of one task grouped into the methods a report compares."""

from __future__ import annotations

from collections import defaultdict

from polyrl.reporting.run_records import RunRecord


def group_by_method(runs: list[RunRecord]) -> dict[str, list[RunRecord]]:
    """Runs of one task grouped into methods: strategy + learner, plus any setting that
    differs between runs of that pair (a persistence length of a sweep, say); seeds are
    what varies within a method."""
    pairs: dict[str, list[RunRecord]] = defaultdict(list)
    for r in runs:
        pairs[r.label].append(r)
    methods: dict[str, list[RunRecord]] = defaultdict(list)
    for label, rs in pairs.items():
        settings = [setting_items(r) for r in rs]
        varying = _telling_keys(
            settings,
            sorted(
                k for k in set().union(*settings) if len({repr(s.get(k)) for s in settings}) > 1
            ),
        )
        for r, s in zip(rs, settings, strict=True):
            extra = ", ".join(f"{k.rpartition('.')[2]}={s.get(k)}" for k in varying)
            methods[f"{label} ({extra})" if extra else label].append(r)
    return dict(methods)


def is_polyrl(run: RunRecord) -> bool:
    """Whether the run's method is a form of PolyRL: either strategy, or the warm-up
    strategy with a PolyRL chain (the later paper's SAC-PolyRL)."""
    if run.explorer.startswith("polyrl"):
        return True
    inner = run.config.get("explorer", {}).get("strategy", "")
    return run.explorer == "warmup" and str(inner).startswith("polyrl")


# Strategies besides PolyRL's forms that a report sets against the baselines: exploration
# methods of their own that the seed paper compares with (VIME, its named baseline).
STUDIED_STRATEGIES = ("vime",)


def is_studied(run: RunRecord) -> bool:
    """Whether a report compares the run's method against the baselines: a form of
    PolyRL (``is_polyrl``) or another exploration method under study (VIME)."""
    return is_polyrl(run) or run.explorer in STUDIED_STRATEGIES


def setting_items(run: RunRecord) -> dict[str, object]:
    """Every setting of a run but its seed, as flat ``section.key`` entries (the
    ``env_kwargs`` one per keyword: ``loop.env_kwargs.NAME``)."""
    out = {}
    for section, values in run.config.items():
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
