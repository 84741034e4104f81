"""Search a strategy's or a learner's settings with Optuna, its trials on the sweep's
workers (local or Ray).

A tune file (TOML) names the task and budget of every trial, the tuning seeds (from 100,
disjoint from the seeds suites report), the number of trials (the same for every part)
and, for each part (a strategy and a learner), the settings it searches and their ranges.
Each part is one Optuna study (TPE, a median pruner on the evaluation curve) in TUNE_DIR/
tune.db (SQLite); running the same tune again continues it, after a kill too. The
chosen values land in TUNE_DIR/chosen.toml, which a suite takes with `polyrl benchmark
SUITE --settings TUNE_DIR/chosen.toml`; `polyrl report TUNE_DIR` draws the trials. The
file's format, with an example: docs/tuning.md (needs Optuna: pip install "polyrl[tune]").
"""

from __future__ import annotations

import argparse
from pathlib import Path

from polyrl.checks import require_output_dir
from polyrl.cli.sweep import add_backend_arguments, check_backend_arguments


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", type=Path, help="the tune file (TOML)")
    p.add_argument(
        "--out",
        default=None,  # a string, not a Path: Path("") would be the current folder
        help="tune directory (default: tunes/<file name without .toml>)",
    )
    p.add_argument(
        "--dry-run", action="store_true", help="show the parts and their search; train nothing"
    )
    add_backend_arguments(p, retry=False)


def run(args: argparse.Namespace) -> int:
    check_backend_arguments(args)
    from polyrl.experiments.tune_file import load_tune
    from polyrl.experiments.tuning import describe_part

    spec = load_tune(args.file)
    out = require_output_dir(
        "--out", Path("tunes") / args.file.stem if args.out is None else args.out
    )
    runs = spec.trials * len(spec.seeds)
    print(
        f"tune {args.file}: {len(spec.parts)} part(s), {spec.trials} trials each on tuning "
        f"seeds {list(spec.seeds)} (at most {runs} runs a part), objective {spec.objective!r}, "
        f"pruner {spec.pruner!r}",
        flush=True,
    )
    for part in spec.parts:
        print(f"  {describe_part(part)}", flush=True)
    if args.dry_run:
        print(f"into {out} (dry run: nothing trained)")
        return 0
    from polyrl.api import tune

    summary = tune(
        args.file, out=out, backend=args.backend, workers=args.workers, threads=args.threads,
        address=args.address, progress=args.progress,
    )  # fmt: skip
    for part in summary.parts:
        best = (
            "no trial completed"
            if part.best_trial is None
            else f"best trial {part.best_trial}: {part.best_value:.4g} at "
            + ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                        for k, v in part.best_params.items())
        )  # fmt: skip
        print(
            f"{part.name}: {part.complete} complete, {part.pruned} pruned, {part.failed} "
            f"failed; {best}"
        )
    if summary.chosen is not None:
        print(f"chosen: {summary.chosen} (polyrl benchmark SUITE --settings {summary.chosen})")
    return 1 if any(p.best_trial is None for p in summary.parts) else 0
