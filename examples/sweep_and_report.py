"""A small study: a sweep of two strategies over three seeds, then its report (IQM with
95% CIs, probability of improvement, learning curves).

    python examples/sweep_and_report.py --steps 20000 --out sweeps/example

The sweep's runs resume where they stopped if this is run again; the report reads them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import polyrl

SWEEP = """\
preset = "fast"
[base]
env = "Pendulum-v1"
steps = {steps}
learning_starts = {learning_starts}
eval_every = {eval_every}
[grid]
explorer = ["polyrl", "gaussian"]
agent = ["ddpg"]
seed = {{ start = 0, stop = {seeds} }}
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="env steps per run")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per strategy")
    parser.add_argument("--out", default="sweeps/example", help="the sweep directory")
    args = parser.parse_args()

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sweep_file = out.with_suffix(".toml")
    text = SWEEP.format(
        steps=args.steps,
        learning_starts=min(1000, args.steps // 2),
        eval_every=max(1, args.steps // 4),
        seeds=args.seeds,
    )
    sweep_file.write_text(text)
    summary = polyrl.sweep(sweep_file, out=out)
    print(f"{summary.completed} of {summary.total} runs completed")
    report = polyrl.report(out, out=out / "report")
    print(f"report: {report.html}")


if __name__ == "__main__":
    main()
