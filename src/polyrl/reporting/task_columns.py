"""One method's runs over several tasks as the columns an across-task estimate takes: the
stratified bootstrap resamples the runs within each task, so each task is a column of its
runs, in seed order."""

from __future__ import annotations

import numpy as np

from polyrl.envs.catalog import SuccessThreshold
from polyrl.reporting.run_records import RunRecord
from polyrl.reporting.success import failed


def task_columns(
    methods_by_task: dict[str, dict[str, list[RunRecord]]],
    label: str,
    thresholds: dict[str, SuccessThreshold | None],
) -> tuple[np.ndarray, np.ndarray]:
    """Method ``label``'s runs on each task of ``methods_by_task`` (task -> its methods,
    ``group_by_method``), in its order, as two (runs, tasks) arrays, each column sorted by
    seed: their final scores, and True where a run ended short of its task's success
    threshold (``thresholds``; False on a task with none). The method has the same number
    of runs on every task."""
    finals, fails = [], []
    for task, methods in methods_by_task.items():
        runs = sorted(methods[label], key=lambda r: r.seed)
        finals.append(np.array([r.final_return for r in runs]))
        missed = failed(runs, thresholds.get(task))
        fails.append(np.zeros(len(runs), dtype=bool) if missed is None else missed)
    return np.stack(finals, axis=1), np.stack(fails, axis=1)
