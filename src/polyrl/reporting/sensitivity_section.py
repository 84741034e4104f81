"""A report's sensitivity section: the final return of a strategy against the one setting
its runs vary, and the value a tuning rule picks.

Runs of one strategy and learner on one task whose configs differ in exactly one numeric
setting (a sweep over a persistence length, a noise σ, ...) form a sensitivity curve. Each
value gets its mean final return with a 95% bootstrap CI, the mean return of its training
episodes, and, where the caller measured it, the state coverage of the strategy alone at
that value. The value chosen is the one with the highest mean final return; a tie is
broken by the higher mean training return (the reward found while exploring), and a tie
on both by the strategy's default value, else the smallest value. The same rule and the
same number of values for every strategy make an equal tuning budget.
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from polyrl.reporting.coverage_section import coverage_measure
from polyrl.reporting.document import Document
from polyrl.reporting.exploration_runs import ExplorationRecord, params_key
from polyrl.reporting.method_names import display_name
from polyrl.reporting.methods import setting_items
from polyrl.reporting.outputs import save, task_slug, write_csv
from polyrl.reporting.run_records import RunRecord
from polyrl.reporting.statistics import mean_band
from polyrl.reporting.style import COLOURS


@dataclass(frozen=True)
class SensitivityPoint:
    """One value of the varied setting: its runs' statistics."""

    value: float
    seeds: int
    final_mean: float
    final_low: float
    final_high: float
    training_return: float
    coverage: float | None  # mean coverage of the strategy alone; None if not measured


@dataclass(frozen=True)
class Sensitivity:
    """One strategy's curve on one task, and the value the tuning rule chose."""

    task: str
    method: str  # strategy + learner (+ warm-up strategy)
    setting: str  # section.key of the varied setting
    default: float | None
    points: list[SensitivityPoint]
    chosen: float


def sensitivities(
    by_task: dict[str, list[RunRecord]],
    coverage: dict[tuple[str, str, float], float] | None = None,
) -> list[Sensitivity]:
    """Every (task, method) whose runs vary in one numeric setting, in sorted order.

    Args:
        by_task: task -> its runs.
        coverage: (task, method, value) -> mean coverage of the strategy alone, where
            measured (``coverage_key`` names the setting of a run).
    """
    out = []
    for task in sorted(by_task):
        pairs: dict[str, list[RunRecord]] = defaultdict(list)
        for r in by_task[task]:
            pairs[_method(r)].append(r)
        for method, runs in sorted(pairs.items()):
            varied = varied_setting(runs)
            if varied is None:
                continue
            by_value: dict[float, list[RunRecord]] = defaultdict(list)
            for r in runs:
                by_value[float(setting_items(r)[varied])].append(r)
            if len(by_value) < 2:
                continue
            points = []
            for value, rs in sorted(by_value.items()):
                finals = np.array([[r.final_return for r in rs]]).T
                mean, low, high = mean_band(finals)
                points.append(
                    SensitivityPoint(
                        value=value,
                        seeds=len(rs),
                        final_mean=float(mean[0]),
                        final_low=float(low[0]),
                        final_high=float(high[0]),
                        training_return=float(np.mean([r.training_return for r in rs])),
                        coverage=(coverage or {}).get((task, method, value)),
                    )
                )
            default = _default(runs[0], varied)
            chosen = tuned_value(points, default)
            out.append(Sensitivity(task, method, varied, default, points, chosen))
    return out


def varied_setting(runs: list[RunRecord]) -> str | None:
    """The one numeric setting (``section.key``) that differs between ``runs``, or None."""
    items = [setting_items(r) for r in runs]
    keys = set().union(*items)
    varying = [k for k in sorted(keys) if len({repr(s.get(k)) for s in items}) > 1]
    if len(varying) != 1:
        return None
    values = [s.get(varying[0]) for s in items]
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
    return varying[0] if numeric else None


def tuned_value(points: list[SensitivityPoint], default: float | None) -> float:
    """The tuning rule (see the module docstring): the value it picks among ``points``."""

    def rank(p: SensitivityPoint) -> tuple[float, float]:
        found = p.training_return if math.isfinite(p.training_return) else -math.inf
        return (p.final_mean, found)

    best = max(rank(p) for p in points)
    tied = [p.value for p in points if rank(p) == best]
    if default is not None and any(math.isclose(v, default) for v in tied):
        return default
    return min(tied)


def strategy_coverage(
    by_task: dict[str, list[RunRecord]], explorations: list[ExplorationRecord]
) -> tuple[dict[tuple[str, str, float], float], dict[str, str], str]:
    """The state coverage of each sensitivity point's strategy alone: the mean over the
    seeds of the exploration runs (``polyrl.experiments.study``'s coverage runs) with that
    point's task, strategy and parameters; a point without them is not measured.

    Returns:
        (task, method, value) -> mean coverage, task -> the coverage's unit, and a note
        of what was measured (steps and seeds).
    """
    by_setting: dict[tuple[str, str, str], list[ExplorationRecord]] = defaultdict(list)
    for e in explorations:
        by_setting[e.setting].append(e)
    measured, units, budgets = {}, {}, set()
    for c in sensitivities(by_task):
        for p in c.points:
            run = next(
                r for r in by_task[c.task]
                if _method(r) == c.method and float(setting_items(r)[c.setting]) == p.value
            )  # fmt: skip
            params = {k: v for k, v in run.config.get("explorer", {}).items() if k != "name"}
            found = by_setting.get((c.task, run.explorer, params_key(params)), [])
            if not found:
                continue
            values = [coverage_measure(c.task, e.trace.positions) for e in found]
            measured[(c.task, c.method, p.value)] = float(np.mean([v for v, _ in values]))
            units[c.task] = values[0][1]
            budgets.add((found[0].steps, len(found)))
    note = "; ".join(f"{steps} steps on each of {seeds} seeds" for steps, seeds in sorted(budgets))
    return measured, units, note


def sensitivity_section(
    doc: Document,
    by_task: dict[str, list[RunRecord]],
    out: Path,
    coverage: dict[tuple[str, str, float], float] | None = None,
    coverage_unit: dict[str, str] | None = None,
    coverage_note: str = "",
) -> list[Sensitivity]:
    """The sensitivity heading, figure, table and sensitivity.csv, where any run set varies
    one setting; nothing when none does. Returns the curves."""
    curves = sensitivities(by_task, coverage)
    if not curves:
        return curves
    doc.heading("Sensitivity to each strategy's setting")
    doc.paragraph(
        "Each strategy's runs differ in one setting. For each value: the mean final "
        "evaluation return over its seeds with a 95% bootstrap CI, the mean return of its "
        "training episodes, and (where measured) the state coverage of the strategy alone "
        f"at that value{f' ({coverage_note})' if coverage and coverage_note else ''}. "
        "The tuning rule picks the value with the highest mean final "
        "return, then the highest mean training return, then the strategy's default, "
        "then the smallest value; every strategy tried the same number of values on the "
        "same seeds."
    )
    rows = []
    for c in curves:
        for p in c.points:
            rows.append(
                [c.task, c.method, c.setting, p.value, p.seeds, p.final_mean, p.final_low,
                 p.final_high, p.training_return, p.coverage, p.value == c.chosen]
            )  # fmt: skip
    write_csv(
        out / "sensitivity.csv",
        ["task", "method", "setting", "value", "seeds", "final_return_mean", "ci_low",
         "ci_high", "training_return_mean", "coverage_mean", "chosen"],
        rows,
    )  # fmt: skip
    for task in sorted({c.task for c in curves}):
        mine = [c for c in curves if c.task == task]
        slug = task_slug(task)
        unit = (coverage_unit or {}).get(task)
        fig = _figure(task, mine, unit)
        save(fig, out / f"{slug}_sensitivity.png")
        doc.figure(
            out / f"{slug}_sensitivity.png",
            f"{task}: final return (mean, 95% CI) against each strategy's setting"
            + (f"; dashed, right axis: {unit} of the strategy alone" if unit else "")
            + "; the star marks the value the tuning rule chose.",
        )
    summary = [
        [c.task, c.method, c.setting.rpartition(".")[2],
         ", ".join(f"{p.value:g}" for p in c.points), str(c.points[0].seeds),
         f"{c.chosen:g}", "" if c.default is None else f"{c.default:g}"]
        for c in curves
    ]  # fmt: skip
    doc.table(
        ["task", "method", "setting", "values tried", "seeds per value", "chosen", "default"],
        summary,
        "sensitivity.csv",
    )
    return curves


def _figure(task: str, curves: list[Sensitivity], coverage_unit: str | None) -> plt.Figure:
    """One panel per strategy: its mean final return with the 95% CI at each value of its
    setting, the chosen value starred, and (right axis, dashed) the coverage of the
    strategy alone; one legend below the panels names each mark."""
    fig, axes = plt.subplots(
        1, len(curves), figsize=(max(5.0, 3.4 * len(curves)), 3.8), dpi=100, squeeze=False,
        layout="constrained",
    )  # fmt: skip
    handles: dict[str, object] = {}
    for ax, c, colour in zip(axes[0], curves, COLOURS, strict=False):
        x = np.array([p.value for p in c.points])
        mean = np.array([p.final_mean for p in c.points])
        err = np.array([[p.final_mean - p.final_low, p.final_high - p.final_mean]
                        for p in c.points])  # fmt: skip
        bars = ax.errorbar(x, mean, yerr=err.T, color=colour, marker="o", capsize=3)
        handles.setdefault("final return: mean over seeds, 95% CI", bars)
        chosen = next(p for p in c.points if p.value == c.chosen)
        (star,) = ax.plot(
            [chosen.value], [chosen.final_mean], marker="*", markersize=14, color="black",
            linestyle="none",
        )  # fmt: skip
        handles.setdefault("value the tuning rule chose", star)
        ax.set_xscale("log")
        # The tried values as the ticks, written plainly: a log axis over about one decade
        # labels 3×10⁻², 4×10⁻², ... , which run into each other.
        ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator(x))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FixedFormatter([f"{v:g}" for v in x]))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.tick_params(axis="x", labelsize=8)
        ax.set(xlabel=setting_axis_label(c), ylabel="final evaluation return")
        ax.set_title(display_name(c.method), fontsize=10)
        cov = [p.coverage for p in c.points]
        if coverage_unit and all(v is not None for v in cov):
            twin = ax.twinx()
            (line,) = twin.plot(x, cov, color="grey", linestyle="--", marker="s", markersize=3)
            handles.setdefault(f"{coverage_unit} of the strategy alone (right axis)", line)
            twin.set_ylabel(coverage_unit, fontsize=8)
        ax.grid(alpha=0.3)
    # The entries side by side where the panels are wide enough, else one above another.
    fig.legend(
        list(handles.values()), list(handles), loc="outside lower center",
        ncol=len(handles) if len(curves) >= 3 else 1, fontsize=8, frameon=False,
    )  # fmt: skip
    fig.suptitle(f"{task}: final return against each strategy's setting", fontsize=10)
    for ax in axes[0]:
        _thin_tick_labels(ax)
    return fig


def _thin_tick_labels(ax: plt.Axes) -> None:
    """Label every second, third, ... tried value, the ticks kept, until no two x tick
    labels of ``ax`` overlap as drawn: values close on a log axis (0.0004, 0.00126) have
    labels wider than the way between them."""
    values = list(ax.xaxis.get_major_locator().tick_values(0, 1))
    texts = [f"{v:g}" for v in values]
    renderer = ax.figure.canvas.get_renderer()
    for every in range(1, len(values) + 1):
        shown = [t if i % every == 0 else "" for i, t in enumerate(texts)]
        ax.xaxis.set_major_formatter(matplotlib.ticker.FixedFormatter(shown))
        ax.figure.canvas.draw()  # lays the figure out as saved, so the extents are final
        boxes = [t.get_window_extent(renderer) for t in ax.get_xticklabels() if t.get_text()]
        if not any(a.overlaps(b) for a, b in itertools.pairwise(boxes)):
            return


def setting_axis_label(curve: Sensitivity) -> str:
    """The varied setting's name with its unit where the strategy declares one:
    ``sigma (action units)``."""
    # Imported here, as in _default: the strategies' declarations are needed only here.
    from polyrl.explore import explorer_names
    from polyrl.explore.base import params_class
    from polyrl.explore.params import declared

    section, _, key = curve.setting.partition(".")
    unit = ""
    strategy = curve.method.partition(" + ")[0]
    if section == "explorer" and strategy in explorer_names():
        setting = declared(params_class(strategy)).get(key)
        unit = setting.unit if setting is not None else ""
    return f"{key.rpartition('.')[2]} ({unit})" if unit else key.rpartition(".")[2]


def _method(run: RunRecord) -> str:
    inner = run.config.get("explorer", {}).get("strategy")
    return run.label + (f" ({inner})" if run.explorer == "warmup" and inner else "")


def _default(run: RunRecord, setting: str) -> float | None:
    section, _, key = setting.partition(".")
    if section != "explorer":
        return None
    from polyrl.settings.schema import explorer_params

    value = explorer_params(run.explorer).get(key)
    return float(value) if isinstance(value, int | float) else None
