"""A report that reads its runs as a suite file says: the final score as the mean of the
last K evaluations, the primary comparison declared before the runs, the secondary
intervals counted against chance, and the tuning task reported apart. Real small runs,
checked against their own metrics.csv."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from polyrl.cli.main import main
from polyrl.reporting.build import build_report
from polyrl.reporting.run_records import load_runs
from polyrl.reporting.task_labels import task_label

# Three evaluations per run (at 100, 200 and 300 steps) of tiny runs (tests/conftest.py).
LOOP = {
    "steps": 300,
    "eval_every": 100,
    "eval_episodes": 1,
    "eval_max_steps": 40,
    "log_every": 100,
    "checkpoint_every": 300,
    "learning_starts": 50,
    "train_every": 50,
}
# Two pooled tasks and one reported apart (Pendulum at another gravity: a task of its own).
POOLED = ("Pendulum-v1", "MountainCarContinuous-v0")
APART = task_label("Pendulum-v1", {"g": 5.0})
TASKS = {"Pendulum-v1": {}, "MountainCarContinuous-v0": {}, APART: {"g": 5.0}}
EXPLORERS = ("polyrl-2021", "gaussian", "pink")
PRIMARY = ("polyrl-2021 + ddpg", "gaussian + ddpg")


@pytest.fixture(scope="module")
def runs(tmp_path_factory, tiny_run):
    """On each of the three tasks, 2 seeds each of DDPG with PolyRL-2021, Gaussian and pink
    noise."""
    root = tmp_path_factory.mktemp("runs")
    for t, (task, kwargs) in enumerate(TASKS.items()):
        env = "Pendulum-v1" if kwargs else task
        for explorer in EXPLORERS:
            for seed in (0, 1):
                tiny_run(
                    root / f"{t}-{explorer}-{seed}", env=env, env_kwargs=kwargs,
                    explorer=explorer, seed=seed, **LOOP,
                )  # fmt: skip
    return root


@pytest.fixture(scope="module")
def report(runs, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    built = build_report(
        [runs], out, final_evaluations=3, primary=PRIMARY, apart=[APART, "NotATask-v0"]
    )
    return out, built


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def evaluations(run_dir):
    """The run's evaluation returns as its metrics.csv has them."""
    rows = read_csv(run_dir / "metrics.csv")
    return [float(r["eval_return"]) for r in rows if r["eval_return"] not in ("", "nan")]


def test_the_final_score_is_the_last_evaluation_or_the_mean_of_the_last_k(runs):
    by_k = {k: {r.path: r for r in load_runs([runs], k)[0]} for k in (1, 3, 10)}
    assert len(by_k[1]) == 18
    for path, run in by_k[1].items():
        returns = evaluations(path)
        assert len(returns) == 3
        assert run.final_return == returns[-1]  # bit for bit: the last alone
        assert run.last_evaluation == returns[-1]
        assert by_k[3][path].final_return == pytest.approx(sum(returns) / 3, rel=1e-12)
        assert by_k[3][path].last_evaluation == returns[-1]
        # A run with fewer evaluations than K averages every one it has.
        assert by_k[10][path].final_return == pytest.approx(sum(returns) / 3, rel=1e-12)
        assert by_k[10][path].averaged_evaluations == 3


def test_the_cli_reports_the_mean_of_the_last_k_beside_the_last(runs, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["report", str(runs), "--out", str(out), "--final-evaluations", "2"]) == 0
    rows = read_csv(out / "runs.csv")
    assert len(rows) == 18
    for row in rows:
        returns = evaluations(runs / row["run"])
        assert float(row["final_return"]) == pytest.approx(np.mean(returns[-2:]), rel=1e-12)
        assert float(row["last_evaluation"]) == returns[-1]
        assert row["evaluations_averaged"] == "2"
    md = (out / "report.md").read_text()
    assert "A run's final score, which every comparison ranks, is the mean of the last 2" in md
    assert "Final score (the mean of the last 2 evaluations of each run):" in md
    # No suite declared a primary comparison: no such section, and every interval secondary.
    assert "## Primary comparison" not in md and "## Secondary comparisons" in md
    assert "declares none of them primary" in md


@pytest.mark.parametrize("bad", ["0", "-1"])
def test_the_cli_refuses_a_final_evaluations_below_1_and_writes_nothing(
    runs, tmp_path, capsys, bad
):
    out = tmp_path / "report"
    assert main(["report", str(runs), "--out", str(out), "--final-evaluations", bad]) == 2
    err = capsys.readouterr().err
    assert f"polyrl report: error: --final-evaluations must be an integer >= 1, got {bad}" in err
    assert not out.exists()


def test_the_declared_pair_is_primary_and_every_other_comparison_secondary(report):
    out, _ = report
    for task in POOLED:
        slug = task.replace("/", "_")
        rows = read_csv(out / f"{slug}_probability_of_improvement.csv")
        roles = {(r["polyrl_method"], r["baseline"]): r["comparison"] for r in rows}
        assert roles == {PRIMARY: "primary", ("polyrl-2021 + ddpg", "pink + ddpg"): "secondary"}
    md = (out / "report.md").read_text()
    # The primary comparison opens the report, before any task's section.
    assert md.index("## Primary comparison") < md.index("## Pendulum-v1\n")


def test_the_primary_section_gives_each_pooled_task_and_the_pooled_estimate(report, runs):
    out, built = report
    rows = read_csv(out / "primary_comparison.csv")
    assert [r["task"] for r in rows] == [*sorted(POOLED), "pooled over 2 task(s)"]
    assert all((r["method"], r["against"]) == PRIMARY for r in rows)
    for row in rows[:2]:
        assert (row["method_seeds"], row["against_seeds"]) == ("2", "2")
        task_rows = read_csv(out / f"{row['task']}_probability_of_improvement.csv")
        (same,) = [r for r in task_rows if r["comparison"] == "primary"]
        assert float(row["p"]) == float(same["p"])  # the task section's own row
    # Pooled: P averaged over the tasks.
    assert float(rows[2]["p"]) == pytest.approx(np.mean([float(r["p"]) for r in rows[:2]]))
    low, high = float(rows[2]["ci_low"]), float(rows[2]["ci_high"])
    assert low <= float(rows[2]["p"]) <= high
    assert [c.where for c in built.primary_comparison] == [*sorted(POOLED), "across the tasks"]


def test_the_apart_task_has_its_own_section_and_is_out_of_every_pooled_result(report):
    out, _ = report
    md = (out / "report.md").read_text()
    apart = md.index("## Reported apart: the tuning task")
    assert md.index(f"### {APART}\n") > apart
    assert f"\n## {APART}\n" not in md  # not among the pooled tasks' sections
    assert "NotATask-v0" not in md  # an apart task no run is on is passed over
    assert APART not in {r["task"] for r in read_csv(out / "primary_comparison.csv")}
    assert {r["task"] for r in read_csv(out / "normalization.csv")} == set(POOLED)
    # Its own comparisons are there, all secondary.
    slug = next(p.name for p in out.glob("Pendulum-v1__*_probability_of_improvement.csv"))
    assert {r["comparison"] for r in read_csv(out / slug)} == {"secondary"}
    # Its runs stay in runs.csv.
    assert sum(r["task"] == APART for r in read_csv(out / "runs.csv")) == 6


def test_the_secondary_section_counts_against_0_025_m(report):
    out, built = report
    rows = read_csv(out / "secondary_comparisons.csv")
    # Per pooled task one secondary pair (against pink), on the apart task two, and the
    # across-task comparisons with the best baseline that are not the declared pair.
    across = read_csv(out / "probability_of_improvement_over_best_baseline.csv")
    m = 2 + 2 + sum(r["comparison"] == "secondary" for r in across)
    assert len(rows) == m and built.secondary_comparisons.intervals == m
    assert built.secondary_comparisons.expected_per_side == pytest.approx(0.025 * m)
    above = sum(float(r["ci_low"]) > 0.5 for r in rows)
    below = sum(float(r["ci_high"]) < 0.5 for r in rows)
    assert (built.secondary_comparisons.above, built.secondary_comparisons.below) == (
        above,
        below,
    )
    md = (out / "report.md").read_text()
    section = md[md.index("## Secondary comparisons") :]
    expected = f"{built.secondary_comparisons.expected_per_side:.2f}"  # 0.025·m, rounded
    assert f"| above | {above} | {expected} |" in section
    assert f"| below | {below} | {expected} |" in section
    assert re.search(rf"m = {m} intervals of P\(X > Y\) besides the primary comparison", section)
