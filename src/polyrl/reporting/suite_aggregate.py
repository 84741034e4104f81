"""Across the tasks of a suite: normalized scores, their aggregates and performance profiles.

Returns of different tasks are on different scales, so each task's final returns are
min-max normalized over every run of every method on that task: 0 is the worst run's final
return, 1 the best one's. A task where every run ended at the same return (a sparse task
no method solved) normalizes to 0 for all and separates nothing. The aggregates are
rliable's: IQM, median, mean and optimality gap with 95% stratified bootstrap CIs (runs
resampled within each task), the performance profile (the fraction of runs above each
normalized score), and the probability of improvement averaged over tasks. Every method
needs the same number of runs on every task for the stratified bootstrap; a method that
lacks a task, or has fewer runs, is left out, and the report says which.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.lines
import matplotlib.patches

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from polyrl.envs.catalog import SuccessThreshold
from polyrl.reporting.document import Document
from polyrl.reporting.estimators import iqm, pair_counts
from polyrl.reporting.method_names import display_name
from polyrl.reporting.methods import group_by_method, is_polyrl
from polyrl.reporting.outputs import save, write_csv
from polyrl.reporting.run_records import RunRecord
from polyrl.reporting.secondary_comparisons import (
    ACROSS_TASKS,
    ComparisonInterval,
    comparison_role,
)
from polyrl.reporting.statistics import (
    BOOTSTRAP_REPS,
    interval_estimates,
    probability_of_improvement,
)
from polyrl.reporting.style import method_styles
from polyrl.reporting.success import RELATIVE_TOLERANCE, marked_p
from polyrl.reporting.task_columns import task_columns

THRESHOLDS = np.linspace(0.0, 1.0, 101)  # normalized scores of the performance profile
# How ``normalized_scores`` normalizes, as the figures write it under their titles.
NORMALIZATION = (
    "score = (final return - task's lowest) / (task's highest - lowest), over every run on the task"
)
METRICS = ("IQM", "median", "mean", "optimality gap")


def normalized_scores(
    by_task: dict[str, list[RunRecord]],
) -> tuple[dict[str, np.ndarray], dict[str, tuple[float, float]], list[str], list[str]]:
    """Each method's min-max normalized final returns, shape (runs, tasks).

    Returns:
        scores: method -> (n_runs, n_tasks) array, tasks in sorted order, each column
            sorted by seed;
        ranges: task -> (lowest, highest) final return over every run on it;
        tasks: the task order of the columns;
        left_out: "method: why" for each method without the same runs on every task.
    """
    tasks = sorted(by_task)
    ranges, per_method = {}, {}
    for task in tasks:
        finals = [r.final_return for r in by_task[task]]
        ranges[task] = (min(finals), max(finals))
        for label, runs in group_by_method(by_task[task]).items():
            per_method.setdefault(label, {})[task] = sorted(runs, key=lambda r: r.seed)
    counts = {
        label: {t: len(rs) for t, rs in per_task.items()} for label, per_task in per_method.items()
    }
    n_runs = min(min(c.values()) for c in counts.values())
    scores, left_out = {}, []
    for label, per_task in sorted(per_method.items()):
        if set(per_task) != set(tasks):
            missing = ", ".join(t for t in tasks if t not in per_task)
            left_out.append(f"{label}: no runs on {missing}")
            continue
        if len(set(counts[label].values())) > 1 or counts[label][tasks[0]] != n_runs:
            left_out.append(f"{label}: runs per task {counts[label]}, not {n_runs} on each")
            continue
        columns = []
        for task in tasks:
            low, high = ranges[task]
            finals = np.array([r.final_return for r in per_task[task]])
            columns.append((finals - low) / (high - low) if high > low else np.zeros_like(finals))
        scores[label] = np.stack(columns, axis=1)
    return scores, ranges, tasks, left_out


def suite_aggregate_section(
    doc: Document,
    by_task: dict[str, list[RunRecord]],
    out: Path,
    seed: int = 0,
    thresholds: dict[str, SuccessThreshold | None] | None = None,
    primary: tuple[str, str] | None = None,
) -> tuple[dict[str, tuple[float, float, float]], list[ComparisonInterval]]:
    """The across-tasks section of a report of several tasks: the normalized-score table,
    the interval-estimate and performance-profile figures, and each PolyRL method's
    probability of improvement over the best baseline (on a task with a success threshold,
    ``thresholds``, a pair of runs that both failed it ties); their CSVs into ``out``.
    ``primary``, the suite's declared pair, marks its row primary where the best baseline
    makes that pair; every other is secondary.

    Returns:
        PolyRL method -> (P(method > best baseline), CI low, CI high), empty when there is
        no PolyRL method or no baseline; and each interval the section gives.
    """
    scores, ranges, tasks, left_out = normalized_scores(by_task)
    if len(tasks) < 2 or not scores:
        return {}, []
    _introduction(doc, ranges, left_out, out)
    point, ci = interval_estimates(scores, _summary, seed)
    # rliable's create_performance_profile draws from numpy's global random state unseeded;
    # the same profile through interval_estimates takes this report's seed.
    profiles, profile_cis = interval_estimates(scores, _profile, seed)
    methods = sorted(scores, key=lambda m: -point[m][0])
    _aggregate_table(doc, scores, point, ci, methods, out)
    colours = {m: s["color"] for m, s in method_styles(list(scores)).items()}
    _interval_figure(doc, point, ci, methods, colours, out, len(tasks))
    _profile_figure(doc, profiles, profile_cis, methods, colours, out, len(tasks))
    failures = _failures(by_task, scores, tasks, thresholds or {})
    return _against_best_baseline(doc, by_task, scores, failures, point, out, seed, primary)


def _failures(
    by_task: dict[str, list[RunRecord]],
    scores: dict[str, np.ndarray],
    tasks: list[str],
    thresholds: dict[str, SuccessThreshold | None],
) -> dict[str, np.ndarray]:
    """Method -> (runs, tasks) booleans, shaped and ordered as its ``scores`` (each column
    by seed): True where the run ended short of its task's success threshold; False on a
    task with none."""
    grouped = {task: group_by_method(by_task[task]) for task in tasks}
    return {label: task_columns(grouped, label, thresholds)[1] for label in scores}


def _introduction(
    doc: Document, ranges: dict[str, tuple[float, float]], left_out: list[str], out: Path
) -> None:
    """The section's heading, how the scores are normalized (normalization.csv: each
    task's range), and which tasks separate nothing and which methods are left out."""
    doc.heading("Across the tasks")
    doc.paragraph(
        f"Final returns of the {len(ranges)} tasks, each min-max normalized over every run "
        "on it (0: the lowest final return of any run, 1: the highest), then aggregated over "
        "runs and tasks with rliable: 95% stratified bootstrap CIs "
        f"({BOOTSTRAP_REPS} resamples, runs resampled within each task)."
    )
    write_csv(
        out / "normalization.csv",
        ["task", "lowest_final_return", "highest_final_return"],
        [[t, lo, hi] for t, (lo, hi) in ranges.items()],
    )
    flat = [t for t, (lo, hi) in ranges.items() if hi <= lo]
    if flat:
        doc.paragraph(
            "Every run ended at the same return on " + ", ".join(flat) + ": those tasks "
            "normalize to 0 for every method and separate nothing."
        )
    if left_out:
        doc.paragraph("Left out of the aggregates (unequal runs): " + "; ".join(left_out) + ".")


def _summary(s: np.ndarray) -> np.ndarray:
    """The METRICS of the (runs, tasks) scores, shape (4,): IQM, median, mean, optimality gap."""
    # Imported here, as in polyrl.reporting.statistics: rliable imports arch and pandas,
    # slow, and only a report of several tasks needs them.
    from rliable import metrics

    return np.array(
        [
            iqm(s),  # rliable's aggregate_iqm, to the last bit
            metrics.aggregate_median(s),
            metrics.aggregate_mean(s),
            metrics.aggregate_optimality_gap(s),
        ]
    )


def _aggregate_table(
    doc: Document,
    scores: dict[str, np.ndarray],
    point: dict[str, np.ndarray],
    ci: dict[str, np.ndarray],
    methods: list[str],
    out: Path,
) -> None:
    """The METRICS of each method with their 95% CIs, a table and its CSV.

    ``point[m]`` has shape (4,), ``ci[m]`` shape (2, 4): low and high row, one column per
    metric; ``methods`` is the order of the rows.
    """
    rows = [
        [m, scores[m].shape[0], *(v for k in range(4) for v in (point[m][k], *ci[m][:, k]))]
        for m in methods
    ]
    write_csv(
        out / "aggregate_normalized_scores.csv",
        ["method", "runs_per_task"]
        + [f"{name}{part}" for name in ("iqm", "median", "mean", "optimality_gap")
           for part in ("", "_ci_low", "_ci_high")],
        rows,
    )  # fmt: skip
    doc.table(
        ["method", "runs per task", *METRICS],
        [
            [m, str(scores[m].shape[0])]
            + [f"{point[m][k]:.2f} [{ci[m][0, k]:.2f}, {ci[m][1, k]:.2f}]" for k in range(4)]
            for m in methods
        ],
        "aggregate_normalized_scores.csv",
    )


def _interval_figure(
    doc: Document,
    point: dict[str, np.ndarray],
    ci: dict[str, np.ndarray],
    methods: list[str],
    colours: dict[str, str],
    out: Path,
    n_tasks: int,
) -> None:
    """The METRICS' point estimates and CIs (shapes as in ``_aggregate_table``) over
    ``n_tasks`` tasks, drawn."""
    fig = interval_estimates_figure(point, ci, methods, colours, n_tasks)
    save(fig, out / "aggregate_normalized_scores.png")
    doc.figure(
        out / "aggregate_normalized_scores.png",
        "Normalized final score across the tasks: point estimates and 95% stratified "
        "bootstrap CIs (optimality gap: lower is better).",
    )


def interval_estimates_figure(
    point: dict[str, np.ndarray],
    ci: dict[str, np.ndarray],
    methods: list[str],
    colours: dict[str, str],
    n_tasks: int,
) -> plt.Figure:
    """One panel per metric of METRICS, one row per method (its display name, in the
    order of ``methods``): the 95% CI as a bar and the point estimate as a tick, with the
    title, the axis's label and the normalization (``NORMALIZATION``) written on it.

    Drawn here, not by rliable's plot_interval_estimates: that one writes its axis label
    below the canvas, where the saved image cuts it, and has no room for a title."""
    rows = len(methods)
    fig, axes = plt.subplots(
        1, len(METRICS), figsize=(11.0, 1.6 + 0.32 * rows), dpi=110, sharey=True,
        layout="constrained",
    )  # fmt: skip
    for k, (ax, metric) in enumerate(zip(axes, METRICS, strict=True)):
        for row, m in enumerate(methods):
            low, high = ci[m][:, k]
            ax.barh(row, high - low, left=low, height=0.6, color=colours[m], alpha=0.75)
            ax.vlines(point[m][k], row - 0.3, row + 0.3, color="black", lw=1.5)
        better = "lower is better" if metric == "optimality gap" else "higher is better"
        ax.set_title(f"{metric} ({better})", fontsize=10)
        ax.set_xlabel("normalized score")
        ax.xaxis.set_major_locator(plt.MaxNLocator(4))
        ax.grid(True, axis="x", alpha=0.3)
    axes[0].set_yticks(range(rows), [display_name(m) for m in methods])
    axes[0].invert_yaxis()  # the first method (the best IQM) on top
    axes[0].set_ylabel("method")
    handles = [
        matplotlib.patches.Patch(color="grey", alpha=0.75),
        matplotlib.lines.Line2D([], [], color="black", lw=1.5),
    ]
    fig.legend(
        handles, ["95% stratified bootstrap CI", "point estimate"],
        loc="outside lower center", ncol=2, fontsize=8, frameon=False,
    )  # fmt: skip
    fig.suptitle(f"Aggregate normalized final scores over {n_tasks} tasks\n{NORMALIZATION}")
    return fig


def _profile_figure(
    doc: Document,
    profiles: dict[str, np.ndarray],
    profile_cis: dict[str, np.ndarray],
    methods: list[str],
    colours: dict[str, str],
    out: Path,
    n_tasks: int,
) -> None:
    """The performance profiles over ``n_tasks`` tasks, a figure and its CSV:
    ``profiles[m]`` has shape (len(THRESHOLDS),), ``profile_cis[m]`` shape
    (2, len(THRESHOLDS)), low and high."""
    from rliable import plot_utils  # imported here: see _summary

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    plot_utils.plot_performance_profiles(
        profiles, THRESHOLDS, performance_profile_cis=profile_cis, colors=colours, ax=ax,
        xlabel=r"normalized score $\tau$", ylabel=r"fraction of runs with score $> \tau$",
    )  # fmt: skip
    handles = [plt.Line2D([0], [0], color=colours[m]) for m in methods]
    band = matplotlib.patches.Patch(color="grey", alpha=0.3)
    names = [display_name(m) for m in methods]
    ax.legend([*handles, band], [*names, "shaded: 95% bootstrap CI"], fontsize=7)
    ax.set_title(f"Performance profiles over {n_tasks} tasks\n{NORMALIZATION}", fontsize=9)
    fig.tight_layout()
    save(fig, out / "performance_profiles.png")
    write_csv(
        out / "performance_profiles.csv",
        ["method", "tau", "fraction_above", "ci_low", "ci_high"],
        [
            [m, float(t), float(profiles[m][i]), *map(float, profile_cis[m][:, i])]
            for m in methods
            for i, t in enumerate(THRESHOLDS)
        ],
    )
    doc.figure(
        out / "performance_profiles.png",
        "Performance profiles: the fraction of runs whose normalized final score is above "
        "each threshold, with 95% bootstrap bands.",
    )


def _profile(s: np.ndarray) -> np.ndarray:
    """The fraction of the (runs, tasks) scores above each threshold, (len(THRESHOLDS),).

    Counted for all thresholds at once; a count over the size is the mean of the 0/1
    comparisons to the last bit, whatever order they are summed in."""
    return np.count_nonzero(s.reshape(-1, 1) > THRESHOLDS, axis=0) / s.size


def _against_best_baseline(doc, by_task, scores, failures, point, out, seed, primary):
    first = {
        label: runs[0]
        for task_runs in by_task.values()
        for label, runs in group_by_method(task_runs).items()
    }
    polyrl = [m for m in scores if is_polyrl(first[m])]
    baselines = [m for m in scores if m not in polyrl]
    if not polyrl or not baselines:
        return {}, []
    best = max(baselines, key=lambda m: point[m][0])
    # A PolyRL form on DDPG against a SAC baseline compares learners as much as
    # exploration, so each form also meets the best baseline on its own learner.
    pairs = []
    for m in sorted(polyrl):
        pairs.append((m, best, "best"))
        same = [b for b in baselines if first[b].agent == first[m].agent]
        own = max(same, key=lambda b: point[b][0]) if same else None
        if own is not None and own != best:
            pairs.append((m, own, "best with the same learner"))
    # Normalized scores span [0, 1] on each task: the tolerance is RELATIVE_TOLERANCE of
    # each task's range, as in its own section (polyrl.reporting.success).
    estimates = {
        (m, baseline): probability_of_improvement(
            scores[m], scores[baseline], seed,
            failed_x=failures[m], failed_y=failures[baseline], tolerance=RELATIVE_TOLERANCE,
        )
        for m, baseline, _ in pairs
    }  # fmt: skip
    counts = {
        (m, b): pair_counts(scores[m], scores[b], failures[m], failures[b], RELATIVE_TOLERANCE)
        for m, b, _ in pairs
    }
    roles = {(m, b): comparison_role(m, b, primary) for m, b, _ in pairs}
    write_csv(
        out / "probability_of_improvement_over_best_baseline.csv",
        ["polyrl_method", "baseline", "which", "p", "ci_low", "ci_high", "pairs",
         "both_fail_pairs", "tie_pairs", "comparison"],
        [[m, b, which, *estimates[(m, b)], *counts[(m, b)], roles[(m, b)]]
         for m, b, which in pairs],
    )  # fmt: skip
    doc.paragraph(
        f"The best baseline by normalized IQM is {best}; where a PolyRL method's learner "
        "differs, the best baseline on its own learner is given too. The probability that "
        "a run of each PolyRL method ends above a run of the baseline on the same task, "
        "averaged over the tasks (0.5: no difference), with its 95% stratified bootstrap CI; "
        "on each task a pair of runs that both failed its success threshold, or whose "
        "scores lie within the tolerance, counts one half, and the last two columns say "
        "how many of the pairs, over every task, did. The best baseline is chosen on the "
        "same runs it is then compared with, which favours it: these comparisons are "
        "secondary (a pair the suite file declared primary before the runs is marked so):"
    )
    rows = []
    for m, b, which in pairs:
        p, lo, hi = estimates[(m, b)]
        n, both, ties = counts[(m, b)]
        rows.append(
            [m, b, which, roles[(m, b)], marked_p(p, n, both), f"[{lo:.2f}, {hi:.2f}]",
             f"{both} of {n} pairs", f"{ties} of {n} pairs"]
        )  # fmt: skip
    doc.table(
        [
            "PolyRL method",
            "baseline",
            "which",
            "comparison",
            "P(PolyRL > baseline)",
            "95% CI",
            "both fail",
            "ties",
        ],
        rows,
        "probability_of_improvement_over_best_baseline.csv",
    )
    intervals = [
        ComparisonInterval(ACROSS_TASKS, m, b, *estimates[(m, b)], roles[(m, b)])
        for m, b, _ in pairs
    ]
    return {m: estimates[(m, best)] for m in sorted(polyrl)}, intervals
