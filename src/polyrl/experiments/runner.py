"""Running a sweep: record it, skip what is done, run the rest, and show the progress.

``run_grid`` is the one way a grid of runs executes, for ``polyrl sweep``, ``polyrl
benchmark`` and the demo alike: where (``Execution``: the backend, its workers and
threads), then ``run_sweep``.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import signal
import threading
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from polyrl.checks import require_choice, require_int_at_least
from polyrl.experiments.backends import BACKENDS, Backend, make_backend
from polyrl.experiments.grid import RunPoint
from polyrl.experiments.store import SweepStore
from polyrl.settings.explore_config import ExploreConfig

POLL_S = 0.5


@dataclass(frozen=True)
class SweepSummary:
    total: int
    completed: int
    failed: int
    skipped: int  # already completed before this invocation, or failed and not retried


@dataclass(frozen=True)
class Execution:
    """Where and how the runs of a grid execute.

    Attributes:
        backend: ``local`` (a pool of processes on this machine) or ``ray``.
        workers: runs at a time on the local backend (None: the number of cores).
        threads: CPU threads per run (BLAS, XLA).
        address: the Ray cluster to join (None: start a local Ray).
        retry_failed: rerun the runs that failed before.
        progress: draw the sweep's progress on stderr.
    """

    backend: str = "local"
    workers: int | None = None
    threads: int = 1
    address: str | None = None
    retry_failed: bool = False
    progress: bool = True

    def __post_init__(self) -> None:
        require_choice("backend", self.backend, BACKENDS)
        if self.workers is not None:
            require_int_at_least("workers", self.workers, 1)
        require_int_at_least("threads", self.threads, 1)


def run_grid(
    out: Path,
    runs: list[RunPoint],
    source: Path,
    execution: Execution,
    *,
    track: dict[str, Any] | None = None,
) -> SweepSummary:
    """Run ``runs`` (expanded from the sweep or suite file ``source``) in the sweep
    directory ``out`` as ``execution`` says, skipping what is done; ``track`` (a sweep
    file's ``[track]`` table) tracks every run in W&B."""
    store = SweepStore(out)
    backend = make_backend(
        execution.backend, store.path, workers=execution.workers, address=execution.address,
        threads=execution.threads,
    )  # fmt: skip
    return run_sweep(
        store, runs, source, backend, retry_failed=execution.retry_failed,
        progress=execution.progress, track=track,
    )  # fmt: skip


def runs_to_do(store: SweepStore, names: list[str], retry_failed: bool) -> tuple[list[str], int]:
    """Of the runs ``names``, those to run now (new, interrupted, and failed ones if
    asked), and how many skip."""
    todo, skipped = [], 0
    for state in store.states(names):
        if state.state in ("pending", "interrupted") or (state.state == "failed" and retry_failed):
            todo.append(state.name)
        else:
            skipped += 1  # completed, failed, or running in another live process
    return todo, skipped


def run_sweep(
    store: SweepStore,
    runs: list[RunPoint],
    sweep_file: Path,
    backend: Backend,
    *,
    retry_failed: bool = False,
    progress: bool = True,
    track: dict[str, Any] | None = None,
) -> SweepSummary:
    """Run every run of ``runs`` that is not done yet and wait for them. The directory's
    other runs (a study's other tasks, where ``--task`` chose some) are left as they are
    and not counted."""
    store.record(runs, sweep_file, track=track)
    names = [r.name for r in runs]
    todo, skipped = runs_to_do(store, names, retry_failed)
    bar = tqdm(total=len(runs), desc="sweep", unit="run", disable=not progress, smoothing=0)
    try:
        with sigterm_as_ctrl_c():
            budgets = {r.name: _budget(r) for r in runs}
            _wait_for(store, names, {backend.submit(name) for name in todo}, bar, budgets)
    except KeyboardInterrupt:
        backend.interrupt()  # the runs stop at a safe point; a rerun resumes them
        raise
    finally:
        bar.close()
        backend.shutdown()
    counts = Counter(s.state for s in store.states(names))
    return SweepSummary(
        total=len(runs),
        completed=counts["completed"],
        failed=counts["failed"],
        skipped=skipped,
    )


def _budget(run: RunPoint) -> int:
    """A run's env steps in all: a training run's budget, or a coverage run's steps."""
    config = run.config
    return config.steps if isinstance(config, ExploreConfig) else config.loop.steps


def _wait_for(
    store: SweepStore,
    names: list[str],
    pending: set[cf.Future],
    bar: tqdm,
    budgets: dict[str, int],
) -> None:
    """Wait for the runs of ``pending``, drawing the progress of the runs ``names`` as it
    changes: the runs done, and the share of its budget each running run has trained
    (its last metrics row), so that the bar moves within long runs. Each poll reads the
    runs' status files and the end of the running ones' metrics.csv."""
    shown = None
    while True:
        states = store.states(names)
        counts = Counter(s.state for s in states)
        partial = sum(
            min(1.0, (s.logged_step or 0) / budgets[s.name])
            for s in states
            if s.state == "running" and budgets.get(s.name)
        )
        done = round(counts["completed"] + counts["failed"] + partial, 2)
        now = (done, counts["completed"], counts["running"], counts["failed"])
        if now != shown:  # redraw on change; tqdm ticks the elapsed time itself
            shown = now
            bar.n = done
            bar.set_postfix(completed=now[1], running=now[2], failed=now[3], refresh=False)
            bar.refresh()
        if not pending:
            return
        done, pending = cf.wait(pending, timeout=POLL_S, return_when=cf.FIRST_COMPLETED)
        for future in done:
            future.result()  # a backend error (not a failed run) stops the sweep


@contextlib.contextmanager
def sigterm_as_ctrl_c() -> Iterator[None]:
    """SIGTERM to the sweep does what Ctrl-C does (handlers can be set in the main thread
    only; elsewhere the process's own stay)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
