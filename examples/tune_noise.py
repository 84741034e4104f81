"""Tune two noises' scale with Optuna, then hand the choice to a benchmark suite.

    python examples/tune_noise.py --trials 12 --steps 20000 --out tunes/example

Each noise (Gaussian, Ornstein-Uhlenbeck) gets the same number of trials on tuning seeds
100 and 101, disjoint from the seeds suites report; the median pruner stops trials whose
evaluations fall behind. Run again, the tune continues where it stopped. The chosen
values land in OUT/chosen.toml, which `polyrl benchmark SUITE --settings` takes.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import polyrl
from polyrl.experiments.suites import load_suite

TUNE = """\
preset = "fast"
trials = {trials}
seeds = [100, 101]
startup_trials = {startup}
[base]
env = "Pendulum-v1"
steps = {steps}
learning_starts = {learning_starts}
eval_every = {eval_every}
log_every = {eval_every}
[[part]]
name = "gaussian"
explorer = "gaussian"
agent = "ddpg"
[part.search]
"explorer.sigma" = {{ low = 0.025, high = 0.8, log = true }}
[[part]]
name = "ou"
explorer = "ou"
agent = "ddpg"
[part.search]
"explorer.sigma" = {{ low = 0.075, high = 1.2, log = true }}
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=12, help="trials per noise")
    parser.add_argument("--steps", type=int, default=20_000, help="env steps per trial run")
    parser.add_argument("--out", default="tunes/example", help="the tune directory")
    args = parser.parse_args()

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tune_file = out.with_suffix(".toml")
    tune_file.write_text(
        TUNE.format(
            trials=args.trials,
            startup=max(1, args.trials // 3),
            steps=args.steps,
            learning_starts=min(1000, args.steps // 2),
            eval_every=max(1, args.steps // 4),
        )
    )
    summary = polyrl.tune(tune_file, out=out)
    for part in summary.parts:
        print(
            f"{part.name}: {part.complete} complete, {part.pruned} pruned; best {part.best_params}"
        )
    if summary.chosen is None:
        print("no trial completed: nothing chosen")
        return
    suite = load_suite("dense", "small", settings=[summary.chosen])
    sigma = {r.config.loop.explorer: r.config.explorer.sigma for r in suite.runs
             if r.config.loop.explorer in ("gaussian", "ou")}  # fmt: skip
    print(f"the dense suite would run with sigma {sigma} (from {summary.chosen})")


if __name__ == "__main__":
    main()
