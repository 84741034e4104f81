"""Run a grid of training runs from a sweep file, locally or on a Ray cluster.

Every point of the grid is one run with its own directory under SWEEP_DIR/runs/, named
after the point; SWEEP_DIR/manifest.json maps names to points. Running the same sweep
again skips completed runs, resumes interrupted ones from their checkpoints, and reruns
failed ones only with --retry-failed. The file's format, with an example: README.md,
under "A sweep file".
"""

from __future__ import annotations

import argparse
from pathlib import Path

from polyrl.checks import require_int_at_least, require_output_dir, unknown_name_message
from polyrl.experiments.backends import BACKENDS
from polyrl.experiments.grid import expand
from polyrl.experiments.runner import SweepSummary
from polyrl.experiments.store import SweepStore
from polyrl.experiments.sweep_file import load_sweep


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", type=Path, help="the sweep file (TOML)")
    p.add_argument(
        "--out",
        default=None,  # a string, not a Path: Path("") would be the current folder
        help="sweep directory (default: sweeps/<file name without .toml>)",
    )
    p.add_argument("--dry-run", action="store_true", help="list the runs, start none")
    add_backend_arguments(p)


def add_backend_arguments(p: argparse.ArgumentParser, *, retry: bool = True) -> None:
    """Where and how the runs of a grid execute: the options ``polyrl sweep``,
    ``polyrl benchmark`` and ``polyrl tune`` share (``--retry-failed`` where ``retry``)."""
    p.add_argument("--backend", default="local", help=f"one of {', '.join(BACKENDS)}")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="runs at a time on the local backend (default: the number of cores)",
    )
    p.add_argument(
        "--threads",
        type=int,
        default=1,
        help="CPU threads per run (BLAS, XLA); with --workers, keep the product at the core count",
    )
    p.add_argument(
        "--address",
        default=None,
        help="Ray cluster address HOST:PORT to join (default: start a local Ray)",
    )
    if retry:
        p.add_argument("--retry-failed", action="store_true", help="rerun runs that failed")
    p.add_argument(
        "--no-progress", dest="progress", action="store_false", help="no progress display"
    )


def check_backend_arguments(args: argparse.Namespace) -> None:
    """Refuse an unknown backend or a worker or thread count below 1."""
    if args.backend not in BACKENDS:
        raise ValueError(unknown_name_message("backend", args.backend, BACKENDS))
    if args.workers is not None:
        require_int_at_least("--workers", args.workers, 1)
    require_int_at_least("--threads", args.threads, 1)


def run(args: argparse.Namespace) -> int:
    check_backend_arguments(args)
    out = require_output_dir(
        "--out", Path("sweeps") / args.file.stem if args.out is None else args.out
    )
    if args.dry_run:
        runs = expand(load_sweep(args.file))
        store = SweepStore(out)
        width = max(len(r.name) for r in runs)
        for r in runs:
            state = store.state(r.name).state if store.run_path(r.name).exists() else "pending"
            print(f"{r.name:<{width}}  {state}")
        print(f"{len(runs)} runs in {out} (dry run: nothing started)")
        return 0
    from polyrl.api import sweep

    summary = sweep(
        args.file, out=out, backend=args.backend, workers=args.workers, threads=args.threads,
        address=args.address, retry_failed=args.retry_failed, progress=args.progress,
    )  # fmt: skip
    print_summary(summary, out)
    return 1 if summary.failed else 0


def print_summary(summary: SweepSummary, out: Path) -> None:
    """What a sweep or a study did, in one or two lines."""
    print(
        f"{summary.total} runs in {out}: {summary.completed} completed, {summary.failed} failed"
        + (f" ({summary.skipped} skipped as already done)" if summary.skipped else "")
    )
    if summary.failed:
        print(f"see `polyrl status {out}`; rerun failed runs with --retry-failed")
