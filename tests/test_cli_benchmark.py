"""`polyrl benchmark`: a suite's dry run with a measured estimate, refusals, a tiny real run."""

from __future__ import annotations

import re

import pytest

from polyrl.cli.main import main
from polyrl.envs.registration import MAZE_ID
from polyrl.experiments.store import SweepStore


@pytest.mark.slow
def test_dry_run_lists_the_sparse_suite_and_estimates_from_timed_runs(tmp_path, capsys):
    out = tmp_path / "study"
    argv = ["benchmark", "sparse", "--budget", "small", "--dry-run", "--out", str(out)]
    assert main([*argv, "--workers", "2"]) == 0
    printed = capsys.readouterr().out
    listed = [line for line in printed.splitlines() if "steps  pending" in line]
    assert len(listed) == 4 * 10 * 10  # tasks x methods x seeds
    assert any(line.startswith("polyrl_SparseAnt-v0__pink__ddpg__seed=9 ") for line in listed)
    assert f"400 runs in {out} (dry run: nothing trained)" in printed
    # One timed run per learner, loop and model: DDPG in Algorithm 1, DDPG and SAC in the
    # plain loop, TRPO, and DDPG and TRPO with VIME's model beside them.
    rates = re.findall(
        r"^  ([\w-]+) \+ ([\w-]+)( \+ vime)? on \S+: ([\d,]+) training env steps/s", printed, re.M
    )
    assert {(a, loop, vime) for a, loop, vime, _ in rates} == {
        ("ddpg", "polyrl-ddpg", ""),
        ("ddpg", "off-policy", ""),
        ("sac", "off-policy", ""),
        ("sb3-trpo", "off-policy", ""),
        ("ddpg", "off-policy", " + vime"),
        ("sb3-trpo", "off-policy", " + vime"),
    }
    assert all(float(sps.replace(",", "")) > 0 for *_, sps in rates)
    wall = re.search(r"estimated wall time: (?:(\d+) h )?(\d+) min with 2 run\(s\)", printed)
    assert wall is not None
    # The 5-seed suite's 140 runs of 30,000 steps took 56 min on two workers of a quiet
    # 2-core machine (docs/results.md), so an hour is a safe floor for these 400.
    assert 60 * int(wall.group(1) or 0) + int(wall.group(2)) >= 60
    assert not out.exists()


def test_unknown_suite_or_budget_is_refused_in_one_line_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(["benchmark", "sprase", "--dry-run", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unknown suite 'sprase'; did you mean 'sparse' or 'tuning-sparse'?" in err
    assert (
        "dense, navigation, seed, sensitivity-navigation, sensitivity-sparse, sparse, "
        "tuning-sparse" in err
    )
    assert err.count("\n") == 1
    assert main(["benchmark", "dense", "--budget", "huge", "--out", str(out)]) == 2
    assert "unknown budget 'huge'" in capsys.readouterr().err
    assert main(["benchmark", "dense", "--seeds", "0", "--out", str(out)]) == 2
    assert "--seeds must be an integer >= 1, got 0" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_a_tiny_navigation_study_completes_reports_and_resumes(tmp_path, capsys):
    out = tmp_path / "study"
    # The suite's own maze alone (--task: its 10 methods), with each strategy's coverage
    # runs; 1500 steps: past learning_starts (1000), so that SAC trains and is compared
    # (TRPO collects whole rollouts of 2,048 steps, so its runs end there).
    argv = ["benchmark", "navigation", "--task", MAZE_ID, "--seeds", "1", "--steps", "1500"]
    argv += ["--out", str(out)]
    assert main([*argv, "--workers", "2", "--no-progress"]) == 0
    printed = capsys.readouterr().out
    # 10 training runs and 15 coverage runs (5 walks alone x 3 seeds; SAC's warm-ups, TRPO
    # and VIME's bonus are not measured alone).
    assert "10 runs on 1 task(s)" in printed and "25 completed, 0 failed" in printed
    states = {s.name: s.state for s in SweepStore(out).states()}
    training = {k: v for k, v in states.items() if not k.startswith("coverage__")}
    assert len(training) == 10 and set(states.values()) == {"completed"}
    md = (out / "report" / "report.md").read_text()
    assert md.index("Benchmark suite navigation") < md.index("## polyrl/Maze2D-v0")
    command = "polyrl benchmark navigation --budget small --task polyrl/Maze2D-v0 --seeds 1"
    assert command + " --steps 1500" in md
    assert "PointMaze" not in md.split("Command:")[1]  # the other mazes' runs are not its
    goal = (out / "report" / "polyrl_Maze2D-v0_goal_episodes.csv").read_text().splitlines()
    assert goal[0] == "method,seed,episodes,goal_episodes" and len(goal) == 1 + 10
    # SAC with the PolyRL warm-up is a PolyRL form, compared with SAC's uniform warm-up.
    assert "| warmup + sac (strategy=polyrl-2021) | warmup + sac (strategy=uniform) |" in md
    # Each strategy alone on the maze ([coverage]): its free cells visited, from the layout.
    assert "free cells visited (of 32)" in md
    # The same command again trains nothing and reports again.
    assert main([*argv, "--workers", "2", "--no-progress"]) == 0
    assert "(25 skipped as already done)" in capsys.readouterr().out


@pytest.mark.slow
def test_a_row_of_runs_csv_trains_the_same_run_again(tmp_path, capsys, monkeypatch):
    import csv
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "reproduce_row", Path(__file__).parents[1] / "scripts" / "reproduce_row.py"
    )
    reproduce_row = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reproduce_row)

    name = "polyrl_Maze2D-v0__pink__ddpg__seed=1"
    out = tmp_path / "study"
    argv = ["benchmark", "navigation", "--seeds", "2", "--steps", "1200", "--only", name]
    assert main([*argv, "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    assert "1 runs on 1 task(s)" in capsys.readouterr().out  # and its strategy's coverage runs
    (row,) = list(csv.DictReader((out / "report" / "runs.csv").read_text().splitlines()))
    assert row["run"] == name and row["seed"] == "1"
    assert row["command"] == (
        "polyrl benchmark navigation --budget small --seeds 2 --steps 1200 "
        f"--only {name} --out reproduce/navigation-small"
    )
    # The script runs the row's command in a folder of its own: the same final return.
    work = tmp_path / "again"
    work.mkdir()
    expected, got = reproduce_row.reproduce(row, work)
    assert got == expected
    assert (work / "reproduce" / "navigation-small" / "runs" / name / "metrics.csv").exists()
    # An unknown run is refused with the closest names, before anything is written.
    bad = [
        "benchmark",
        "navigation",
        "--only",
        name.replace("pink", "pnik"),
        "--out",
        str(tmp_path / "x"),
    ]
    assert main(bad) == 2
    assert "unknown run" in capsys.readouterr().err and not (tmp_path / "x").exists()


# A suite of two tiny tasks whose [report] declares how its report reads the runs.
DECLARED_SUITE = """
env = ["Pendulum-v1", "MountainCarContinuous-v0"]
[budget.small]
seeds = 2
preset = "fast"
steps = 300
eval_every = 100
eval_episodes = 1
eval_max_steps = 40
log_every = 100
learning_starts = 50
train_every = 50
checkpoint_every = 300
[budget.small.agent]
hidden_sizes = [16, 16]
batch_size = 16
[report]
final_evaluations = 2
primary = { method = "polyrl-2021 + ddpg", against = "gaussian + ddpg" }
apart = ["MountainCarContinuous-v0"]
[[part]]
name = "ddpg"
[part.grid]
explorer = ["polyrl-2021", "gaussian"]
"""


@pytest.mark.slow
def test_benchmark_reports_the_suite_as_its_report_table_declares(tmp_path, capsys, monkeypatch):
    import csv

    from polyrl.experiments import suites

    monkeypatch.setattr(suites, "SUITE_DIR", tmp_path / "suites")
    (tmp_path / "suites").mkdir()
    (tmp_path / "suites" / "declared.toml").write_text(DECLARED_SUITE)
    out = tmp_path / "study"
    argv = ["benchmark", "declared", "--out", str(out), "--workers", "1", "--no-progress"]
    assert main(argv) == 0
    report = out / "report"
    md = (report / "report.md").read_text()
    assert "is the mean of the last 2 evaluations' returns" in md
    assert md.index("## Primary comparison") < md.index("## Pendulum-v1\n")
    assert md.index("## Reported apart: the tuning task") < md.index(
        "### MountainCarContinuous-v0\n"
    )
    with open(report / "primary_comparison.csv") as f:
        assert [r["task"] for r in csv.DictReader(f)] == ["Pendulum-v1", "pooled over 1 task(s)"]
    with open(report / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 8 and {r["evaluations_averaged"] for r in rows} == {"2"}
