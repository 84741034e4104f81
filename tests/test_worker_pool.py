"""A local sweep's worker processes live across their runs: a run that follows another in
the same process trains exactly as a run alone in a fresh one, and a process that dies
takes only its own run with it."""

from __future__ import annotations

import csv
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from polyrl.experiments.grid import expand
from polyrl.experiments.runner import Execution, run_grid
from polyrl.experiments.store import SweepStore
from polyrl.experiments.sweep_file import load_sweep
from polyrl.training import TIMING_COLUMNS
from polyrl.training.run_lock import LOCK


def _sweep(tmp_path: Path, steps: int, seeds: int) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(
        f'preset = "fast"\n[base]\nenv = "Pendulum-v1"\nsteps = {steps}\nlearning_starts = 100\n'
        f"train_every = 50\neval_every = {steps}\neval_episodes = 1\nlog_every = 100\n"
        f"checkpoint_every = 200\n[base.agent]\nhidden_sizes = [16, 16]\nbatch_size = 16\n"
        f'[grid]\nexplorer = ["gaussian"]\nagent = ["ddpg"]\n'
        f"seed = {{ start = 0, stop = {seeds} }}\n"
    )
    return path


def _results(run: Path) -> list[dict[str, str]]:
    with open(run / "metrics.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in csv.DictReader(f)]


@pytest.mark.slow
def test_a_run_after_another_in_one_process_trains_as_a_run_alone(tmp_path):
    path = _sweep(tmp_path, 600, 2)
    runs = expand(load_sweep(path))
    # One worker: seed 1 runs in the process seed 0 ran in, reusing what it compiled.
    run_grid(tmp_path / "one", runs, path, Execution(workers=1, progress=False))
    # Two workers: each seed is the first run of a fresh process.
    run_grid(tmp_path / "two", runs, path, Execution(workers=2, progress=False))
    for run in runs:
        shared = _results(tmp_path / "one" / "runs" / run.name)
        alone = _results(tmp_path / "two" / "runs" / run.name)
        assert shared == alone and len(shared) == 6  # every column but the timings
    # Each run's output went to its own log, not to the shared process's.
    assert (tmp_path / "one" / "workers.log").exists()
    for run in runs:
        assert (tmp_path / "one" / "runs" / run.name / "worker.log").exists()


@pytest.mark.slow
def test_a_killed_worker_process_loses_only_its_run_and_is_replaced(tmp_path):
    path = _sweep(tmp_path, 40_000, 3)
    runs = expand(load_sweep(path))
    out = tmp_path / "sweep"
    store = SweepStore(out)
    victim = store.run_path(runs[0].name)

    def kill_the_first_runs_process() -> None:
        # Its lock file names the process holding it: the worker running seed 0.
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline:
            if (victim / "metrics.csv").exists() and (victim / LOCK).exists():
                pid = int((victim / LOCK).read_text().split()[0])
                os.kill(pid, signal.SIGKILL)
                return
            time.sleep(0.05)

    killer = threading.Thread(target=kill_the_first_runs_process)
    killer.start()
    # Seed 0 is long; seeds 1 and 2 follow it on the one worker, in a fresh process.
    shortened = [type(r)(r.name, r.point, _with_steps(r.config, 600)) for r in runs[1:]]
    summary = run_grid(out, [runs[0], *shortened], path, Execution(workers=1, progress=False))
    killer.join()
    states = {s.name: s.state for s in store.states()}
    assert states[runs[0].name] == "interrupted"  # status running, and nobody holds it
    assert all(states[r.name] == "completed" for r in shortened)
    assert (summary.completed, summary.failed) == (2, 0)


def _with_steps(config, steps):
    from dataclasses import replace

    return replace(config, loop=replace(config.loop, steps=steps, eval_every=steps))
