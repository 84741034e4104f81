"""A small comparison where exploration matters: PolyRL against Gaussian and pink noise in
the maze, end to end.

polyrl/Maze2D-v0 pays 1 only on entering the goal cell, in the corner farthest from the
start along a winding corridor, so a learner learns nothing until its exploration gets
there. The demo

1. drives the maze with each strategy alone (no learning), equal steps, several seeds,
   and measures the free cells each visits: the state coverage;
2. trains DDPG with each (PolyRL's two forms, Gaussian and pink noise) for a few seeds on
   the local backend (a sweep, so an interrupted demo resumes where it stopped);
3. writes the report: the coverage first, then how many training episodes found the
   goal, then the returns, each stated plainly whichever way it falls.

About 5 minutes on 2 CPU cores with the defaults (5 seeds x 4 methods of 20,000 steps).
"""

from __future__ import annotations

import argparse

from polyrl import atomic
from polyrl.checks import require_int_at_least, require_output_dir
from polyrl.experiments.backends import make_backend
from polyrl.experiments.grid import expand
from polyrl.experiments.runner import run_sweep
from polyrl.experiments.store import SweepStore
from polyrl.experiments.sweep_file import load_sweep

TASK = "polyrl/Maze2D-v0"
STRATEGIES = ("polyrl", "polyrl-2021", "gaussian", "pink")
# Pure exploration is cheap (numpy only): 20,000 steps per seed take seconds.
COVERAGE_STEPS = 20_000

# The maze's observation is its 2-D position: small networks learn it, at several times
# the speed of the fast preset's (256, 256).
SWEEP = """\
preset = "fast"

[base]
env = "{task}"
steps = {steps}
eval_every = {eval_every}
eval_episodes = 5
buffer_size = 100000
exploration_buffer_size = 100000

[base.agent]
hidden_sizes = [64, 64]
batch_size = 64

[grid]
explorer = [{strategies}]
agent = ["ddpg"]
seed = {{ start = 0, stop = {seeds} }}
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    # A string, not a Path: Path("") would turn an empty --out into the current folder.
    p.add_argument("--out", default="polyrl-demo", help="output folder")
    p.add_argument("--seeds", type=int, default=5, help="seeds per method")
    p.add_argument("--steps", type=int, default=20_000, help="env steps per training run")
    p.add_argument(
        "--coverage-steps",
        type=int,
        default=COVERAGE_STEPS,
        help="env steps per seed of each strategy alone, for the coverage figure",
    )
    p.add_argument(
        "--workers", type=int, default=None, help="runs at a time (default: the number of cores)"
    )


def run(args: argparse.Namespace) -> int:
    # Imported here, not at the top: `polyrl --help` builds every command's options and
    # must not wait for matplotlib or the training stack.
    from polyrl.experiments.coverage_study import explore_strategies
    from polyrl.reporting.build import build_report
    from polyrl.reporting.coverage_section import goal_episodes_section, state_coverage_section
    from polyrl.reporting.methods import group_by_method
    from polyrl.reporting.run_records import load_runs

    seeds = require_int_at_least("--seeds", args.seeds, 1)
    steps = require_int_at_least("--steps", args.steps, 1000)
    coverage_steps = require_int_at_least("--coverage-steps", args.coverage_steps, 100)
    if args.workers is not None:
        require_int_at_least("--workers", args.workers, 1)
    out = require_output_dir("--out", args.out)
    sweep_file = out / "demo.toml"
    names = ", ".join(f'"{s}"' for s in STRATEGIES)
    text = SWEEP.format(
        task=TASK, steps=steps, eval_every=max(1000, steps // 4), seeds=seeds, strategies=names
    )
    atomic.write_text(sweep_file, text)
    runs = expand(load_sweep(sweep_file))
    print(
        f"polyrl demo: {len(STRATEGIES)} strategies on {TASK}: {seeds} seed(s) each of "
        f"{coverage_steps} steps alone, then {len(runs)} DDPG runs of {steps} steps"
    )
    # The parameters each strategy trains with, so that coverage and training agree.
    params = {}
    for r in runs:
        params.setdefault(r.config.loop.explorer, (r.config.loop.explorer, r.config.explorer))
    traces = explore_strategies(TASK, params, coverage_steps, seeds)
    store = SweepStore(out / "sweep")
    backend = make_backend("local", store.path, workers=args.workers, address=None, threads=1)
    summary = run_sweep(store, runs, sweep_file, backend)
    if summary.failed:
        print(f"{summary.failed} run(s) failed; see `polyrl status {store.path}`")

    def opening(doc, report_dir) -> None:
        doc.paragraph(
            f"polyrl demo: does the exploration strategy decide what DDPG learns in a "
            f"sparse-reward maze? {TASK}, {seeds} seed(s) per strategy, {steps} env steps "
            "per training run; first where each strategy goes, then what DDPG learns."
        )
        state_coverage_section(doc, report_dir, TASK, traces, coverage_steps)
        records, _ = load_runs([store.path])
        goal_episodes_section(doc, report_dir, TASK, group_by_method(records))

    report = build_report([store.path], out / "report", opening=opening)
    print(f"report: {report.html}")
    return 1 if summary.failed else 0
