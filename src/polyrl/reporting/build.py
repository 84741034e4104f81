"""``build_report``: figures, tables and their data from any set of runs.

For each task: learning curves with 95% bootstrap bands, exploratory action heatmaps
(first and last exploration phase), state coverage maps where runs recorded positions,
chain diagnostics for PolyRL runs, a table of final returns (IQM with a 95% stratified
bootstrap CI, median, mean; rliable) with the accounting of updates and env steps per
phase beside it, the probability of improvement of each PolyRL
variant over each baseline, and the paper's benchmark table beside our maxima. A run's
final score is its last evaluation's return, or the mean of its last K evaluations
(``final_evaluations``). Where the runs' suite declared its primary comparison before the
runs (``[report] primary``, ``polyrl.experiments.suites``), that comparison comes first
in a section of its own (``polyrl.reporting.primary_comparison``) and every other
interval of P(X > Y) is secondary, counted against what chance alone gives
(``polyrl.reporting.secondary_comparisons``); the tasks it names ``apart`` (the tuning
task) get a section of their own, out of the pooled comparison and the across-task
aggregates. Every
figure and table has its numbers in a CSV beside it. Copies of one run are counted once
and listed; runs of one config and seed with different results are kept and flagged
(``polyrl.reporting.run_identity``).

A report is built in a folder of its own inside ``out`` and then moved into place, file by
file, each move atomic: a report that fails leaves the last one whole, and the files the
last report wrote that this one does not (a task no longer reported, a method gone) are
removed, so that the folder holds one report, not the remains of several. Files of
anyone else's in ``out`` are left alone: only the files named in the last report's
``.report-files`` are removed.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from polyrl import atomic
from polyrl.envs.catalog import SuccessThreshold
from polyrl.reporting.document import Document
from polyrl.reporting.exploration_runs import load_exploration_runs
from polyrl.reporting.methods import group_by_method
from polyrl.reporting.outputs import write_csv
from polyrl.reporting.paper_benchmarks import PAPER_MAX_RETURNS, paper_task
from polyrl.reporting.primary_comparison import primary_comparison_section
from polyrl.reporting.run_identity import DistinctRuns, conflict_message, distinct_runs
from polyrl.reporting.run_records import RunRecord, final_score_text, load_runs
from polyrl.reporting.secondary_comparisons import (
    ComparisonInterval,
    SecondaryCount,
    chance_count_section,
)
from polyrl.reporting.sensitivity_section import sensitivity_section, strategy_coverage
from polyrl.reporting.study_page import StudyPage, write_opening
from polyrl.reporting.success import task_thresholds
from polyrl.reporting.suite_aggregate import suite_aggregate_section
from polyrl.reporting.task_section import task_section


@dataclass(frozen=True)
class BuiltReport:
    """What ``build_report`` wrote, and what it left out or flagged on the way.

    Attributes:
        html, markdown: the paths of report.html and report.md.
        skipped: (run directory, reason) for each run not reported.
        not_compared: (run directory, reason) for each run reported but left out of
            every comparison (``polyrl.training.idle``).
        duplicates: (dropped copy, the run counted in its place).
        conflicts: groups of runs with one config and seed but different results.
        against_best_baseline: across the pooled tasks (a report of two or more), each
            PolyRL method's P(method > best baseline) with its 95% CI, (p, low, high).
        primary_comparison: the primary comparison's intervals, each pooled task's and
            the pooled one; empty where none was declared.
        secondary_comparisons: the section that counts the secondary intervals against
            chance (``polyrl.reporting.secondary_comparisons``); None where the report
            gives none.
    """

    html: Path
    markdown: Path
    skipped: list[tuple[Path, str]]
    not_compared: list[tuple[Path, str]]
    duplicates: list[tuple[Path, Path]]
    conflicts: list[list[Path]]
    against_best_baseline: dict[str, tuple[float, float, float]]
    primary_comparison: list[ComparisonInterval]
    secondary_comparisons: SecondaryCount | None


def build_report(
    paths: list[Path],
    out: Path,
    *,
    study: StudyPage | None = None,
    success_thresholds: dict[str, float] | None = None,
    final_evaluations: int = 1,
    primary: tuple[str, str] | None = None,
    apart: Sequence[str] = (),
) -> BuiltReport:
    """Write report.md, report.html, PNG figures and CSV data into ``out`` from the runs
    under ``paths`` (run and sweep directories).

    ``study``, where given, opens the report (what the study is, the figures a reader wants
    first) and gives runs.csv each run's command. Where runs of a strategy vary one or
    more settings, the sensitivity section shows them, with the state coverage of the
    strategy alone at each configuration where ``paths`` hold its exploration runs (a
    study's coverage runs, ``polyrl.experiments.study``).

    ``success_thresholds`` gives tasks a success threshold (task -> the return a run must
    reach), over polyrl's own (``polyrl.reporting.success``): the report counts the seeds
    that reached it, and a pair of runs that both failed it ties.

    A run's final score is the mean of its last ``final_evaluations`` evaluations (1: the
    last alone; a run with fewer averages all of its own); runs.csv keeps the last beside
    it. ``primary`` = (method, against), as the report labels methods, is the comparison
    declared before the runs (a suite file's ``[report]``, ``polyrl.experiments.suites``):
    it opens the report, and every other comparison is secondary. The tasks of ``apart``
    (the tuning task) are reported in a section of their own, out of the pooled primary
    comparison and the across-task aggregates; one no run is on is passed over, as in a
    study of some of a suite's tasks.

    Raises ValueError when nothing is readable, ``final_evaluations`` is not an integer
    >= 1, or for a threshold of a task no run is on.
    """
    # Before anything is written: nothing readable or a bad final_evaluations, no folder.
    found, skipped = load_runs(paths, final_evaluations)
    tasks: dict[str, list[RunRecord]] = defaultdict(list)
    for r in found:
        tasks[r.task].append(r)  # as the task sections name them: kwargs and wrappers too
    thresholds = task_thresholds(tasks, success_thresholds)  # refused before anything is written
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out, prefix=".building-") as staging:
        reading = _Reading(final_evaluations, primary, tuple(apart))
        built = _build_into(paths, found, skipped, Path(staging), study, thresholds, reading)
        _publish(Path(staging), out)
    return dataclasses.replace(built, html=out / "report.html", markdown=out / "report.md")


# The names of the files the last report wrote, one per line, relative to its folder.
WRITTEN = ".report-files"


def _publish(staging: Path, out: Path) -> None:
    """Move every file of ``staging`` into ``out`` (``os.replace``: each atomic), then
    remove the files the last report wrote that this one did not, and record this one's."""
    written = sorted(p.relative_to(staging) for p in staging.rglob("*") if p.is_file())
    for name in written:
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging / name, out / name)
    try:
        before = (out / WRITTEN).read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        before = []
    now = {n.as_posix() for n in written}
    for name in before:
        stale = out / name
        # A name that leaves the folder is not one this code wrote: never follow it.
        if name and name not in now and stale.resolve().is_relative_to(out.resolve()):
            stale.unlink(missing_ok=True)
    atomic.write_text(out / WRITTEN, "".join(f"{n}\n" for n in sorted(now)))


@dataclass(frozen=True)
class _Reading:
    """How the report reads the runs: ``build_report``'s final_evaluations, primary and
    apart."""

    final_evaluations: int
    primary: tuple[str, str] | None
    apart: tuple[str, ...]


def _build_into(
    paths: list[Path],
    found: list[RunRecord],
    skipped: list[tuple[Path, str]],
    out: Path,
    study: StudyPage | None,
    thresholds: dict[str, SuccessThreshold | None],
    reading: _Reading,
) -> BuiltReport:
    """The report of the runs ``found`` (read from ``paths``), written into ``out``;
    ``thresholds``: each task's success threshold; ``reading``: how it reads them."""
    distinct = distinct_runs(found)
    runs = distinct.runs
    explorations = load_exploration_runs(paths, skipped)
    doc = Document("polyrl report")
    if study is not None:
        write_opening(doc, out, study, found, explorations)
    by_task: dict[str, list[RunRecord]] = defaultdict(list)
    for r in runs:
        by_task[r.task].append(r)
    dropped = (
        f" ({len(distinct.duplicates)} copies of runs already counted were dropped)"
        if distinct.duplicates
        else ""
    )
    doc.paragraph(
        f"{len(runs)} completed runs{dropped} on {len(by_task)} task(s), read from "
        f"{', '.join(str(p) for p in paths)}. Returns are the mean return of the "
        "deterministic policy over the evaluation episodes; env steps count every "
        "environment step, PolyRL's exploration phases included. A run's final score, "
        f"which every comparison ranks, is {_final_score(reading.final_evaluations)}."
    )
    if distinct.conflicts:
        doc.paragraph(
            "Warning: some runs share one config and seed but differ in results; each "
            "such seed is counted once, by the first run found, see Conflicting runs below."
        )
    # What compares methods across tasks leaves out the runs that never trained or never
    # let their strategy act (polyrl.training.idle); the task sections show them, marked.
    compared = {t: [r for r in rs if not r.idle] for t, rs in by_task.items()}
    compared = {t: rs for t, rs in compared.items() if rs}
    not_compared = [(r.path, "; ".join(r.idle)) for r in runs if r.idle]
    apart = [t for t in reading.apart if t in by_task]
    pooled = {t: rs for t, rs in compared.items() if t not in apart}
    score = final_score_text(reading.final_evaluations)
    primary: list[ComparisonInterval] = []
    if reading.primary is not None:
        primary = primary_comparison_section(
            doc, pooled, reading.primary, thresholds, out, final_score=score, apart=apart
        )
    # The task sections' and the aggregates' intervals: the primary section's repeat them.
    intervals: list[ComparisonInterval] = []
    for task in sorted(t for t in by_task if t not in apart):
        intervals += task_section(
            doc, task, by_task[task], out, thresholds.get(task),
            final_evaluations=reading.final_evaluations, primary=reading.primary,
        )  # fmt: skip
    if apart:
        intervals += _apart_section(doc, apart, by_task, out, thresholds, reading)
    coverage, units, note = strategy_coverage(by_task, explorations)
    sensitivity_section(doc, compared, out, coverage, units, coverage_note=note)
    against_best: dict[str, tuple[float, float, float]] = {}
    if pooled:
        against_best, across = suite_aggregate_section(
            doc, pooled, out, thresholds=thresholds, primary=reading.primary
        )
        intervals += across
    secondary = chance_count_section(doc, intervals, reading.primary is not None, out)
    _paper_section(doc, compared, out)
    _runs_table(
        doc, by_task, out, study.commands if study is not None else None, thresholds,
        reading.final_evaluations,
    )  # fmt: skip
    _set_aside_runs(doc, skipped, not_compared, distinct)
    atomic.write_text(out / "report.md", doc.markdown(out))
    atomic.write_text(out / "report.html", doc.html())
    return BuiltReport(
        html=out / "report.html",
        markdown=out / "report.md",
        skipped=skipped,
        not_compared=not_compared,
        duplicates=distinct.duplicates,
        conflicts=distinct.conflicts,
        against_best_baseline=against_best,
        primary_comparison=primary,
        secondary_comparisons=secondary,
    )


def _final_score(final_evaluations: int) -> str:
    """What the opening paragraph says a run's final score is."""
    if final_evaluations == 1:
        return "the return of its last evaluation"
    return (
        f"{final_score_text(final_evaluations)}' returns (all of a run's where it has fewer); "
        "runs.csv gives the last evaluation's alone beside it"
    )


def _apart_section(
    doc: Document,
    apart: list[str],
    by_task: dict[str, list[RunRecord]],
    out: Path,
    thresholds: dict[str, SuccessThreshold | None],
    reading: _Reading,
) -> list[ComparisonInterval]:
    """The section of the tasks reported apart, each task's own section under it; returns
    their intervals, all secondary."""
    doc.heading("Reported apart: the tuning task")
    doc.paragraph(
        f"{', '.join(apart)}: the task the strategies' settings were chosen on, as the suite "
        "file says. A method's score there is partly the tuning's own, so it is reported "
        "here, on its own, and is in neither the primary comparison's pooled estimate nor "
        "the across-task aggregates; its comparisons are secondary."
    )
    intervals = []
    for task in apart:
        intervals += task_section(
            doc, task, by_task[task], out, thresholds.get(task),
            final_evaluations=reading.final_evaluations, primary=None, level=3,
        )  # fmt: skip
    return intervals


# --- the closing sections ---------------------------------------------------------------------


def _set_aside_runs(
    doc: Document,
    skipped: list[tuple[Path, str]],
    not_compared: list[tuple[Path, str]],
    distinct: DistinctRuns,
) -> None:
    """The closing sections: the runs skipped, the runs shown but not compared, the
    copies dropped and the runs of one config and seed that disagree; each says "None"
    when it lists nothing, so that a reader sees the check was made."""
    doc.heading("Skipped runs")
    if skipped:
        doc.bullets([f"{p}: {reason}" for p, reason in skipped])
    else:
        doc.paragraph("None: every run found was complete.")
    doc.heading("Runs not compared")
    if not_compared:
        doc.paragraph(
            "Completed runs shown in their task's section but left out of every "
            "comparison, for what their accounting says they never did:"
        )
        doc.bullets([f"{p}: {reason}" for p, reason in not_compared])
    else:
        doc.paragraph("None: every run trained its learner and let its strategy act.")
    doc.heading("Duplicate runs")
    if distinct.duplicates:
        doc.paragraph("Runs counted once (same config, seed and results, timing aside):")
        doc.bullets([f"{copy}: duplicates {kept}, dropped" for copy, kept in distinct.duplicates])
    else:
        doc.paragraph("None: no run was found twice.")
    doc.heading("Conflicting runs")
    if distinct.conflicts:
        doc.paragraph(
            "Runs of one config and seed that differ in results (a run that does not "
            "reproduce, or edited files); the first listed is counted, the others are not, "
            "so that no seed counts twice:"
        )
        doc.bullets([conflict_message(group) for group in distinct.conflicts])
    else:
        doc.paragraph("None: no config and seed gave two different results.")


def _runs_table(
    doc: Document,
    by_task: dict[str, list[RunRecord]],
    out: Path,
    commands: dict[str, str] | None,
    thresholds: dict[str, SuccessThreshold | None],
    final_evaluations: int,
) -> None:
    """runs.csv: each run's final score beside its last evaluation (the two are one where
    the final score is the last evaluation), its best, its budget, what it reached."""
    rows = [
        [task, label, r.seed, r.final_return, r.last_evaluation, r.averaged_evaluations,
         r.max_return, r.budget,
         *_reached(r, thresholds.get(task)), r.path.name, (commands or {}).get(r.path.name, "")]
        for task in sorted(by_task)
        for label, rs in sorted(group_by_method(by_task[task]).items())
        for r in sorted(rs, key=lambda r: r.seed)
    ]  # fmt: skip
    write_csv(
        out / "runs.csv",
        ["task", "method", "seed", "final_return", "last_evaluation", "evaluations_averaged",
         "max_return", "env_steps", "reached_final", "reached_training", "run", "command"],
        rows,
    )  # fmt: skip
    where = " and the command that trains it again" if commands is not None else ""
    doc.paragraph(
        f"Every run, its final score ({final_score_text(final_evaluations)}; final_return) "
        "and its last evaluation's return alone (last_evaluation), its best evaluation "
        "return, whether it reached its task's success threshold (blank where the task has "
        f"none){where}: runs.csv."
    )


# What the paper's table sets beside ours, said under it: the same names, other tasks.
RLLAB_BESIDE_V5 = (
    "The paper's numbers are from rllab's versions of these tasks; ours are from "
    "gymnasium's v5 MuJoCo tasks, whose models and rewards are not rllab's: each row sets "
    "two tasks that share a name side by side, not two results on one task."
)


def _paper_section(doc: Document, by_task: dict, out: Path) -> None:
    rows = []
    for task, runs in sorted(by_task.items()):
        name = paper_task(task)
        if name is None:
            continue
        dim, trpo, ddpg = PAPER_MAX_RETURNS[name]
        for label, rs in sorted(group_by_method(runs).items()):
            best = float(np.mean([r.max_return for r in rs]))
            budget = min(r.budget for r in rs)
            rows.append(
                [
                    task,
                    str(dim),
                    f"{trpo:g}",
                    f"{ddpg:g}",
                    label,
                    f"{best:.1f}",
                    str(budget),
                    str(len(rs)),
                ]
            )
    if not rows:
        return
    doc.heading("Beside the paper's benchmark table")
    doc.paragraph(
        "The paper's max returns (TRPO, DDPG; rllab, from Duan et al. 2016 and Gu "
        "et al. 2016, at budgets of millions of steps) beside ours: the max over "
        "evaluations of each run, averaged over seeds, at our budget."
    )
    header = [
        "task",
        "action dim",
        "TRPO (paper)",
        "DDPG (paper)",
        "our method",
        "our max return",
        "our budget (env steps)",
        "seeds",
    ]
    write_csv(out / "paper_table.csv", header, rows)
    doc.table(header, rows, "paper_table.csv")
    doc.paragraph(RLLAB_BESIDE_V5)


def _reached(run: RunRecord, threshold: SuccessThreshold | None) -> tuple[object, object]:
    """(reached at the final evaluation, reached in training) of ``run``, 1 or 0; blank
    (None) where its task has no success threshold."""
    if threshold is None:
        return None, None
    final, training = threshold.reached([run.final_return, run.training_best])
    return int(final), int(training)


# --- helpers ----------------------------------------------------------------------------------
