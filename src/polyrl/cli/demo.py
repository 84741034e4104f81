"""A small comparison where exploration matters: PolyRL against Gaussian and pink noise in
a sparse-reward room, end to end.

The task is polyrl/Room2D-v0: the maze's point mass in an open room (5 x 4 free cells,
the start in one corner and the goal in the farthest) with episodes of 200 steps. It pays 1
only on entering the goal cell, so a learner learns nothing until its exploration gets
there; the room is small enough that, within the demo's budget, some runs find the goal
often enough for DDPG to learn to go there. The demo

1. drives the room with each strategy alone (no learning), equal steps, several seeds,
   and measures the free cells each visits: the state coverage;
2. trains DDPG with each (PolyRL's two forms, Gaussian and pink noise) for a few seeds;
   both are the runs of one study on the local backend (a sweep, so both cores work and
   an interrupted demo resumes where it stopped), its progress drawn as the runs train;
3. writes the report: the coverage first, then how many training episodes found the
   goal, then the returns, each stated plainly whichever way it falls.

About 5 minutes on 2 CPU cores with the defaults (5 seeds x 4 methods of 10,000 steps;
README.md gives the time measured).
"""

from __future__ import annotations

import argparse

from polyrl import atomic
from polyrl.checks import require_int_at_least, require_output_dir
from polyrl.envs.registration import ROOM_EPISODE_STEPS as EPISODE_STEPS
from polyrl.experiments.grid import expand
from polyrl.experiments.runner import Execution
from polyrl.experiments.study import run_study
from polyrl.experiments.sweep_file import load_sweep

TASK = "polyrl/Room2D-v0"  # envs.registration.ROOM_ID
STRATEGIES = ("polyrl", "polyrl-2021", "gaussian", "pink")
# Pure exploration is cheap (numpy only): 2,000 steps (10 episodes) per seed take a
# second, and are few enough that the strategies' coverage still differs.
COVERAGE_STEPS = 2_000
LOG_EVERY = 1_000  # the fast preset's; evaluations fall on its rows

# The room's observation is its 2-D position: small networks learn it, at several times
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
    p.add_argument("--steps", type=int, default=10_000, help="env steps per training run")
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
    seeds = require_int_at_least("--seeds", args.seeds, 1)
    steps = require_int_at_least("--steps", args.steps, 1000)
    coverage_steps = require_int_at_least("--coverage-steps", args.coverage_steps, 100)
    execution = Execution(workers=args.workers)
    out = require_output_dir("--out", args.out)
    sweep_file = out / "demo.toml"
    names = ", ".join(f'"{s}"' for s in STRATEGIES)
    eval_every = max(LOG_EVERY, steps // 5 // LOG_EVERY * LOG_EVERY)  # 5 evaluations
    text = SWEEP.format(
        task=TASK, steps=steps, eval_every=eval_every, seeds=seeds, strategies=names
    )  # fmt: skip
    atomic.write_text(sweep_file, text)
    runs = expand(load_sweep(sweep_file))
    print(
        f"polyrl demo: {len(STRATEGIES)} strategies in a sparse-reward room ({TASK}, "
        f"{EPISODE_STEPS}-step episodes): {seeds} seed(s) each of "
        f"{coverage_steps} steps alone, then {len(runs)} DDPG runs of {steps} steps",
        flush=True,
    )
    # Each strategy alone with the parameters it trains with, on the same workers.
    study = out / "sweep"
    summary = run_study(runs, (coverage_steps, seeds), sweep_file, study, execution)
    if summary.failed:
        print(f"{summary.failed} run(s) failed; see `polyrl status {study}`")
    # Imported here, after the first line and the study: `polyrl --help` and the demo's
    # first output must not wait for matplotlib.
    from polyrl.reporting.build import build_report
    from polyrl.reporting.study_page import StudyPage

    page = StudyPage(
        f"polyrl demo: does the exploration strategy decide what DDPG learns where the "
        f"reward is sparse? {TASK}, an open 5 x 4 room (start and goal "
        f"in opposite corners, reward 1 on entering the goal, {EPISODE_STEPS}-step "
        f"episodes), {seeds} seed(s) per strategy, {steps} env steps per training run; "
        "first where each strategy goes, then what DDPG learns.",
        goal_tasks=[TASK],
        coverage_first=True,
    )
    report = build_report([study], out / "report", study=page)
    print(f"report: {report.html}")
    return 1 if summary.failed else 0
