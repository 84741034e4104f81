"""Which run directories hold the same run: identity by content, not by path.

A run is what its resolved configuration says it is, seed included, so its id is a hash
of config.json's ``config`` (the software versions beside it are left out). A report
given one run twice (a folder copied, a run named directly and again through its sweep)
must count it once:

- same id, same results (metrics.csv equal apart from the timing columns, which
  measure the machine): copies of one run; the first found is kept, the others are
  dropped and listed;
- same id, different results: one configuration and seed gave two outcomes (a run that
  does not reproduce, or files edited by hand). Neither can be preferred, so both are
  kept and flagged.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from polyrl.training.run_dir import result_cells

if TYPE_CHECKING:
    from polyrl.reporting.run_records import RunRecord


def run_id(config: Mapping[str, Any]) -> str:
    """16 hex digits of the SHA-256 of the resolved config (seed included), key order aside."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def results_digest(rows: Sequence[Mapping[str, str]]) -> str:
    """16 hex digits of the SHA-256 of metrics.csv's rows as results
    (``training.run_dir.result_cells``: no timing columns, no later column at its absent
    value)."""
    kept = [result_cells(row) for row in rows]
    text = json.dumps(kept, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


@dataclass(frozen=True)
class DistinctRuns:
    """Runs with their copies dropped.

    Attributes:
        runs: one record per run id (config and seed), the first found, in the order found.
        duplicates: (dropped copy, the run kept in its place), one pair per copy.
        conflicts: groups of paths (2 or more) whose runs share one config and seed but
            differ in results; the first of a group is in ``runs``, the others are not.
    """

    runs: list[RunRecord]
    duplicates: list[tuple[Path, Path]]
    conflicts: list[list[Path]]


def distinct_runs(runs: Sequence[RunRecord]) -> DistinctRuns:
    """Drop copies of one run, and count one config and seed once where its runs differ
    in results: the first found is kept and every result is flagged."""
    kept: list[RunRecord] = []
    duplicates: list[tuple[Path, Path]] = []
    # run id -> results digest -> the record kept for it
    seen: dict[str, dict[str, RunRecord]] = {}
    for r in runs:
        outcomes = seen.setdefault(r.run_id, {})
        first = outcomes.get(r.results)
        if first is not None:
            duplicates.append((r.path, first.path))
            continue
        if not outcomes:  # a seed counts once: later runs that disagree are only flagged
            kept.append(r)
        outcomes[r.results] = r
    conflicts = [
        [r.path for r in outcomes.values()] for outcomes in seen.values() if len(outcomes) > 1
    ]
    return DistinctRuns(runs=kept, duplicates=duplicates, conflicts=conflicts)


def conflict_message(paths: Sequence[Path]) -> str:
    """The one-line flag for runs of one config and seed with different results."""
    return f"same config and seed, different results: {', '.join(str(p) for p in paths)}"
