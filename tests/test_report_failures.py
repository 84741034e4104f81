"""Failures are not wins: a report over methods that never reach their task's goal shows
them as both failing, with P(X > Y) = 0.5 exactly, not as one beating the other by the
smallest difference; ties within the tolerance count one half; the seeds that reached the
goal are counted (``polyrl.reporting.success``)."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from rliable import metrics

from polyrl.cli.main import main
from polyrl.envs import SuccessThreshold, success_threshold
from polyrl.reporting.estimators import fail_as_ties, improvement_probability, pair_counts
from polyrl.reporting.statistics import probability_of_improvement
from polyrl.reporting.success import parse_success_thresholds

# Tiny runs (tests/conftest.py): two cycles of Algorithm 1, evaluated every 200 steps.
TINY = {
    "steps": 400, "eval_every": 200, "checkpoint_every": 200, "learning_starts": 50,
    "train_every": 50, "exploration_steps": 150, "policy_steps": 50,
}  # fmt: skip
SEEDS = (0, 1, 2)
# Pendulum's reward is -(θ² + 0.1 θ'² + 0.001 u²): a return of 0 is the pendulum upright
# and still with no torque from the first step, which no run reaches. Every run fails a
# threshold of 0, each with its own return.
PENDULUM = "Pendulum-v1"
SPARSE = "polyrl/SparseHopper-v0"  # 1 on each step 1 m past the start: 400 steps reach none


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def runs(tmp_path_factory, tiny_run):
    """PolyRL-DDPG and DDPG with Gaussian noise, three seeds each, on Pendulum, and one
    seed each on the sparse Hopper."""
    root = tmp_path_factory.mktemp("failing")
    for explorer in ("polyrl", "gaussian"):
        for seed in SEEDS:
            tiny_run(root / "pendulum" / f"{explorer}-{seed}", explorer=explorer, seed=seed, **TINY)
        tiny_run(root / "sparse" / f"{explorer}-0", env=SPARSE, explorer=explorer, **TINY)
    return root


def final_returns(root, explorer, seeds=SEEDS):
    out = []
    for seed in seeds:
        rows = read_csv(root / f"{explorer}-{seed}" / "metrics.csv")
        out.append(
            [float(r["eval_return"]) for r in rows if r["eval_return"] not in ("", "nan")][-1]
        )
    return np.array(out)


def test_two_methods_failing_on_every_seed_are_both_failing_not_one_ahead(runs, tmp_path):
    root = runs / "pendulum"
    p, g = final_returns(root, "polyrl"), final_returns(root, "gaussian")
    assert (p < 0).all() and (g < 0).all()
    # The estimate without failures ranks these failing runs by how little they failed.
    assert metrics.probability_of_improvement(p.reshape(-1, 1), g.reshape(-1, 1)) != 0.5
    out = tmp_path / "report"
    argv = ["report", str(root), "--out", str(out), "--success-threshold", f"{PENDULUM}=0"]
    assert main(argv) == 0
    (poi,) = read_csv(out / f"{PENDULUM}_probability_of_improvement.csv")
    assert float(poi["p"]) == 0.5
    assert float(poi["ci_low"]) == 0.5 == float(poi["ci_high"])
    assert (poi["pairs"], poi["both_fail_pairs"], poi["tie_pairs"]) == ("9", "9", "0")
    table = {r["method"]: r for r in read_csv(out / f"{PENDULUM}_final_returns.csv")}
    for method in ("polyrl + ddpg", "gaussian + ddpg"):
        assert (table[method]["reached_final"], table[method]["reached_training"]) == ("0", "0")
    runs_csv = read_csv(out / "runs.csv")
    assert len(runs_csv) == 6
    assert {(r["reached_final"], r["reached_training"]) for r in runs_csv} == {("0", "0")}
    md = (out / "report.md").read_text()
    assert "0.50 (both fail on every seed)" in md
    assert "9 of 9 pairs" in md
    assert "0/3 reached" in md
    assert "Success threshold: return ≥ 0 (given to the report)" in md
    assert "No compared seed of any method reached the success threshold" in md


def test_a_sparse_task_counts_its_seeds_against_its_own_threshold(runs, tmp_path):
    root = runs / "sparse"
    out = tmp_path / "report"
    assert main(["report", str(root), "--out", str(out)]) == 0
    slug = SPARSE.replace("/", "_")
    table = {r["method"]: r for r in read_csv(out / f"{slug}_final_returns.csv")}
    for explorer in ("polyrl", "gaussian"):
        rows = read_csv(root / f"{explorer}-0" / "metrics.csv")
        trained = [float(r["train_return"]) for r in rows if r["train_return"] not in ("", "nan")]
        row = table[f"{explorer} + ddpg"]
        assert row["reached_final"] == "0"  # a final evaluation return of 0: nothing rewarded
        assert row["reached_training"] == str(int(any(t > 0 for t in trained)))
    (poi,) = read_csv(out / f"{slug}_probability_of_improvement.csv")
    assert float(poi["p"]) == 0.5
    assert (poi["pairs"], poi["both_fail_pairs"]) == ("1", "1")
    md = (out / "report.md").read_text()
    assert "Success threshold: return > 0" in md
    assert "both fail on every seed" in md


def test_a_task_without_a_threshold_keeps_rliables_estimate(runs, tmp_path):
    root = runs / "pendulum"
    out = tmp_path / "report"
    assert main(["report", str(root), "--out", str(out)]) == 0
    (poi,) = read_csv(out / f"{PENDULUM}_probability_of_improvement.csv")
    p, g = final_returns(root, "polyrl"), final_returns(root, "gaussian")
    expected = np.mean([(a > b) + 0.5 * (a == b) for a in p for b in g])
    assert float(poi["p"]) == pytest.approx(expected)
    assert poi["both_fail_pairs"] == "0"
    table = read_csv(out / f"{PENDULUM}_final_returns.csv")
    assert {r["reached_final"] for r in table} == {""}
    assert "No success threshold for this task" in (out / "report.md").read_text()


# --- the estimator on scores made by hand ------------------------------------------------


def test_pairs_within_the_tolerance_tie_and_a_clear_win_still_wins():
    x = np.array([[1.0], [2.0], [5.0]])
    y = np.array([[1.0 + 1e-9], [3.0]])
    # Without a tolerance, 1 + 1e-9 beats 1; within 1e-6 it is a tie.
    assert improvement_probability(x, y) == metrics.probability_of_improvement(x, y)
    assert improvement_probability(x, y, 1e-6) == pytest.approx((0.5 + 1 + 1 + 1) / 6)
    assert pair_counts(x, y, np.zeros_like(x, bool), np.zeros_like(y, bool), 1e-6) == (6, 0, 1)
    win = np.array([[10.0], [11.0]])
    assert improvement_probability(win, y, 1e-6) == 1.0
    assert improvement_probability(y, win, 1e-6) == 0.0


def test_both_fail_pairs_tie_and_the_rest_compare_as_before():
    threshold = SuccessThreshold(0.0, strict=True)
    x = np.array([0.0, 0.0, 3.0]).reshape(-1, 1)  # two failed, one reached
    y = np.array([0.0, 1.0]).reshape(-1, 1)  # one failed, one reached
    fx, fy = ~threshold.reached(x), ~threshold.reached(y)
    a, b = fail_as_ties(x, y, fx, fy)
    # Pairs: the two (failed, failed) tie; (failed, 1.0) lose twice; (3, 0) and (3, 1) win.
    assert improvement_probability(a, b) == pytest.approx((0.5 + 0.5 + 0 + 0 + 1 + 1) / 6)
    assert pair_counts(x, y, fx, fy) == (6, 2, 0)


def test_every_run_failing_gives_one_half_exactly_with_its_interval():
    x = np.array([-0.0, -0.02, -0.3, -0.05, -0.01])
    y = np.array([-0.1, -0.2, -0.15, -0.4, -0.12])
    assert probability_of_improvement(x, y)[0] == 21 / 25  # the smallest difference ranks them
    est = probability_of_improvement(
        x, y, failed_x=np.ones(5, bool), failed_y=np.ones(5, bool), tolerance=1e-6
    )
    assert est == (0.5, 0.5, 0.5)
    assert pair_counts(x.reshape(-1, 1), y.reshape(-1, 1), np.ones((5, 1), bool),
                       np.ones((5, 1), bool)) == (25, 25, 0)  # fmt: skip


def test_failures_average_over_tasks_and_the_bootstrap_is_reproducible():
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    fx, fy = np.zeros((5, 3), bool), np.zeros((5, 3), bool)
    fx[:, 0] = fy[:, 0] = True  # the first task: every run failed
    first = probability_of_improvement(x, y, 3, failed_x=fx, failed_y=fy, tolerance=1e-6)
    assert probability_of_improvement(x, y, 3, failed_x=fx, failed_y=fy, tolerance=1e-6) == first
    per_task = [0.5] + [float(np.mean(x[:, t, None] > y[None, :, t])) for t in (1, 2)]
    assert first[0] == pytest.approx(np.mean(per_task))
    assert first[1] <= first[0] <= first[2]


def test_the_catalogue_knows_which_tasks_pay_only_on_success():
    for task in ("polyrl/SparseHopper-v0", "polyrl/Maze2D-v0", "polyrl/Room2D-v0"):
        assert success_threshold(task) == SuccessThreshold(
            0.0, strict=True, why=success_threshold(task).why
        )
    maze = "gymnasium_robotics:PointMaze_UMaze-v3"
    assert success_threshold(maze).describe() == "return > 0"
    assert success_threshold(maze, {"reward_type": "dense"}) is None
    assert success_threshold("polyrl/SparseHopper-v0", {"threshold": 2.0}) is not None
    wrapped = [{"name": "gymnasium.wrappers:TransformReward", "kwargs": {}}]
    assert success_threshold("polyrl/SparseHopper-v0", wrappers=wrapped) is None
    for task in ("Hopper-v5", "polyrl/AntGather-v0", "Pendulum-v1"):
        assert success_threshold(task) is None


def test_given_thresholds_are_parsed_and_refused_when_malformed():
    assert parse_success_thresholds(["Hopper-v5=1000", "polyrl/Maze2D-v0=1"]) == {
        "Hopper-v5": 1000.0,
        "polyrl/Maze2D-v0": 1.0,
    }
    for bad in ("Hopper-v5", "=3", "Hopper-v5=x", "Hopper-v5=nan"):
        with pytest.raises(ValueError, match="TASK=VALUE"):
            parse_success_thresholds([bad])


def test_a_threshold_for_a_task_no_run_is_on_is_refused_and_nothing_written(runs, tmp_path, capsys):
    out = tmp_path / "report"
    argv = ["report", str(runs / "sparse"), "--out", str(out)]
    assert main([*argv, "--success-threshold", "Hopper-v5=1000"]) == 2
    assert "no run of the report is on" in capsys.readouterr().err
    assert main([*argv, "--success-threshold", "Hopper-v5"]) == 2
    assert "TASK=VALUE" in capsys.readouterr().err
    assert not out.exists()


def test_a_threshold_given_by_env_id_reaches_a_task_that_runs_with_wrappers(tiny_run, tmp_path):
    # A wrapped task's label carries its wrappers, so the catalogue gives it no threshold;
    # a threshold given for its env id (or its whole label) applies to it. Pendulum's
    # returns are all below 0: a threshold of -1e9 is reached by every run, one of 0 by none.
    wrapped = [{"name": "gymnasium.wrappers:TimeLimit", "kwargs": {"max_episode_steps": 100}}]
    root = tmp_path / "runs"
    for explorer in ("polyrl", "gaussian"):
        tiny_run(root / explorer, explorer=explorer, wrappers=wrapped, **TINY)
    for given, reached in ((f"{PENDULUM}=-1e9", "1"), (f"{PENDULUM}=0", "0")):
        out = tmp_path / f"report-{reached}"
        assert main(["report", str(root), "--out", str(out), "--success-threshold", given]) == 0
        (runs_csv,) = [read_csv(out / "runs.csv")]
        assert [r["task"].startswith(f"{PENDULUM} ") for r in runs_csv] == [True, True]
        assert {r["reached_final"] for r in runs_csv} == {reached}
        assert "given to the report" in (out / "report.md").read_text()
