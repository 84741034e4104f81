"""One task's section of a report: learning curves, final returns, accounting,
interpretation, probability of improvement and exploration figures, in that order.

Each figure and table has its numbers in a CSV beside it in ``out``, named after the
task's slug (the task id with "/" as "_"), so that the sections of several tasks can share
one folder.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from polyrl.envs.catalog import SuccessThreshold
from polyrl.reporting import figures
from polyrl.reporting.accounting_section import accounting_table
from polyrl.reporting.document import Document
from polyrl.reporting.estimators import pair_counts
from polyrl.reporting.exploration_section import exploration_figures
from polyrl.reporting.methods import group_by_method, is_studied
from polyrl.reporting.outputs import save, task_slug, write_csv
from polyrl.reporting.run_records import RunRecord, final_score_text
from polyrl.reporting.secondary_comparisons import (
    PRIMARY,
    ComparisonInterval,
    comparison_role,
)
from polyrl.reporting.statistics import (
    Aggregate,
    aggregate,
    mean_band,
    probability_of_improvement,
)
from polyrl.reporting.success import (
    RELATIVE_TOLERANCE,
    failed,
    marked_p,
    reached_counts,
    tolerance,
)


def task_section(
    doc: Document,
    task: str,
    runs: list[RunRecord],
    out: Path,
    threshold: SuccessThreshold | None = None,
    *,
    final_evaluations: int = 1,
    primary: tuple[str, str] | None = None,
    level: int = 2,
) -> list[ComparisonInterval]:
    """Add the section of ``task`` (every run of it in ``runs``) to ``doc``, under a
    heading of ``level``; its figures and CSVs into ``out``. ``threshold``, where the task
    has one (``polyrl.reporting.success``), counts the seeds that reached it and makes a
    pair of runs that both failed a tie in the probability of improvement. A run's final
    score is the mean of its last ``final_evaluations`` evaluations (``RunRecord``).
    ``primary``, the suite's declared pair where this task is pooled in it, marks that
    pair's row of the probability of improvement primary; every other row is secondary.

    Returns:
        the section's intervals of the probability of improvement, each with its role.
    """
    slug = task_slug(task)
    doc.heading(task, level)
    methods = group_by_method(runs)
    compared = {label: [r for r in rs if not r.idle] for label, rs in methods.items()}
    compared = {label: rs for label, rs in compared.items() if rs}
    seeds = {label: len(rs) for label, rs in sorted(methods.items())}
    doc.paragraph("Seeds per method: " + ", ".join(f"{k}: {v}" for k, v in seeds.items()) + ".")
    _not_compared(doc, runs)
    _success_rule(doc, threshold, final_evaluations)
    _learning_curves(doc, task, slug, methods, out)
    aggs = _final_returns(doc, slug, methods, out, threshold, final_evaluations)
    accounting_table(doc, slug, methods, out)
    if compared:  # the compared runs' own aggregates: a method may have idle runs too
        _interpretation(doc, {
            label: aggs[label] if len(rs) == len(methods[label])
            else aggregate([r.final_return for r in rs])
            for label, rs in compared.items()
        })  # fmt: skip
    _no_seed_reached(doc, compared, threshold)
    intervals = _probability_of_improvement(doc, task, slug, compared, out, threshold, primary)
    exploration_figures(doc, task, slug, methods, out)
    return intervals


def _not_compared(doc: Document, runs: list[RunRecord]) -> None:
    """Which runs the curves and tables show but no comparison counts, and why."""
    idle = Counter((r.label, fact) for r in runs for fact in r.idle)
    if not idle:
        return
    doc.paragraph(
        "Shown but not compared (the interpretation and the probability of improvement "
        "leave these runs out: ranking them would rank what they never did):"
    )
    doc.bullets([f"{label}: {n} run(s): {fact}" for (label, fact), n in sorted(idle.items())])


def _success_rule(
    doc: Document, threshold: SuccessThreshold | None, final_evaluations: int
) -> None:
    """What reaching the goal means on this task, and what the comparisons make of it."""
    if threshold is None:
        doc.paragraph(
            "No success threshold for this task (give one with --success-threshold "
            "TASK=VALUE): no seed is counted as reaching a goal, and a pair of runs is a tie "
            f"in the probability of improvement only within the tolerance "
            f"({RELATIVE_TOLERANCE:g} times the range of final returns)."
        )
        return
    final = (
        "at the final evaluation when its final evaluation return (the mean over the "
        "evaluation's episodes) meets it"
        if final_evaluations == 1
        else f"at its final score when its final score ({final_score_text(final_evaluations)}, "
        "each the mean over the evaluation's episodes) meets it"
    )
    doc.paragraph(
        f"Success threshold: {threshold.describe()} ({threshold.why}). A seed reached it "
        f"{final}, and in training when the mean return of the "
        "training episodes ended in one logging interval did (exact where every reward is "
        "0 or 1 and the threshold is return > 0; else a lower bound). In the probability "
        "of improvement, a pair of runs that both failed (neither reached it at the final "
        f"evaluation) is a tie, as is a pair within {RELATIVE_TOLERANCE:g} times the range "
        "of final returns: failing by less is not a win."
    )


def _no_seed_reached(
    doc: Document, methods: dict[str, list[RunRecord]], threshold: SuccessThreshold | None
) -> None:
    """Say so where no compared run of any method reached the task's success threshold."""
    runs = [r for rs in methods.values() for r in rs]
    if threshold is None or not runs or not failed(runs, threshold).all():
        return
    doc.paragraph(
        f"No compared seed of any method reached the success threshold "
        f"({threshold.describe()}) at its final evaluation: the final returns rank "
        "failures, not policies, and every pair of runs ties (both fail)."
    )


# --- learning curves --------------------------------------------------------------------------


def _learning_curves(
    doc: Document, task: str, slug: str, methods: dict[str, list[RunRecord]], out: Path
) -> None:
    """Each method's mean evaluation return with its 95% band: a figure and its CSV."""
    curves, rows = {}, []
    for label, rs in sorted(methods.items()):
        steps = _shared_eval_steps(rs)
        if not steps:
            continue
        mean, low, high = mean_band(_returns_at(rs, steps))
        curves[label] = (np.array(steps), mean, low, high, len(rs))
        rows += [
            [label, s, m, lo, hi, len(rs)]
            for s, m, lo, hi in zip(steps, mean, low, high, strict=True)
        ]
    fig = figures.learning_curves(task, curves)
    save(fig, out / f"{slug}_curves.png")
    write_csv(
        out / f"{slug}_curves.csv",
        ["method", "env_step", "mean", "ci_low", "ci_high", "seeds"],
        rows,
    )
    doc.figure(
        out / f"{slug}_curves.png",
        f"{task}: mean evaluation return with a 95% bootstrap confidence band.",
    )


def _shared_eval_steps(runs: list[RunRecord]) -> list[int]:
    """The env steps, ascending, at which every one of ``runs`` was evaluated: the band
    over seeds needs a return of each seed at each step it draws."""
    return sorted(set.intersection(*(set(r.eval_steps.tolist()) for r in runs)))


def _returns_at(runs: list[RunRecord], steps: list[int]) -> np.ndarray:
    """The evaluation returns of ``runs`` at ``steps``, shape (len(runs), len(steps))."""
    return np.array(
        [
            [dict(zip(r.eval_steps.tolist(), r.eval_returns, strict=True))[s] for s in steps]
            for r in runs
        ]
    )


# --- final returns ----------------------------------------------------------------------------


def _final_returns(
    doc: Document,
    slug: str,
    methods: dict[str, list[RunRecord]],
    out: Path,
    threshold: SuccessThreshold | None,
    final_evaluations: int,
) -> dict[str, Aggregate]:
    """The table of final returns (IQM with its 95% CI, median, mean, and the seeds that
    reached the task's success threshold at the final evaluation and in training) and its
    CSV; the reached columns are blank (the table's "-") where the task has none.

    Returns:
        method -> the aggregate of its runs' final returns.
    """
    aggs = {label: aggregate([r.final_return for r in rs]) for label, rs in methods.items()}
    table, rows = [], []
    for label, a in sorted(aggs.items()):
        budget = min(r.budget for r in methods[label])
        reached = reached_counts(methods[label], threshold)
        final, training = reached if reached is not None else (None, None)
        table.append(
            [
                label,
                str(a.n_runs),
                str(budget),
                f"{a.iqm:.1f}",
                f"[{a.iqm_low:.1f}, {a.iqm_high:.1f}]",
                f"{a.median:.1f}",
                f"{a.mean:.1f}",
                "-" if final is None else f"{final}/{a.n_runs} reached",
                "-" if training is None else f"{training}/{a.n_runs} reached",
            ]
        )
        rows.append(
            [label, a.n_runs, budget, a.iqm, a.iqm_low, a.iqm_high, a.median, a.mean,
             final, training]
        )  # fmt: skip
    write_csv(
        out / f"{slug}_final_returns.csv",
        ["method", "seeds", "budget", "iqm", "iqm_ci_low", "iqm_ci_high", "median", "mean",
         "reached_final", "reached_training"],
        rows,
    )  # fmt: skip
    if final_evaluations == 1:
        doc.paragraph("Final evaluation return (the last evaluation of each run):")
    else:
        doc.paragraph(f"Final score ({final_score_text(final_evaluations)} of each run):")
    doc.table(
        ["method", "seeds", "budget (env steps)", "IQM", "IQM 95% CI", "median", "mean",
         "final evaluation", "training"],
        table,
        f"{slug}_final_returns.csv",
    )  # fmt: skip
    return aggs


def _interpretation(doc: Document, aggs: dict[str, Aggregate]) -> None:
    """What the final returns can and cannot support, as bullets: few seeds, and which
    pairs of methods the IQM intervals separate."""
    labels = sorted(aggs)
    notes = []
    n_min = min(a.n_runs for a in aggs.values())
    if n_min < 5:
        notes.append(
            f"With as few as {n_min} seed(s) per method, the intervals are wide and "
            "a ranking of the methods is not supported; treat the table as a "
            "sanity check, not a comparison."
        )
    for a, b in ((x, y) for i, x in enumerate(labels) for y in labels[i + 1 :]):
        A, B = aggs[a], aggs[b]
        if A.iqm_low <= B.iqm_high and B.iqm_low <= A.iqm_high:
            notes.append(
                f"The IQM intervals of {a} and {b} overlap: the data do not separate them."
            )
        else:
            hi, lo = (a, b) if A.iqm > B.iqm else (b, a)
            notes.append(
                f"The IQM interval of {hi} lies above that of {lo}: at this budget "
                f"and on these seeds, {hi} ends higher."
            )
    notes.append(
        "The runs say nothing about budgets beyond the one stated, nor about "
        "other tasks or hyperparameters."
    )
    doc.paragraph("What the data can and cannot support:")
    doc.bullets(notes)


# --- probability of improvement ---------------------------------------------------------------


def _probability_of_improvement(
    doc: Document,
    task: str,
    slug: str,
    methods: dict[str, list[RunRecord]],
    out: Path,
    threshold: SuccessThreshold | None,
    primary: tuple[str, str] | None,
) -> list[ComparisonInterval]:
    """P(method under study > baseline) on final scores, with its 95% CI, for each pair,
    each marked primary or secondary (``primary``), and how many of the pairs of runs
    behind it both failed or tied: a table and its CSV; nothing where the task has no
    method under study (a PolyRL form or VIME, ``is_studied``) or no baseline.

    Returns:
        each pair's interval."""
    polyrl = sorted(lbl for lbl in methods if is_studied(methods[lbl][0]))
    baselines = sorted(lbl for lbl in methods if lbl not in polyrl)
    tol = tolerance([r for rs in methods.values() for r in rs])
    poi_rows = []
    for p in polyrl:
        for b in baselines:
            x = [r.final_return for r in methods[p]]
            y = [r.final_return for r in methods[b]]
            fx, fy = failed(methods[p], threshold), failed(methods[b], threshold)
            est, lo, hi = probability_of_improvement(x, y, failed_x=fx, failed_y=fy, tolerance=tol)
            if fx is None or fy is None:  # no threshold: no run failed it
                fx, fy = np.zeros(len(x), dtype=bool), np.zeros(len(y), dtype=bool)
            pairs, both, ties = pair_counts(
                np.reshape(x, (-1, 1)), np.reshape(y, (-1, 1)),
                fx.reshape(-1, 1), fy.reshape(-1, 1), tol,
            )  # fmt: skip
            role = comparison_role(p, b, primary)
            poi_rows.append([p, b, est, lo, hi, pairs, both, ties, tol, role])
    if not poi_rows:
        return []
    write_csv(
        out / f"{slug}_probability_of_improvement.csv",
        ["polyrl_method", "baseline", "p", "ci_low", "ci_high", "pairs", "both_fail_pairs",
         "tie_pairs", "tolerance", "comparison"],
        poi_rows,
    )  # fmt: skip
    roles = (
        "The pair the suite file declared before the runs is primary (its own section "
        "gives it first); every other is secondary (see Secondary comparisons)"
        if any(row[-1] == PRIMARY for row in poi_rows)
        else "Each is secondary (see Secondary comparisons)"
    )
    doc.paragraph(
        "Probability that a run of the method under study (a PolyRL form, or VIME) ends "
        "above a run of the baseline (0.5: no difference), with its 95% bootstrap CI; a "
        "pair of runs that both failed the success threshold, or whose final returns lie "
        "within the tolerance, counts one half, and the last two columns say how many pairs "
        f"did. {roles}:"
    )
    doc.table(
        ["PolyRL method", "baseline", "comparison", "P(PolyRL > baseline)", "95% CI",
         "both fail", "ties"],
        [
            [p, b, role, marked_p(e, pairs, both), f"[{lo:.2f}, {hi:.2f}]",
             "-" if threshold is None else f"{both} of {pairs} pairs", f"{ties} of {pairs} pairs"]
            for p, b, e, lo, hi, pairs, both, ties, _, role in poi_rows
        ],
        f"{slug}_probability_of_improvement.csv",
    )  # fmt: skip
    return [
        ComparisonInterval(task, p, b, e, lo, hi, role) for p, b, e, lo, hi, *_, role in poi_rows
    ]
