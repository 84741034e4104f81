"""A report's sensitivity section: the final return of a strategy against the settings
its runs vary, and the configuration a tuning rule picks.

Runs of one strategy and learner on one task whose configs differ in one or more numeric
settings (a sweep over a noise σ, or a joint axis that sets a chain's persistence length
and its step together) form a sensitivity curve. A point of it is one configuration: the
tuple of the varied settings' values. Each configuration gets its mean final return with
a 95% bootstrap CI, the mean return of its training episodes, and, where the caller
measured it, the state coverage of the strategy alone at that configuration. The
configuration chosen is the one with the highest mean final return; a tie is broken by
the higher mean training return (the reward found while exploring), a tie on both by the
strategy's default configuration (every varied setting at its default), else the smallest
configuration (its tuple compared in order). The same rule and the same number of
configurations for every strategy make an equal tuning budget, however many settings
each configuration sets.

A strategy reads its configurations on its own axes (``StrategyParams.tuning_axes``):
the first-form chain's (Lp, b0) as its persistence Lp / b0 in steps and its step b0, the
terms its tuning study was laid out in; the CSV gives both, and the figure draws the last
axis along x with one line per value of the others.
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

from polyrl.explore import explorer_names
from polyrl.explore.base import params_class
from polyrl.explore.params import StrategyParams, axis_unit, declared
from polyrl.reporting.coverage_section import coverage_measure
from polyrl.reporting.document import Document
from polyrl.reporting.exploration_runs import ExplorationRecord, params_key
from polyrl.reporting.method_names import display_name
from polyrl.reporting.methods import setting_items
from polyrl.reporting.outputs import save, task_slug, write_csv
from polyrl.reporting.run_records import RunRecord
from polyrl.reporting.statistics import mean_band
from polyrl.reporting.style import COLOURS, MARKERS

# One configuration of a curve: its varied settings' values, in the order of its settings.
Configuration = tuple[float, ...]


@dataclass(frozen=True)
class SensitivityPoint:
    """One configuration of the varied settings: its runs' statistics."""

    # The configuration (``sensitivities`` always gives a tuple); a lone number stands for
    # the value of a one-setting configuration, which ``tuned_value`` reads the same.
    value: Configuration | float
    seeds: int
    final_mean: float
    final_low: float
    final_high: float
    training_return: float
    coverage: float | None  # mean coverage of the strategy alone; None if not measured


@dataclass(frozen=True)
class Sensitivity:
    """One strategy's curve on one task, and the configuration the tuning rule chose."""

    task: str
    method: str  # strategy + learner (+ warm-up strategy)
    settings: tuple[str, ...]  # section.key of each varied setting, sorted
    default: Configuration | None  # None where some varied setting has no default
    points: list[SensitivityPoint]
    chosen: Configuration

    def reading(self, value: Configuration) -> dict[str, float]:
        """``value`` on the strategy's tuning axes (``StrategyParams.tuning_axes``): axis
        name -> its value, the last axis the figure's x."""
        names = [_name(s) for s in self.settings]
        return _params(self).tuning_axes(dict(zip(names, value, strict=True)))

    def reading_text(self, value: Configuration) -> str:
        """``persistence_steps=5, step_size=0.004``: the reading as the CSV writes it."""
        return ", ".join(f"{axis}={v:g}" for axis, v in self.reading(value).items())


def sensitivities(
    by_task: dict[str, list[RunRecord]],
    coverage: dict[tuple[str, str, Configuration], float] | None = None,
) -> list[Sensitivity]:
    """Every (task, method) whose runs vary in one or more numeric settings, in sorted
    order.

    Args:
        by_task: task -> its runs.
        coverage: (task, method, configuration) -> mean coverage of the strategy alone,
            where measured (``strategy_coverage``).
    """
    out = []
    for task in sorted(by_task):
        pairs: dict[str, list[RunRecord]] = defaultdict(list)
        for r in by_task[task]:
            pairs[_method(r)].append(r)
        for method, runs in sorted(pairs.items()):
            varied = varied_settings(runs)
            if varied is None:
                continue
            by_configuration: dict[Configuration, list[RunRecord]] = defaultdict(list)
            for r in runs:
                by_configuration[_configuration(r, varied)].append(r)
            if len(by_configuration) < 2:
                continue
            points = []
            for value, rs in sorted(by_configuration.items()):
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
            defaults = [_default(runs[0], s) for s in varied]
            default = None if None in defaults else tuple(defaults)
            chosen = tuned_value(points, default)
            out.append(Sensitivity(task, method, varied, default, points, chosen))
    return out


def varied_settings(runs: list[RunRecord]) -> tuple[str, ...] | None:
    """Every setting (``section.key``) that differs between ``runs``, sorted; None where
    none differs or any that differs is not numeric (a curve needs numbers to order)."""
    items = [setting_items(r) for r in runs]
    keys = set().union(*items)
    varying = tuple(k for k in sorted(keys) if len({repr(s.get(k)) for s in items}) > 1)
    numeric = all(
        isinstance(s.get(k), int | float) and not isinstance(s.get(k), bool)
        for k in varying
        for s in items
    )
    return varying if varying and numeric else None


def tuned_value(
    points: list[SensitivityPoint], default: Configuration | float | None
) -> Configuration | float:
    """The tuning rule (see the module docstring): the configuration it picks among
    ``points``, as the points give it (a lone number for a one-setting point given so)."""

    def rank(p: SensitivityPoint) -> tuple[float, float]:
        found = p.training_return if math.isfinite(p.training_return) else -math.inf
        return (p.final_mean, found)

    best = max(rank(p) for p in points)
    tied = [p.value for p in points if rank(p) == best]
    at_default = [v for v in tied if default is not None and _same(v, default)]
    # The default as the points give it, not as the caller wrote it: a chosen value must
    # be one of the points, to the bit, for the CSV's chosen column and the star.
    return at_default[0] if at_default else min(tied)


def _same(a: Configuration | float, b: Configuration | float) -> bool:
    """Whether two configurations are one, to float rounding."""
    a_, b_ = _as_tuple(a), _as_tuple(b)
    return len(a_) == len(b_) and all(math.isclose(x, y) for x, y in zip(a_, b_, strict=True))


def _as_tuple(value: Configuration | float) -> Configuration:
    return value if isinstance(value, tuple) else (value,)


def strategy_coverage(
    by_task: dict[str, list[RunRecord]], explorations: list[ExplorationRecord]
) -> tuple[dict[tuple[str, str, Configuration], float], dict[str, str], str]:
    """The state coverage of each sensitivity point's strategy alone: the mean over the
    seeds of the exploration runs (``polyrl.experiments.study``'s coverage runs) with that
    point's task, strategy and parameters; a point without them is not measured.

    Returns:
        (task, method, configuration) -> mean coverage, task -> the coverage's unit, and a
        note of what was measured (steps and seeds).
    """
    by_setting: dict[tuple[str, str, str], list[ExplorationRecord]] = defaultdict(list)
    for e in explorations:
        by_setting[e.setting].append(e)
    measured, units, budgets = {}, {}, set()
    for c in sensitivities(by_task):
        for p in c.points:
            run = next(
                r for r in by_task[c.task]
                if _method(r) == c.method and _configuration(r, c.settings) == p.value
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
    coverage: dict[tuple[str, str, Configuration], float] | None = None,
    coverage_unit: dict[str, str] | None = None,
    coverage_note: str = "",
) -> list[Sensitivity]:
    """The sensitivity heading, figure, table and sensitivity.csv, where any run set varies
    one or more settings; nothing when none does. Returns the curves."""
    curves = sensitivities(by_task, coverage)
    if not curves:
        return curves
    doc.heading("Sensitivity to each strategy's setting")
    doc.paragraph(
        "Each strategy's runs differ in one setting, or in several set together; a "
        "configuration is the tuple of the varied settings' values. For each configuration: "
        "the mean final evaluation return over its seeds with a 95% bootstrap CI, the mean "
        "return of its training episodes, and (where measured) the state coverage of the "
        "strategy alone at that configuration"
        f"{f' ({coverage_note})' if coverage and coverage_note else ''}. "
        "The tuning rule picks the configuration with the highest mean final return, then "
        "the highest mean training return, then the strategy's default (every varied "
        "setting at its default), then the smallest configuration. "
        f"{_budget_sentence(curves)}"
        + (
            " Where several settings vary together, a configuration is read on the "
            "strategy's own axes (the CSV's axes column; the first-form chain's Lp and b0 "
            "as its persistence Lp / b0 in steps and its step b0), and its panel has one "
            "line per value of every axis but the last."
            if _any_joint(curves)
            else ""
        )
    )
    rows = []
    for c in curves:
        for p in c.points:
            rows.append(
                [c.task, c.method, ", ".join(c.settings), ", ".join(str(v) for v in p.value),
                 c.reading_text(p.value), p.seeds, p.final_mean, p.final_low, p.final_high,
                 p.training_return, p.coverage, p.value == c.chosen]
            )  # fmt: skip
    write_csv(
        out / "sensitivity.csv",
        ["task", "method", "setting", "value", "axes", "seeds", "final_return_mean", "ci_low",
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
            + ("; one line per value of the other axes" if _any_joint(mine) else "")
            + (f"; dashed, right axis: {unit} of the strategy alone" if unit else "")
            + "; the star marks the configuration the tuning rule chose.",
        )
    summary = [
        [c.task, c.method, ", ".join(_name(s) for s in c.settings),
         ", ".join(_configuration_text(p.value) for p in c.points), str(c.points[0].seeds),
         c.reading_text(c.chosen), "" if c.default is None else c.reading_text(c.default)]
        for c in curves
    ]  # fmt: skip
    doc.table(
        ["task", "method", "setting", "values tried", "seeds per value", "chosen", "default"],
        summary,
        "sensitivity.csv",
    )
    return curves


def _budget_sentence(curves: list[Sensitivity]) -> str:
    """What the curves' tuning budgets were: equal only where every strategy tried as many
    configurations on as many seeds, which the paragraph must not claim otherwise."""
    tried = sorted({len(c.points) for c in curves})
    seeds = sorted({p.seeds for c in curves for p in c.points})
    if len(tried) == 1 and len(seeds) == 1:
        return (
            f"Every strategy tried the same number of configurations ({tried[0]}), each "
            f"on {seeds[0]} seed(s): an equal tuning budget."
        )
    return (
        f"The strategies tried {_span(tried)} configurations on {_span(seeds)} seed(s) "
        "each: their tuning budgets differ."
    )


def _span(counts: list[int]) -> str:
    """``9`` for one count, ``5-9`` for several (sorted)."""
    return str(counts[0]) if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"


def _configuration_text(value: Configuration) -> str:
    """``0.05`` for one setting, ``(0.02, 0.004)`` for several: the values as given."""
    text = ", ".join(f"{v:g}" for v in value)
    return f"({text})" if len(value) > 1 else text


def _any_joint(curves: list[Sensitivity]) -> bool:
    return any(len(c.reading(c.points[0].value)) > 1 for c in curves)


def _figure(task: str, curves: list[Sensitivity], coverage_unit: str | None) -> plt.Figure:
    """One panel per strategy: its mean final return with the 95% CI at each value of its
    last tuning axis (x), one line per value of its other axes, the chosen configuration
    starred, and (right axis, dashed) the coverage of the strategy alone; one legend below
    the panels names each mark."""
    fig, axes = plt.subplots(
        1, len(curves), figsize=(max(5.0, 3.4 * len(curves)), 3.8), dpi=100, squeeze=False,
        layout="constrained",
    )  # fmt: skip
    handles: dict[str, object] = {}
    joint = _any_joint(curves)
    for ax, c, colour in zip(axes[0], curves, COLOURS, strict=False):
        readings = [c.reading(p.value) for p in c.points]
        *others, x_axis = readings[0]
        # One line per value of the axes before the last: a one-axis curve is one line.
        lines: dict[tuple[float, ...], list[int]] = defaultdict(list)
        for i, r in enumerate(readings):
            lines[tuple(r[a] for a in others)].append(i)
        measured = coverage_unit and all(p.coverage is not None for p in c.points)
        twin = ax.twinx() if measured else None
        for n, (key, indices) in enumerate(sorted(lines.items())):
            indices.sort(key=lambda i: readings[i][x_axis])
            shown = [c.points[i] for i in indices]
            x = np.array([readings[i][x_axis] for i in indices])
            mean = np.array([p.final_mean for p in shown])
            err = np.array([[p.final_mean - p.final_low, p.final_high - p.final_mean]
                            for p in shown])  # fmt: skip
            # A one-axis curve keeps its panel's colour; the lines of a joint one differ.
            if others:
                line_colour, marker = COLOURS[n % len(COLOURS)], MARKERS[n % len(MARKERS)]
                label, coverage_colour = _line_label(c, others, key), line_colour
            else:
                line_colour, marker = colour, "o"
                label, coverage_colour = "final return: mean over seeds, 95% CI", "grey"
            bars = ax.errorbar(x, mean, yerr=err.T, color=line_colour, marker=marker, capsize=3)
            handles.setdefault(label, bars)
            if twin is not None:
                (cov,) = twin.plot(
                    x, [p.coverage for p in shown], color=coverage_colour, linestyle="--",
                    marker="s", markersize=3,
                )  # fmt: skip
                handles.setdefault(f"{coverage_unit} of the strategy alone (right axis)", cov)
        chosen = next(p for p in c.points if p.value == c.chosen)
        (star,) = ax.plot(
            [c.reading(c.chosen)[x_axis]], [chosen.final_mean], marker="*", markersize=14,
            color="black", linestyle="none",
        )  # fmt: skip
        handles.setdefault(f"{'configuration' if joint else 'value'} the tuning rule chose", star)
        tried = sorted({r[x_axis] for r in readings})
        ax.set_xscale("log")
        # The tried values as the ticks, written plainly: a log axis over about one decade
        # labels 3×10⁻², 4×10⁻², ... , which run into each other.
        ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator(tried))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FixedFormatter([f"{v:g}" for v in tried]))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.tick_params(axis="x", labelsize=8)
        ax.set(xlabel=axis_label(c, x_axis), ylabel="final evaluation return")
        ax.set_title(display_name(c.method), fontsize=10)
        if twin is not None:
            twin.set_ylabel(coverage_unit, fontsize=8)
        ax.grid(alpha=0.3)
    # The entries side by side where the panels are wide enough, else one above another.
    _fit_legend(fig, handles, len(handles) if len(curves) >= 3 else 1)
    what = "settings" if joint else "setting"
    fig.suptitle(f"{task}: final return against each strategy's {what}", fontsize=10)
    for ax in axes[0]:
        _thin_tick_labels(ax)
    return fig


def _fit_legend(fig: plt.Figure, handles: dict[str, object], columns: int) -> None:
    """The figure's legend below its panels in ``columns`` columns, or fewer until it fits
    the canvas: a joint curve's lines add entries that one row of three panels cannot
    hold side by side."""
    for ncol in range(columns, 0, -1):
        legend = fig.legend(
            list(handles.values()), list(handles), loc="outside lower center", ncol=ncol,
            fontsize=8, frameon=False,
        )  # fmt: skip
        fig.canvas.draw()  # the constrained layout places the legend as saved
        box = legend.get_window_extent(fig.canvas.get_renderer())
        if ncol == 1 or (box.x0 >= fig.bbox.x0 and box.x1 <= fig.bbox.x1):
            return
        legend.remove()


def _line_label(curve: Sensitivity, axes: list[str], key: tuple[float, ...]) -> str:
    """``persistence_steps = 5 steps``: the values of the axes one line holds, with units."""
    params = _params(curve)
    parts = []
    for axis, value in zip(axes, key, strict=True):
        unit = axis_unit(params, axis)
        parts.append(f"{axis} = {value:g}{f' {unit}' if unit else ''}")
    return ", ".join(parts)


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


def axis_label(curve: Sensitivity, axis: str) -> str:
    """A tuning axis's name with its unit where the strategy declares one:
    ``sigma (action units)``, ``persistence_steps (steps)``."""
    unit = axis_unit(_params(curve), axis)
    return f"{axis} ({unit})" if unit else axis


def _params(curve: Sensitivity) -> type[StrategyParams]:
    """The params class whose ``tuning_axes`` reads ``curve``: its strategy's where every
    varied setting is one of the strategy's parameters, else the base, which reads each
    setting as given."""
    strategy = curve.method.partition(" + ")[0]
    own = strategy in explorer_names() and all(
        s.startswith("explorer.") and _name(s) in declared(params_class(strategy))
        for s in curve.settings
    )
    return params_class(strategy) if own else StrategyParams


def _name(setting: str) -> str:
    """A setting's own name, its section left out: ``explorer.sigma`` -> ``sigma``."""
    return setting.rpartition(".")[2]


def _configuration(run: RunRecord, settings: tuple[str, ...]) -> Configuration:
    items = setting_items(run)
    return tuple(float(items[s]) for s in settings)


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
