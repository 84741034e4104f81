"""Run a named benchmark suite through the sweep machinery, then write its report.

A suite (polyrl.experiments.suites; the TOML files in polyrl/experiments/suite_files/)
names its tasks, the strategies and learners compared on them, and its budgets: small
(sized for a 2-core machine) and paper (the papers' budgets). The runs land in
OUT/runs/ as a sweep's do, so running the same command again skips completed runs and
resumes interrupted ones; the report goes to OUT/report/. --dry-run lists the runs and
estimates the wall time from one short run per learner, timed now on this machine.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from polyrl.checks import require_output_dir
from polyrl.cli.sweep import add_backend_arguments, check_backend_arguments, print_summary
from polyrl.experiments.estimate import MEASURE_STEPS, Estimate, estimate_wall_time
from polyrl.experiments.store import SweepStore
from polyrl.experiments.suites import (
    SuiteRuns,
    load_suite,
    select_runs,
    select_tasks,
    suite_names,
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("suite", help=f"the suite, one of {', '.join(suite_names())}")
    p.add_argument("--budget", default="small", help="the suite's budget: small or paper")
    p.add_argument("--seeds", type=int, default=None, help="seeds per cell (default: the budget's)")
    p.add_argument(
        "--steps",
        type=int,
        default=None,
        help="env steps per run in place of the budget's (a quick look; not the study)",
    )
    p.add_argument(
        "--settings",
        action="append",
        type=Path,
        default=None,
        metavar="FILE",
        help="a settings file (TOML) laid over the budget's tuned values, as a tune's "
        "chosen.toml (polyrl tune); repeatable, later files on top",
    )
    p.add_argument(
        "--out",
        default=None,  # a string, not a Path: Path("") would be the current folder
        help="study directory (default: studies/SUITE-BUDGET)",
    )
    p.add_argument(
        "--task",
        dest="tasks",
        action="append",
        metavar="ENV",
        default=None,
        help="study only the suite's runs on this task, and report on them alone; repeatable",
    )
    p.add_argument(
        "--only",
        nargs="+",
        metavar="RUN",
        default=None,
        help="train only these runs of the suite (the names --dry-run lists; each row of "
        "the report's runs.csv gives its command)",
    )
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="list the runs and estimate the wall time from short timed runs; train nothing",
    )
    add_backend_arguments(p)


def run(args: argparse.Namespace) -> int:
    check_backend_arguments(args)
    if args.dry_run:
        return _dry_run(args)
    from polyrl.api import benchmark

    whole = _chosen_tasks(args, load_suite(
        args.suite, args.budget, seeds=args.seeds, steps=args.steps, settings=args.settings or ()
    ))  # fmt: skip
    print(_describe(whole if args.only is None else select_runs(whole, args.only)), flush=True)
    study = benchmark(
        args.suite, budget=args.budget, seeds=args.seeds, steps=args.steps, only=args.only,
        tasks=args.tasks, settings=args.settings or (), out=args.out, backend=args.backend,
        workers=args.workers, threads=args.threads, address=args.address,
        retry_failed=args.retry_failed, progress=args.progress,
    )  # fmt: skip
    print_summary(study.summary, study.path)
    if study.report is None:
        print("no completed run: no report written")
        return 1
    print(f"report: {study.report.html}")
    return 1 if study.summary.failed else 0


def _dry_run(args: argparse.Namespace) -> int:
    """List the runs and estimate the study's wall time from short runs timed now."""
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    whole = _chosen_tasks(args, load_suite(
        args.suite, args.budget, seeds=args.seeds, steps=args.steps, settings=args.settings or ()
    ))  # fmt: skip
    suite = whole if args.only is None else select_runs(whole, args.only)
    default_out = Path("studies") / f"{suite.name}-{suite.budget}"
    out = require_output_dir("--out", default_out if args.out is None else args.out)
    _list_runs(suite, SweepStore(out))
    print(f"measuring: one timed run of {MEASURE_STEPS} steps per learner ...", flush=True)
    try:
        estimate = estimate_wall_time(suite.runs, workers, args.threads)
    except RuntimeError as err:  # a timed run failed: the runs are listed, no estimate
        print(f"polyrl benchmark: no estimate: {err}", file=sys.stderr)
        return 1
    _print_estimate(estimate, args.backend)
    return 0


def _chosen_tasks(args: argparse.Namespace, suite: SuiteRuns) -> SuiteRuns:
    return suite if not args.tasks else select_tasks(suite, args.tasks)


def _describe(suite: SuiteRuns) -> str:
    return (
        f"suite {suite.name} ({suite.description}), budget {suite.budget}: "
        f"{len(suite.runs)} runs on {len(suite.envs)} task(s), {suite.seeds} seed(s) per cell"
    )


def _list_runs(suite: SuiteRuns, store: SweepStore) -> None:
    print(_describe(suite))
    if suite.budget_description:
        print(f"budget {suite.budget}: {suite.budget_description}")
    width = max(len(r.name) for r in suite.runs)
    for r in suite.runs:
        state = store.state(r.name).state if store.run_path(r.name).exists() else "pending"
        print(f"{r.name:<{width}}  {r.config.loop.steps:>9} steps  {state}")
    print(f"{len(suite.runs)} runs in {store.path} (dry run: nothing trained)")


def _print_estimate(estimate: Estimate, backend: str) -> None:
    print(f"measured now on this machine ({estimate.measured_in:.0f} s):")
    for r in estimate.rates:
        timed = " + ".join(part for part in (r.agent, r.algorithm, r.explorer) if part)
        print(
            f"  {timed} on {r.env}: {r.sps:,.0f} training env steps/s, "
            f"{r.eval_seconds:.1f} s per evaluation, {r.fixed_seconds:.1f} s of start-up and "
            f"compilation for a worker's first run of it, {r.later_fixed_seconds:.1f} s for "
            "each later one"
        )
    steps = ", ".join(f"{e} {s * 1e3:.3f} ms" for e, s in estimate.env_step_seconds.items())
    print(f"  one env step alone: {steps}")
    where = "" if backend == "local" else " (as on the local backend)"
    print(
        f"estimated wall time: {_duration(estimate.seconds)} with {estimate.workers} "
        f"run(s) at a time{where}; other load on the machine makes it longer"
    )
    share = estimate.evaluation_seconds / max(estimate.run_seconds, 1e-9)
    print(
        f"evaluation: at most {share:.0%} of the runs' time (every run's eval_episodes x "
        "eval_max_steps every eval_every steps); fewer episodes or a longer eval_every "
        "cut it"
    )


def _duration(seconds: float) -> str:
    minutes = round(seconds / 60)
    if minutes < 60:
        return f"{max(minutes, 1)} min"
    return f"{minutes // 60} h {minutes % 60:02d} min"
