"""The primary comparison: the one pair of methods a suite file declares before its runs
(``[report] primary``, ``polyrl.experiments.suites``), reported first and apart from the
rest.

A report that picks its comparison after the runs (the best baseline by normalized IQM,
say) picks it on the very runs it then reads: the choice favours what these seeds
happened to do. A comparison fixed in the file before any run is not chosen on them, so
its interval means what an interval says. The section gives P(method > against), the
probability that a run of one ends above a run of the other on the same task, on each
task the suite pools and pooled over them (averaged over the tasks, runs resampled within
each: a stratified bootstrap), with 95% CIs, the seeds that reached each task's success
threshold, and whether each interval excludes 0.5. A pair of runs that both failed a
task's threshold, or whose final scores lie within its tolerance, ties, as in the task
sections (``polyrl.reporting.success``), so a task's row is its task section's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from polyrl.envs.catalog import SuccessThreshold
from polyrl.reporting.document import Document
from polyrl.reporting.methods import group_by_method
from polyrl.reporting.outputs import write_csv
from polyrl.reporting.run_records import RunRecord
from polyrl.reporting.secondary_comparisons import (
    ACROSS_TASKS,
    PRIMARY,
    ComparisonInterval,
    side_of_half,
)
from polyrl.reporting.statistics import probability_of_improvement
from polyrl.reporting.success import failed, reached_counts, tolerance
from polyrl.reporting.task_columns import task_columns

HEADING = "Primary comparison (declared in the suite file before the runs)"


def primary_comparison_section(
    doc: Document,
    by_task: dict[str, list[RunRecord]],
    primary: tuple[str, str],
    thresholds: dict[str, SuccessThreshold | None],
    out: Path,
    *,
    final_score: str,
    apart: list[str],
    seed: int = 0,
) -> list[ComparisonInterval]:
    """The section of the primary comparison ``primary`` = (method, against) on the
    compared runs ``by_task`` (the tasks reported apart, ``apart``, already left out), and
    its CSV (primary_comparison.csv). ``final_score`` says what a run's final score is
    ("the mean of the last 3 evaluations").

    Returns:
        its intervals: one per task that has runs of both methods, and the pooled one
        where every task has the same number of runs of each.
    """
    method, against = primary
    doc.heading(HEADING)
    tasks = sorted(by_task)
    apart_text = (
        f" {', '.join(apart)}, the tuning task, is reported apart and is not in it."
        if apart
        else ""
    )
    doc.paragraph(
        f"Declared in the suite file before any run: P({method} > {against}), the "
        f"probability that a run of {method} ends above a run of {against} on the same "
        f"task (0.5: no difference), on the final score ({final_score} of each run), on "
        f"each of the suite's {len(tasks)} pooled task(s) and pooled over them (P averaged "
        "over the tasks, runs resampled within each task: a 95% stratified bootstrap CI). "
        "A pair of runs that both failed the task's success threshold, or whose final "
        "scores lie within its tolerance, counts one half. Every other comparison in this "
        f"report is secondary.{apart_text}"
    )
    rows, intervals, missing = [], [], []
    for task in tasks:
        methods = group_by_method(by_task[task])
        if method not in methods or against not in methods:
            absent = [m for m in primary if m not in methods]
            missing.append(f"{task} (no compared run of {' or '.join(absent)})")
            continue
        x, y = methods[method], methods[against]
        p, low, high = probability_of_improvement(
            [r.final_return for r in x], [r.final_return for r in y], seed,
            failed_x=failed(x, thresholds.get(task)), failed_y=failed(y, thresholds.get(task)),
            tolerance=tolerance(by_task[task]),
        )  # fmt: skip
        reached = [reached_counts(rs, thresholds.get(task)) for rs in (x, y)]
        rows.append([task, len(x), len(y), *(_final(c) for c in reached), p, low, high])
        intervals.append(ComparisonInterval(task, method, against, p, low, high, PRIMARY))
    pooled, why_not = _pooled(by_task, tasks, primary, thresholds, seed)
    if pooled is not None:
        p, low, high = pooled
        rows.append([f"pooled over {len(tasks)} task(s)", "", "", None, None, p, low, high])
        intervals.append(ComparisonInterval(ACROSS_TASKS, method, against, p, low, high, PRIMARY))
    write_csv(
        out / "primary_comparison.csv",
        ["task", "method", "against", "method_seeds", "against_seeds", "method_reached_final",
         "against_reached_final", "p", "ci_low", "ci_high", "ci_excludes_half"],
        [[task, method, against, n_x, n_y, r_x, r_y, p, lo, hi, side_of_half(lo, hi) or "no"]
         for task, n_x, n_y, r_x, r_y, p, lo, hi in rows],
    )  # fmt: skip
    doc.table(
        ["task", f"seeds ({method}, {against})", f"reached: {method}", f"reached: {against}",
         f"P({method} > {against})", "95% CI", "CI excludes 0.5"],
        [[task, f"{n_x}, {n_y}" if n_x != "" else "-", _reached(r_x, n_x), _reached(r_y, n_y),
          f"{p:.2f}", f"[{lo:.2f}, {hi:.2f}]", side_of_half(lo, hi) or "no"]
         for task, n_x, n_y, r_x, r_y, p, lo, hi in rows],
        "primary_comparison.csv",
    )  # fmt: skip
    if missing:
        doc.paragraph("Not compared on: " + "; ".join(missing) + ".")
    doc.paragraph(_verdict(method, against, pooled, why_not, len(tasks)))
    return intervals


def _pooled(
    by_task: dict[str, list[RunRecord]],
    tasks: list[str],
    primary: tuple[str, str],
    thresholds: dict[str, SuccessThreshold | None],
    seed: int,
) -> tuple[tuple[float, float, float] | None, str]:
    """(P, CI low, CI high) pooled over ``tasks`` and "", or None and why not: the
    stratified bootstrap needs each method to have one number of runs on every task.

    The final scores enter as they are, each task with its own tolerance: P is a count of
    pairs within a task, which no rescaling of the task's returns changes."""
    grouped = {task: group_by_method(by_task[task]) for task in tasks}
    for task, methods in grouped.items():
        if any(m not in methods for m in primary):
            return None, f"{task} has no compared run of one of them"
    for m in primary:
        counts = {task: len(methods[m]) for task, methods in grouped.items()}
        if len(set(counts.values())) > 1:
            return None, f"{m} has unequal runs per task ({counts})"
    (x, failed_x), (y, failed_y) = (task_columns(grouped, m, thresholds) for m in primary)
    return probability_of_improvement(
        x, y, seed, failed_x=failed_x, failed_y=failed_y,
        tolerance=np.array([tolerance(by_task[task]) for task in tasks]),
    ), ""  # fmt: skip


def _verdict(
    method: str,
    against: str,
    pooled: tuple[float, float, float] | None,
    why_not: str,
    n_tasks: int,
) -> str:
    """The plain statement of what the pooled interval says."""
    if pooled is None:
        return f"No pooled estimate: {why_not}."
    p, low, high = pooled
    stated = (
        f"Pooled over the {n_tasks} task(s), P({method} > {against}) = {p:.2f}, "
        f"95% CI [{low:.2f}, {high:.2f}]"
    )
    side = side_of_half(low, high)
    if side == "above":
        return (
            f"{stated}: the interval excludes 0.5, above it: a run of {method} ends above a "
            f"run of {against} more often than not, at this budget and on these seeds."
        )
    if side == "below":
        return (
            f"{stated}: the interval excludes 0.5, below it: a run of {method} ends below a "
            f"run of {against} more often than not, at this budget and on these seeds."
        )
    return f"{stated}: the interval holds 0.5, so the runs do not separate {method} from {against}."


def _final(counts: tuple[int, int] | None) -> int | None:
    """The runs that reached the threshold at their final score, None where there is none."""
    return None if counts is None else counts[0]


def _reached(count: int | None, seeds: int | str) -> str:
    return "-" if count is None else f"{count}/{seeds}"
