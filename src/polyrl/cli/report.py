"""Build a report from run and sweep directories: learning curves, action heatmaps, state
coverage, chain diagnostics and rliable aggregates, as report.md and a self-contained
report.html with the PNG figures and the CSV data behind them."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from polyrl.checks import require_int_at_least, require_output_dir
from polyrl.reporting.run_identity import conflict_message


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("paths", nargs="+", type=Path, help="run directories and sweep directories")
    # A string, not a Path: Path("") would turn an empty --out into the current folder.
    p.add_argument("--out", default="report", help="output folder")
    p.add_argument(
        "--success-threshold",
        action="append",
        metavar="TASK=VALUE",
        help="a task's success threshold: a run reached it when its return is at least "
        "VALUE (repeat for several tasks; over polyrl's own, return > 0 on the sparse "
        "tasks and the mazes)",
    )
    p.add_argument(
        "--final-evaluations",
        type=int,
        default=1,
        metavar="K",
        help="a run's final score: the mean of its last K evaluations, all of a run's where "
        "it has fewer (default 1: the last evaluation alone); runs.csv keeps the last "
        "beside it",
    )


def run(args: argparse.Namespace) -> int:
    # Imported here, not at the top: `polyrl --help` builds every command's options and
    # must not wait for matplotlib.
    from polyrl.reporting.build import build_report
    from polyrl.reporting.success import parse_success_thresholds

    out = require_output_dir("--out", args.out)
    thresholds = parse_success_thresholds(args.success_threshold)  # refused: ValueError
    # Refused before the folder is made: nothing is written for a bad K.
    require_int_at_least("--final-evaluations", args.final_evaluations, 1)
    report = build_report(
        list(args.paths), out, success_thresholds=thresholds,
        final_evaluations=args.final_evaluations,
    )  # fmt: skip
    for path, reason in report.skipped:
        print(f"polyrl report: skipped {path}: {reason}", file=sys.stderr)
    for path, reason in report.not_compared:
        print(f"polyrl report: not compared {path}: {reason}", file=sys.stderr)
    for copy, kept in report.duplicates:
        print(f"counted once: {copy} duplicates {kept} (same config, seed and results)")
    for group in report.conflicts:
        print(f"polyrl report: warning: {conflict_message(group)}", file=sys.stderr)
    print(f"report: {report.html} (and {report.markdown})")
    return 0
