"""A study: a suite's training runs and, where the suite asks for them, its coverage runs
(each strategy alone, ``[coverage]``), all executed as one sweep so that every core works
on whichever comes next; then the command lines a report gives beside each run.

A coverage run is one strategy with the parameters of the suite's runs of it, driven alone
for the ``[coverage]`` steps on one of seeds 0 .. seeds-1 (the streams ``polyrl explore
--seed k`` uses), written as a run directory of its own (``polyrl.training.exploration_run``)
beside the training runs.
"""

from __future__ import annotations

import dataclasses
import shlex
from pathlib import Path

from polyrl.experiments.grid import RunPoint, run_name
from polyrl.experiments.runner import Execution, SweepSummary, run_grid
from polyrl.experiments.suites import SuiteRuns
from polyrl.settings.explore_config import ExploreConfig
from polyrl.settings.schema import explorer_params

# Strategies that have no walk of their own to measure: a warm-up is another strategy's
# walk, gSDE lives inside SAC's policy, VIME is a bonus on the learner's rewards (its
# actions are its inner noise's), none does nothing.
NOT_MEASURED = ("warmup", "gsde", "vime", "none")
COVERAGE_PREFIX = "coverage"


def coverage_points(runs: list[RunPoint], steps: int, seeds: int) -> list[RunPoint]:
    """The coverage runs of a study of ``runs``: each distinct (task, strategy,
    parameters) of them, ``steps`` steps on each of seeds 0 .. seeds-1; none where
    ``steps`` is 0."""
    if steps <= 0:
        return []
    points: dict[str, RunPoint] = {}
    for run in runs:
        loop = run.config.loop
        if loop.explorer in NOT_MEASURED:
            continue
        params = dataclasses.asdict(run.config.explorer)
        defaults = explorer_params(loop.explorer)
        point = {"env": loop.env, "explorer": loop.explorer}
        point |= {f"explorer.{k}": v for k, v in params.items() if v != defaults[k]}
        for seed in range(seeds):
            config = ExploreConfig(
                env=loop.env, explorer=loop.explorer, params=run.config.explorer,
                steps=steps, seed=seed, env_kwargs=dict(loop.env_kwargs), wrappers=loop.wrappers,
            )  # fmt: skip
            name = f"{COVERAGE_PREFIX}__{run_name({**point, 'seed': seed})}"
            points.setdefault(name, RunPoint(name, {**point, "seed": seed}, config))
    return list(points.values())


def run_study(
    runs: list[RunPoint], coverage: tuple[int, int], source: Path, out: Path, execution: Execution
) -> SweepSummary:
    """Train ``runs`` (expanded from the suite or sweep file ``source``) and take their
    coverage runs (``coverage``: steps and seeds; 0 steps: none) in the study directory
    ``out``; rerunning skips what is done and resumes what was interrupted."""
    points = [*runs, *coverage_points(runs, *coverage)]
    return run_grid(out, points, source, execution)


def study_run_names(suite: SuiteRuns) -> list[str]:
    """The names of the study's runs in its directory: the suite's, then its coverage
    runs'."""
    coverage = coverage_points(suite.runs, suite.coverage_steps, suite.coverage_seeds)
    return [p.name for p in (*suite.runs, *coverage)]


def run_suite_study(suite: SuiteRuns, out: Path, execution: Execution) -> SweepSummary:
    """``run_study`` of a benchmark suite at its budget, its ``[coverage]`` table's runs
    included."""
    coverage = (suite.coverage_steps, suite.coverage_seeds)
    return run_study(suite.runs, coverage, suite.path, out, execution)


def study_command(suite: SuiteRuns, steps: int | None) -> list[str]:
    """The command line of the study of ``suite`` (without --only and --out)."""
    command = ["polyrl", "benchmark", suite.name, "--budget", suite.budget]
    command += [arg for task in suite.tasks for arg in ("--task", task)]
    command += [arg for file in suite.settings for arg in ("--settings", str(file))]
    return [*command, "--seeds", str(suite.seeds), *(["--steps", str(steps)] if steps else [])]


def reproduce_commands(suite: SuiteRuns, steps: int | None) -> dict[str, str]:
    """Run name -> the command that trains that run of the study again, into a study
    folder of its own (the same seed on the same machine gives the same run)."""
    out = f"reproduce/{suite.name}-{suite.budget}"
    command = study_command(suite, steps)
    return {r.name: shlex.join([*command, "--only", r.name, "--out", out]) for r in suite.runs}
