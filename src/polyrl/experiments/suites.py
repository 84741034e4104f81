"""Named benchmark suites: data files in the package (``suite_files/NAME.toml``).

A suite is a set of tasks, the parts of its grid (each a sweep file's ``[base]`` and
``[grid]``, see ``polyrl.experiments.sweep_file``) and its budgets:

    description = "the sparse MuJoCo tasks of the later PolyRL paper"
    env = ["polyrl/SparseHopper-v0", "polyrl/SparseAnt-v0"]   # an axis of every part

    [budget.small]                 # seeds, the preset, and [base] values
    description = "fits a 2-core machine"
    seeds = 5                      # seeds first_seed .. first_seed + seeds - 1
    first_seed = 0                 # the default; a tuning study takes others
    preset = "fast"
    steps = 20000
    include = ["tuned-small"]      # settings/NAME.toml files, their [base] values under
                                   # the budget's own, so suites share one tuned choice
    [budget.small.agent]
    hidden_sizes = [64, 64]
    [budget.small.explorer.gaussian]   # a strategy's own values at this budget
    sigma = 0.4

    [coverage]                     # optional: the report measures each strategy alone
    steps = 20000                  # at each of its settings, for this many steps
    seeds = 3                      # on each of seeds 0 .. seeds-1

    [report]                       # optional: how `polyrl benchmark` reports the suite
    final_evaluations = 3          # a run's final score: the mean of its last 3
                                   # evaluations (default 1, the last alone)
    primary = { method = "polyrl + ddpg", against = "gaussian + ddpg" }
                                   # the comparison chosen before the runs, the methods
                                   # as the report labels them; every other is secondary
    apart = ["polyrl/SparseHopper-v0"]   # the tuning task: reported in a section of its
                                   # own, out of the pooled primary comparison and the
                                   # across-task aggregates

    [[part]]                       # DDPG with each strategy
    name = "ddpg"
    budgets = ["small", "paper"]   # the budgets it runs at (default: every one)
    [part.grid]
    explorer = ["polyrl", "gaussian"]
    agent = ["ddpg"]

A part's runs are every task × its grid × the seeds. Each run's config is the budget's
preset, then the part's ``[base]``, then the budget's values (its included settings files
in order, then its own values on top: steps, evaluation, learner sizes), which override the
part's so that one budget sizes every part alike.

The ``[report]`` table is checked when the suite loads: ``primary`` names two of the
methods the suite's runs at the budget make, as the report labels them
(``polyrl.experiments.method_labels``: strategy + learner, ``warmup + sac
(strategy=uniform)``), and ``apart`` tasks of its ``env``; an unknown one is refused with
the nearest valid names. The primary comparison is declared in the file, before any run,
so that the report's one confirmatory comparison is not chosen on the results it is then
read from (``polyrl.reporting.primary_comparison``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from polyrl.checks import require_int_at_least, unknown_name_message
from polyrl.experiments.grid import RunPoint, expand
from polyrl.experiments.method_labels import method_labels
from polyrl.experiments.sweep_file import parse_sweep
from polyrl.settings.toml_file import read_toml

SUITE_DIR = Path(__file__).with_name("suite_files")
# Settings files a budget may include: [base] values that several suites share.
SETTINGS_DIR = SUITE_DIR / "settings"
TOP_KEYS = ("description", "env", "budget", "coverage", "report", "part")
COVERAGE_KEYS = ("steps", "seeds")
REPORT_KEYS = ("final_evaluations", "primary", "apart")
PRIMARY_KEYS = ("method", "against")
PART_KEYS = ("name", "budgets", "base", "grid")
# A budget's own keys; the others are [base] values (loop settings, [agent], [explorer]).
BUDGET_KEYS = ("description", "seeds", "first_seed", "preset", "include")
SUITE_AXES = ("env", "seed")  # the suite gives these axes; a part's grid may not


@dataclass(frozen=True)
class SuiteReport:
    """A suite file's ``[report]`` table: how the report of its runs reads them.

    Attributes:
        final_evaluations: a run's final score is the mean of its last this many
            evaluations (1: the last alone).
        primary: (method, against), the comparison declared before the runs, methods as
            the report labels them; None where the file declares none.
        apart: the tasks reported apart (the tuning task), out of the pooled primary
            comparison and the across-task aggregates.
    """

    final_evaluations: int = 1
    primary: tuple[str, str] | None = None
    apart: tuple[str, ...] = ()


@dataclass(frozen=True)
class SuiteRuns:
    """A suite at one budget: what it is and every run of it.

    Attributes:
        name, path, description: the suite, its file and its one-line description.
        budget, budget_description: the budget's name and what it says of itself.
        seeds: seeds per cell (seeds first_seed .. first_seed + seeds - 1).
        first_seed: the first of them; a tuning study's are disjoint from a suite's.
        envs: the tasks.
        runs: every run, in a stable order, names unique across the parts.
        coverage_steps, coverage_seeds: the [coverage] table (0 steps: none), for the
            report's measure of each strategy alone.
        settings: the settings files given beside the budget's own (``load_suite``).
        tasks: the tasks ``select_tasks`` kept, where it was asked (``--task``); empty:
            the suite's every task.
        report: the ``[report]`` table, validated against the runs and tasks.
    """

    name: str
    path: Path
    description: str
    budget: str
    budget_description: str
    seeds: int
    first_seed: int
    envs: list[str]
    runs: list[RunPoint]
    coverage_steps: int = 0
    coverage_seeds: int = 0
    settings: tuple[Path, ...] = ()  # settings files laid over the budget's (``load_suite``)
    tasks: tuple[str, ...] = ()
    report: SuiteReport = SuiteReport()


def suite_names() -> list[str]:
    """The suites shipped with polyrl, sorted."""
    return sorted(p.stem for p in SUITE_DIR.glob("*.toml"))


def suite_path(name: str) -> Path:
    """The file of suite ``name``; a ValueError names the suites for an unknown one."""
    if name not in suite_names():
        raise ValueError(unknown_name_message("suite", name, suite_names()))
    return SUITE_DIR / f"{name}.toml"


def budget_names(name: str) -> list[str]:
    """The budgets suite ``name`` offers, in file order."""
    return list(_read(suite_path(name))[1])


def load_suite(
    name: str,
    budget: str = "small",
    *,
    seeds: int | None = None,
    steps: int | None = None,
    settings: Sequence[str | Path] = (),
) -> SuiteRuns:
    """Suite ``name`` at ``budget``, every run expanded and validated.

    Args:
        name: a suite of ``suite_names()``.
        budget: one of the suite's budgets (``budget_names(name)``).
        seeds: seeds per cell in place of the budget's, >= 1.
        steps: env steps per run in place of the budget's, >= 1.
        settings: settings files (TOML, as ``settings/NAME.toml``: a tune's
            ``chosen.toml``, say) laid over the budget's included ones, in order, under
            the budget's own values.

    Raises:
        ValueError: naming the unknown suite or budget (with the valid ones), the bad
            override, or the first invalid point of the suite file.
    """
    path = suite_path(name)
    data, budgets = _read(path)
    if budget not in budgets:
        raise ValueError(f"suite {name!r}: " + unknown_name_message("budget", budget, budgets))
    chosen = budgets[budget]
    where = f"suite file {str(path)!r} [budget.{budget}]"
    n_seeds = require_int_at_least(
        "--seeds" if seeds is not None else f"{where} seeds",
        chosen.get("seeds") if seeds is None else seeds,
        1,
    )
    first_seed = require_int_at_least(f"{where} first_seed", chosen.get("first_seed", 0), 0)
    overlay = _budget_values(chosen, where, [Path(f) for f in settings])
    if steps is not None:
        overlay["steps"] = require_int_at_least("--steps", steps, 1)
    envs = data.get("env")
    if not isinstance(envs, list) or not envs or not all(isinstance(e, str) for e in envs):
        raise ValueError(f"suite file {str(path)!r}: env must be a non-empty list of task ids")
    last_seed = first_seed + n_seeds
    runs: dict[str, RunPoint] = {}
    for index, part in enumerate(_parts(data, path)):
        part_where = f"suite file {str(path)!r} part {part.get('name', index + 1)!r}"
        if budget not in _part_budgets(part, budgets, part_where):
            continue
        grid = dict(part.get("grid", {}))
        for axis in SUITE_AXES:
            if axis in grid:
                raise ValueError(
                    f"{part_where}: the suite gives the {axis!r} axis; remove it from [grid]"
                )
        sweep = {
            "preset": chosen.get("preset", "fast"),
            "base": _overlay(part.get("base", {}), overlay),
            "grid": {"env": envs, **grid, "seed": {"start": first_seed, "stop": last_seed}},
        }
        for run in expand(parse_sweep(sweep, path, part_where)):
            if run.name in runs:
                raise ValueError(f"{part_where}: run {run.name!r} is also in an earlier part")
            runs[run.name] = run
    coverage = data.get("coverage", {})
    for key in coverage:
        if key not in COVERAGE_KEYS:
            raise ValueError(
                f"suite file {str(path)!r} [coverage]: "
                + unknown_name_message("key", key, COVERAGE_KEYS)
            )
    return SuiteRuns(
        name=name,
        path=path,
        description=str(data.get("description", "")),
        budget=budget,
        budget_description=str(chosen.get("description", "")),
        seeds=n_seeds,
        first_seed=first_seed,
        envs=list(envs),
        runs=list(runs.values()),
        coverage_steps=require_int_at_least(
            f"suite file {str(path)!r} [coverage] steps", coverage.get("steps", 0), 0
        ),
        coverage_seeds=require_int_at_least(
            f"suite file {str(path)!r} [coverage] seeds", coverage.get("seeds", 3), 1
        ),
        settings=tuple(Path(f) for f in settings),
        report=_report_table(data.get("report", {}), path, list(envs), list(runs.values())),
    )


def suite_methods(runs: list[RunPoint]) -> list[str]:
    """The methods ``runs`` make, sorted, as a report labels them: each task's runs
    labelled as the report's section of that task labels them (``method_labels``)."""
    labels: set[str] = set()
    for env in dict.fromkeys(r.config.loop.env for r in runs):
        on_env = [r.config for r in runs if r.config.loop.env == env]
        labels.update(
            method_labels([(f"{c.loop.explorer} + {c.loop.agent}", c.to_dict()) for c in on_env])
        )
    return sorted(labels)


def _report_table(table: Any, path: Path, envs: list[str], runs: list[RunPoint]) -> SuiteReport:
    """The ``[report]`` table, each name checked against the suite's own methods and
    tasks."""
    where = f"suite file {str(path)!r} [report]"
    if not isinstance(table, dict):
        raise ValueError(f"{where} must be a table, got {table!r}")
    for key in table:
        if key not in REPORT_KEYS:
            raise ValueError(f"{where}: " + unknown_name_message("key", key, REPORT_KEYS))
    final = require_int_at_least(f"{where} final_evaluations", table.get("final_evaluations", 1), 1)
    primary = None
    if "primary" in table:
        given = table["primary"]
        if (
            not isinstance(given, dict)
            or sorted(given) != sorted(PRIMARY_KEYS)
            or not all(isinstance(v, str) for v in given.values())
        ):
            raise ValueError(
                f'{where} primary must be {{ method = "...", against = "..." }}, two method '
                f"names, got {given!r}"
            )
        methods = suite_methods(runs)
        for key in PRIMARY_KEYS:
            if given[key] not in methods:
                raise ValueError(
                    f"{where} primary {key}: " + unknown_name_message("method", given[key], methods)
                )
        if given["method"] == given["against"]:
            raise ValueError(f"{where} primary compares {given['method']!r} with itself")
        primary = (given["method"], given["against"])
    apart = table.get("apart", [])
    if not isinstance(apart, list) or not all(isinstance(t, str) for t in apart):
        raise ValueError(f"{where} apart must be a list of the suite's tasks, got {apart!r}")
    for task in apart:
        if task not in envs:
            raise ValueError(f"{where} apart: " + unknown_name_message("task", task, envs))
    return SuiteReport(final, primary, tuple(dict.fromkeys(apart)))


def select_tasks(suite: SuiteRuns, tasks: list[str]) -> SuiteRuns:
    """``suite`` with only the runs on ``tasks`` (a study of some of its tasks).

    Raises:
        ValueError: naming the first task the suite does not run, with the closest ones.
    """
    for task in tasks:
        if task not in suite.envs:
            raise ValueError(
                f"suite {suite.name!r}: " + unknown_name_message("task", task, suite.envs)
            )
    kept = tuple(e for e in suite.envs if e in tasks)  # in the suite's order
    runs = [r for r in suite.runs if r.config.loop.env in kept]
    return replace(suite, runs=runs, envs=list(kept), tasks=kept)


def select_runs(suite: SuiteRuns, names: list[str]) -> SuiteRuns:
    """``suite`` with only the runs called ``names`` (to train one run of it again).

    Raises:
        ValueError: naming the first unknown run with the closest names of the suite.
    """
    known = {r.name: r for r in suite.runs}
    for name in names:
        if name not in known:
            raise ValueError(
                f"suite {suite.name!r} at budget {suite.budget!r}: "
                + unknown_name_message("run", name, list(known))
            )
    runs = [known[n] for n in dict.fromkeys(names)]
    envs = [e for e in suite.envs if any(r.config.loop.env == e for r in runs)]
    return replace(suite, runs=runs, envs=envs)


def _read(path: Path) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """The suite file's data and its budgets, top-level keys checked."""
    data = read_toml(path, "suite file")
    where = f"suite file {str(path)!r}"
    for key in data:
        if key not in TOP_KEYS:
            raise ValueError(f"{where}: " + unknown_name_message("top-level key", key, TOP_KEYS))
    budgets = data.get("budget")
    if not isinstance(budgets, dict) or not budgets:
        raise ValueError(f"{where}: no [budget.NAME] table; give at least one budget")
    return data, budgets


def settings_names() -> list[str]:
    """The settings files a suite budget may include (``settings/NAME.toml``), sorted."""
    return sorted(p.stem for p in SETTINGS_DIR.glob("*.toml"))


def _budget_values(budget: dict[str, Any], where: str, files: list[Path]) -> dict[str, Any]:
    """A budget's [base] values: its ``include`` files in order, then ``files``, then its
    own on top."""
    names = budget.get("include", [])
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise ValueError(f"{where} include must be a list of settings names, got {names!r}")
    known = settings_names()
    values: dict[str, Any] = {}
    for name in names:
        if name not in known:
            raise ValueError(f"{where} include: " + unknown_name_message("settings", name, known))
        values = _overlay(values, read_toml(SETTINGS_DIR / f"{name}.toml", "settings file"))
    for file in files:
        values = _overlay(values, read_toml(file, "settings file"))
    return _overlay(values, {k: v for k, v in budget.items() if k not in BUDGET_KEYS})


def _parts(data: dict[str, Any], path: Path) -> list[dict[str, Any]]:
    parts = data.get("part")
    if not isinstance(parts, list) or not parts:
        raise ValueError(f"suite file {str(path)!r}: no [[part]]; give at least one")
    for part in parts:
        for key in part:
            if key not in PART_KEYS:
                raise ValueError(
                    f"suite file {str(path)!r}: " + unknown_name_message("part key", key, PART_KEYS)
                )
    return parts


def _part_budgets(part: dict[str, Any], budgets: dict[str, Any], where: str) -> list[str]:
    """The budgets a part runs at: its ``budgets`` list, each one of the suite's, or all."""
    named = part.get("budgets", list(budgets))
    if not isinstance(named, list) or not all(isinstance(b, str) for b in named):
        raise ValueError(f"{where}: budgets must be a list of budget names, got {named!r}")
    for b in named:
        if b not in budgets:
            raise ValueError(f"{where}: " + unknown_name_message("budget", b, list(budgets)))
    return named


def _overlay(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """A [base] table with ``over``'s values on top; its tables ([agent], ...) key by key."""
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for key, value in over.items():
        if key in ("agent", "explorer", "env_kwargs") and isinstance(value, dict):
            out[key] = {**out.get(key, {}), **value}
        else:
            out[key] = value
    return out
