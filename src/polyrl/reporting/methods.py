"""Runs of one task grouped into the methods a report compares."""

from __future__ import annotations

from collections import defaultdict

from polyrl.experiments.method_labels import config_settings, method_labels
from polyrl.reporting.run_records import RunRecord


def group_by_method(runs: list[RunRecord]) -> dict[str, list[RunRecord]]:
    """Runs of one task grouped into methods: strategy + learner, plus any setting that
    differs between runs of that pair (a persistence length of a sweep, say); seeds are
    what varies within a method."""
    labels = method_labels([(r.label, r.config) for r in runs])
    # Pair by pair in the order the pairs come, as the methods have always been listed.
    first = {pair: i for i, pair in reversed(list(enumerate(r.label for r in runs)))}
    methods: dict[str, list[RunRecord]] = defaultdict(list)
    for i in sorted(range(len(runs)), key=lambda i: first[runs[i].label]):
        methods[labels[i]].append(runs[i])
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
    return config_settings(run.config)
