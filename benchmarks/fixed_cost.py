"""A sweep run's fixed cost, its wall time less its training and evaluations: with a
process per run against one worker process that runs one run after another.

    python benchmarks/fixed_cost.py [--env Hopper-v5] [--runs 5] [--steps 2000] [--repeats 2]

Both modes run the same ``--runs`` runs (DDPG with Gaussian noise, the fast preset at the
suites' small-budget networks (64, 64) and batch 64, seeds 0..), one at a time, one
thread, in a sweep directory of their own with JAX's persistent compilation cache
(``polyrl.experiments.backends.worker_environment``):

- **a process per run**: ``python -m polyrl.experiments.worker DIR NAME`` started for
  each run (``backends.run_worker``, what a local sweep did before its workers lived
  across runs, and what a Ray task still does): each run pays the process's start, the
  imports and loading the compiled functions from the cache;
- **a worker across runs**: one ``worker_pool.RunProcess`` that runs them all, as a local
  sweep's worker now does: its first run pays the start, the imports and the
  compilation, the later ones only what each run must do (its envs, networks, files).

A run's fixed cost is its wall time, from handing it to the worker to its end, less its
training (the ``sps`` column's time) and its evaluations (``experiments.estimate``). The
modes alternate ``--repeats`` times; the table gives each run's fixed cost.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _machine import describe
from polyrl.experiments.backends import COMPILE_CACHE, run_worker, worker_environment
from polyrl.experiments.estimate import measured_rate
from polyrl.experiments.grid import expand
from polyrl.experiments.store import SweepStore
from polyrl.experiments.sweep_file import parse_sweep
from polyrl.experiments.worker_pool import RunProcess


def sweep_runs(args: argparse.Namespace) -> list:
    data = {
        "preset": "fast",
        "base": {
            "env": args.env, "steps": args.steps, "eval_every": args.steps // 2,
            "eval_episodes": 1, "log_every": 250, "checkpoint_every": args.steps,
            "learning_starts": args.steps // 8,
            "agent": {"name": "ddpg", "hidden_sizes": [64, 64], "batch_size": 64},
        },
        "grid": {"explorer": ["gaussian"], "seed": {"start": 0, "stop": args.runs}},
    }  # fmt: skip
    return expand(parse_sweep(data, Path("fixed-cost.toml"), "the benchmark's sweep"))


def fixed_costs(mode: str, runs: list, args: argparse.Namespace) -> list[float]:
    """Each run's fixed seconds in ``mode`` (``process`` or ``worker``)."""
    with tempfile.TemporaryDirectory(prefix="polyrl-fixed-cost-") as tmp:
        store = SweepStore(Path(tmp) / "sweep")
        store.record(runs, Path(tmp) / "fixed-cost.toml")
        env = worker_environment(1, store.path / COMPILE_CACHE)
        process = RunProcess(str(store.path), env) if mode == "worker" else None
        costs = []
        try:
            for run in runs:
                start = time.perf_counter()
                if process is None:
                    code = run_worker(str(store.path), run.name, 1)
                else:
                    code = process.run(run.name)
                wall = time.perf_counter() - start
                if code != 0:
                    sys.exit(f"{run.name} failed: {store.state(run.name).error}")
                with open(store.run_path(run.name) / "metrics.csv", newline="") as f:
                    rows = list(csv.DictReader(f))
                rate = measured_rate(run.config.loop, rows, wall, args.steps // 2)
                costs.append(rate.fixed_seconds)
        finally:
            if process is not None:
                process.close()
        return costs


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="Hopper-v5")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args(argv)
    print(describe(("polyrl", "jax", "jaxlib", "mujoco", "gymnasium", "numpy")))
    print(
        f"{args.runs} runs of {args.steps} steps, {args.env}, DDPG + Gaussian, (64, 64) "
        "batch 64, one at a time, one thread; fixed seconds of each run\n",
        flush=True,
    )
    runs = sweep_runs(args)
    table: dict[str, list[list[float]]] = {"process": [], "worker": []}
    for repeat in range(args.repeats):
        for mode in table:
            costs = fixed_costs(mode, runs, args)
            table[mode].append(costs)
            each = ", ".join(f"{c:.2f}" for c in costs)
            print(f"repeat {repeat + 1}, {mode}: {each}", flush=True)
    print("\n| mode | first run (s) | each later run, median (s) |\n|---|---|---|")
    labels = {"process": "a process per run", "worker": "a worker across runs"}
    for mode, repeats in table.items():
        first = statistics.median(r[0] for r in repeats)
        later = statistics.median(c for r in repeats for c in r[1:])
        print(f"| {labels[mode]} | {first:.2f} | {later:.2f} |")


if __name__ == "__main__":
    main()
