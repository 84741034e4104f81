"""The update-matched control: the first PolyRL form given the plain loop's update count,
set beside the dense study's first form and Gaussian noise on the same tasks and seeds.

The first form at the fast preset makes 17,000 actor updates in 30,000 steps (none in its
exploration phases) where a plain-loop method makes 29,000. Trained again at two updates
per env step (docs/results/sweeps/update-matched-dense.toml) it makes 34,000. Where the
matched runs close the gap to Gaussian noise, the gap was updates; where they do not, it
was what the chain explored.

    polyrl report STUDY/update-matched-dense --out REPORT
    python scripts/update_matched_control.py REPORT/runs.csv docs/results/dense_runs.csv \\
        --out docs/results/update_matched_control.csv

The two runs CSVs are two reports' (`polyrl report`); the matched study's runs take the
label MATCHED here. Every estimate is polyrl's own (``polyrl.reporting.statistics``):
IQM with its 95% bootstrap CI, and P(X > Y) on the same task, averaged over the tasks
for the pooled row (runs resampled within each task).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from polyrl.reporting.statistics import aggregate, probability_of_improvement

MATCHED = "polyrl + ddpg (2 updates per step)"
FIRST_FORM = "polyrl + ddpg"
GAUSSIAN = "gaussian + ddpg"
PAIRS = ((MATCHED, FIRST_FORM), (MATCHED, GAUSSIAN), (FIRST_FORM, GAUSSIAN))


def _final_returns(path: Path, label: str | None) -> dict[tuple[str, str], dict[int, float]]:
    """(task, method) -> seed -> final return of a report's runs.csv; every run labelled
    ``label`` where given."""
    out: dict[tuple[str, str], dict[int, float]] = {}
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            key = (row["task"], label or row["method"])
            out.setdefault(key, {})[int(row["seed"])] = float(row["final_return"])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("matched", type=Path, help="runs.csv of the update-matched study")
    parser.add_argument("reference", type=Path, help="runs.csv of the dense study")
    parser.add_argument("--out", type=Path, required=True, help="the CSV to write")
    args = parser.parse_args()
    scores = _final_returns(args.matched, MATCHED)
    reference = _final_returns(args.reference, None)
    scores.update({k: v for k, v in reference.items() if k[1] in (FIRST_FORM, GAUSSIAN)})
    tasks = sorted({task for task, method in scores if method == MATCHED})
    seeds = sorted(scores[tasks[0], MATCHED])
    for task in tasks:
        for method in (MATCHED, FIRST_FORM, GAUSSIAN):
            if sorted(scores.get((task, method), {})) != seeds:
                raise SystemExit(f"{task}: {method} has not the seeds {seeds}")

    def runs(method: str, task: str) -> np.ndarray:
        return np.array([scores[task, method][s] for s in seeds])

    rows = []
    for task in tasks:
        iqm = {m: aggregate(runs(m, task)) for m in (MATCHED, FIRST_FORM, GAUSSIAN)}
        row = {"task": task, "seeds": len(seeds)}
        for m, agg in iqm.items():
            row[f"iqm {m}"] = f"{agg.iqm:.1f} [{agg.iqm_low:.1f}, {agg.iqm_high:.1f}]"
        for x, y in PAIRS:
            p, lo, hi = probability_of_improvement(runs(x, task), runs(y, task))
            row[f"P({x} > {y})"] = f"{p:.2f} [{lo:.2f}, {hi:.2f}]"
        rows.append(row)
    pooled = {"task": f"pooled over {len(tasks)} tasks", "seeds": len(seeds)}
    for x, y in PAIRS:
        a = np.stack([runs(x, t) for t in tasks], axis=1)
        b = np.stack([runs(y, t) for t in tasks], axis=1)
        p, lo, hi = probability_of_improvement(a, b)
        pooled[f"P({x} > {y})"] = f"{p:.2f} [{lo:.2f}, {hi:.2f}]"
    rows.append(pooled)
    columns = list(rows[0])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w", newline="") as f:
        writer = csv.DictWriter(f, columns, restval="")
        writer.writeheader()
        writer.writerows(rows)
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        print("| " + " | ".join(str(row.get(c, "")) for c in columns) + " |")


if __name__ == "__main__":
    main()
