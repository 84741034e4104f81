"""Exploration coverage: every strategy, equal step budgets, several seeds.

Each strategy drives each task alone (no learning; noise strategies act around a zero
policy action) for --steps steps per seed, with the strategy's default parameters. For
every run it measures:

- action coverage: the fraction of the action box visited (20 cells per dimension; mean
  over 2-D projections when d > 3);
- state coverage: the area of the 5-cm cells (0.05 cells in the maze) visited by the
  task's 2-D position (``polyrl.envs.position_xy``: torso x–y, x–z for Hopper);
- Rg: the radius of gyration of that position trajectory, and of the observation vectors.

It prints the table and writes it into the "## Exploration coverage" section of
docs/benchmarks.md (with --write-docs). Quick run: --steps 2000 --seeds 2.

    python benchmarks/coverage.py --write-docs
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from _machine import describe
from polyrl import atomic
from polyrl.envs import MAZE_ID
from polyrl.explore import explorer_names
from polyrl.settings.explore_config import ExploreConfig
from polyrl.training.exploration_run import explore_alone

TASKS = ("Swimmer-v5", "Hopper-v5", MAZE_ID)
# The warm-up strategy is another strategy for its first steps and the policy after;
# gSDE lives inside SB3's SAC policy and has no actions of its own to drive a task with.
STRATEGIES = tuple(n for n in explorer_names() if n not in ("warmup", "gsde"))
METRICS = ("action_coverage", "state_area", "position_rg", "state_rg")
SECTION = "## Exploration coverage"
# Side of a state-coverage cell, in position units: 5 cm in MuJoCo, 0.05 maze cells.
CELL = 0.05
DOCS = Path(__file__).resolve().parent.parent / "docs" / "benchmarks.md"


def measure(env_id: str, strategy: str, steps: int, seed: int) -> dict[str, float]:
    config = ExploreConfig.make(strategy, env=env_id, steps=steps, seed=seed, state_cell=CELL)
    return explore_alone(config).summary


def table(results: dict[tuple[str, str], list[dict[str, float]]]) -> str:
    head = (
        "| task | strategy | action coverage | state coverage (area) | Rg of position "
        "| Rg of observation |"
    )
    lines = [head, "|---|---|---|---|---|---|"]
    for (env_id, strategy), runs in results.items():
        cells = []
        for m in METRICS:
            v = np.array([r[m] for r in runs])
            cells.append(f"{v.mean():.3g} ± {v.std(ddof=1) if len(v) > 1 else 0.0:.2g}")
        lines.append(f"| {env_id} | {strategy} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_docs(text: str, path: Path = DOCS) -> None:
    """Replace the body of the SECTION of the page at ``path`` by ``text``; the other
    sections stay as they are."""
    page = path.read_text()
    start = page.index(SECTION) + len(SECTION)
    nxt = re.search(r"^## ", page[start:], flags=re.M)
    end = start + nxt.start() if nxt else len(page)
    atomic.write_text(path, page[:start] + "\n\n" + text.strip() + "\n\n" + page[end:].lstrip())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--steps", type=int, default=20000, help="env steps per run")
    p.add_argument("--seeds", type=int, default=5, help="seeds per task and strategy")
    p.add_argument("--tasks", nargs="+", default=list(TASKS), help="gymnasium ids")
    p.add_argument("--strategies", nargs="+", default=list(STRATEGIES), help="strategy names")
    p.add_argument("--write-docs", action="store_true", help="write the table into the docs")
    args = p.parse_args(argv)
    if args.steps < 2 or args.seeds < 1:
        p.error(f"--steps must be >= 2 and --seeds >= 1, got {args.steps} and {args.seeds}")
    for s in args.strategies:
        if s not in STRATEGIES:
            p.error(f"unknown strategy {s!r}; valid: {', '.join(STRATEGIES)}")
    machine = describe(("polyrl", "numpy", "gymnasium", "mujoco", "pink-noise-rl"))
    print(machine)
    results: dict[tuple[str, str], list[dict[str, float]]] = {}
    jobs = [(e, s, k) for e in args.tasks for s in args.strategies for k in range(args.seeds)]
    started = time.perf_counter()
    for env_id, strategy, seed in tqdm(jobs, desc="coverage runs", file=sys.stderr):
        results.setdefault((env_id, strategy), []).append(
            measure(env_id, strategy, args.steps, seed)
        )
    wall = time.perf_counter() - started
    text = table(results)
    print(text)
    print(f"{len(jobs)} runs of {args.steps} steps in {wall:.0f} s")
    if args.write_docs:
        note = (
            f"Measured by `python benchmarks/coverage.py --steps {args.steps} --seeds "
            f"{args.seeds} --write-docs` ({len(jobs)} runs, {wall:.0f} s):\n\n"
            "```\n" + machine + "\n```\n\n"
            f"Each strategy alone drives the task for {args.steps} steps (episodes of 1000 "
            "steps, or until Hopper falls), default parameters, noise strategies around a "
            f"zero policy action; mean ± standard deviation over {args.seeds} seeds. Action "
            "coverage: fraction of the action box's cells visited (20 per dimension). State "
            "coverage: area of the 0.05-side cells visited by the task's 2-D position "
            "(Swimmer torso x–y and Hopper torso x–z in m², the maze point in cells²). Rg: "
            "radius of gyration of the position trajectory (m or cells) and of the "
            "observation vectors (observation units). The first-form chain (polyrl) runs at "
            "the paper's b0 = 0.0004 and Lp = 0.08, so an episode of 1000 steps walks a "
            "contour of only 0.4 action units: it covers a small part of the action box by "
            "design. In the maze the position is the observation, so both Rg columns agree.\n\n"
        )
        write_docs(note + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
