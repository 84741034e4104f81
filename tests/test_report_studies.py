"""A study's report from real small runs: the across-task aggregates, the sensitivity
section and its tuning rule, and the per-run table; checked against independent sums."""

from __future__ import annotations

import csv
import itertools
import math

import numpy as np
import pytest
from scipy import stats

from polyrl.reporting.build import build_report
from polyrl.reporting.sensitivity_section import SensitivityPoint, tuned_value
from polyrl.reporting.study_page import StudyPage
from polyrl.settings import get_preset, resolve_config

LOOP = {
    "steps": 300,
    "eval_every": 150,
    "eval_episodes": 1,
    "eval_max_steps": 40,
    "log_every": 100,
    "checkpoint_every": 300,
    "learning_starts": 50,
    "train_every": 50,
}
TASKS = ("Pendulum-v1", "MountainCarContinuous-v0")
SIGMAS = (0.05, 0.4)


@pytest.fixture(scope="module")
def study(tmp_path_factory, tiny_run):
    """On two tasks, 2 seeds each of: DDPG with pink noise; DDPG with Gaussian noise at
    two σ (a sensitivity sweep); and PolyRL-2021 with DDPG. Tiny runs (tests/conftest.py)
    of ``LOOP``."""
    root = tmp_path_factory.mktemp("study")
    for task in TASKS:
        for seed in (0, 1):
            points = [("pink", {}), ("polyrl-2021", {})]
            points += [("gaussian", {"sigma": s}) for s in SIGMAS]
            for explorer, params in points:
                name = f"{task}-{explorer}-{params.get('sigma', '')}-{seed}"
                tiny_run(root / name, env=task, explorer=explorer, seed=seed, **params, **LOOP)
    return root


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def finals(runs_csv, task, method):
    return np.array(
        [float(r["final_return"]) for r in runs_csv if r["task"] == task and r["method"] == method]
    )


@pytest.fixture(scope="module")
def report(study, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    commands = {d.name: f"train {d.name} again" for d in study.iterdir()}
    built = build_report([study], out, study=StudyPage("A study of two tasks.", commands=commands))
    return out, built


def test_runs_csv_has_one_row_per_run_with_its_command(report, study):
    out, _ = report
    rows = read_csv(out / "runs.csv")
    assert len(rows) == len(TASKS) * 2 * 4
    assert {r["command"] for r in rows} == {f"train {d.name} again" for d in study.iterdir()}
    for r in rows:  # the final return is the run's own last evaluation
        metrics = read_csv(study / r["run"] / "metrics.csv")
        evals = [float(m["eval_return"]) for m in metrics if m["eval_return"] not in ("", "nan")]
        assert float(r["final_return"]) == evals[-1] and float(r["max_return"]) == max(evals)


def test_normalized_scores_and_their_iqm_match_an_independent_computation(report):
    out, _ = report
    rows = read_csv(out / "runs.csv")
    ranges = {r["task"]: r for r in read_csv(out / "normalization.csv")}
    aggregate = {r["method"]: r for r in read_csv(out / "aggregate_normalized_scores.csv")}
    assert set(aggregate) == {
        "pink + ddpg",
        "polyrl-2021 + ddpg",
        "gaussian + ddpg (sigma=0.05)",
        "gaussian + ddpg (sigma=0.4)",
    }
    for task in TASKS:
        every = np.array([float(r["final_return"]) for r in rows if r["task"] == task])
        assert float(ranges[task]["lowest_final_return"]) == every.min()
        assert float(ranges[task]["highest_final_return"]) == every.max()
    for method, row in aggregate.items():
        scores = []
        for task in TASKS:
            lo, hi = (
                float(ranges[task][k]) for k in ("lowest_final_return", "highest_final_return")
            )
            scores += list((finals(rows, task, method) - lo) / (hi - lo))
        # The IQM of 4 scores (2 seeds x 2 tasks) is the mean of the middle two: scipy's
        # 25% trimmed mean. A point estimate: exact to float rounding.
        assert float(row["iqm"]) == pytest.approx(stats.trim_mean(scores, 0.25), abs=1e-12)
        assert float(row["mean"]) == pytest.approx(np.mean(scores), abs=1e-12)
        assert float(row["iqm_ci_low"]) <= float(row["iqm"]) <= float(row["iqm_ci_high"])
    profile = [
        r for r in read_csv(out / "performance_profiles.csv") if r["method"] == "pink + ddpg"
    ]
    assert len(profile) == 101 and float(profile[0]["fraction_above"]) <= 1.0
    assert all(
        float(a["fraction_above"]) >= float(b["fraction_above"])
        for a, b in itertools.pairwise(profile)
    )


def test_polyrl_is_compared_with_the_best_baseline_by_normalized_iqm(report):
    out, built = report
    aggregate = {
        r["method"]: float(r["iqm"]) for r in read_csv(out / "aggregate_normalized_scores.csv")
    }
    baselines = {m: v for m, v in aggregate.items() if not m.startswith("polyrl")}
    best = max(baselines, key=baselines.get)
    (row,) = read_csv(out / "probability_of_improvement_over_best_baseline.csv")
    assert row["polyrl_method"] == "polyrl-2021 + ddpg" and row["baseline"] == best
    assert row["which"] == "best"  # every method here is DDPG: no second comparison
    p, low, high = built.against_best_baseline["polyrl-2021 + ddpg"]
    assert float(row["p"]) == p and 0.0 <= low <= p <= high <= 1.0
    # Independently: P(X > Y) + 0.5 P(X = Y) over the pairs of each task, averaged.
    rows = read_csv(out / "runs.csv")
    per_task = []
    for task in TASKS:
        x, y = finals(rows, task, "polyrl-2021 + ddpg"), finals(rows, task, best)
        per_task.append(np.mean([(a > b) + 0.5 * (a == b) for a in x for b in y]))
    assert p == pytest.approx(np.mean(per_task), abs=1e-12)
    md = (out / "report.md").read_text()
    assert "## Across the tasks" in md and "aggregate_normalized_scores.png" in md


def test_the_sensitivity_section_picks_the_best_sigma_per_task(report):
    out, _ = report
    rows = read_csv(out / "sensitivity.csv")
    assert {r["method"] for r in rows} == {"gaussian + ddpg"}  # the only varied setting
    assert {r["setting"] for r in rows} == {"explorer.sigma"}
    runs = read_csv(out / "runs.csv")
    for task in TASKS:
        mine = {float(r["value"]): r for r in rows if r["task"] == task}
        assert set(mine) == set(SIGMAS)
        means = {s: finals(runs, task, f"gaussian + ddpg (sigma={s})").mean() for s in SIGMAS}
        for s in SIGMAS:
            assert float(mine[s]["final_return_mean"]) == pytest.approx(means[s], abs=1e-9)
        chosen = [s for s in SIGMAS if mine[s]["chosen"] == "True"]
        # Pendulum's returns are continuous: two seeds' means do not tie.
        assert len(chosen) == 1 and chosen[0] == max(means, key=means.get)
    assert (out / "Pendulum-v1_sensitivity.png").stat().st_size > 10_000


def point(value, final, training):
    return SensitivityPoint(value, 2, final, final, final, training, None)


def test_the_tuning_rule_breaks_ties_by_training_return_then_the_default():
    # The highest mean final return wins outright.
    assert tuned_value([point(0.1, 1.0, 0.0), point(0.2, 2.0, 0.0)], default=0.1) == 0.2
    # Tied final returns (a sparse task nobody solved): the reward found in training.
    assert tuned_value([point(0.1, 0.0, 0.3), point(0.2, 0.0, 0.5)], default=0.1) == 0.2
    # Tied on both: the strategy's default where it was tried, else the smallest value.
    tied = [point(0.05, 0.0, 0.0), point(0.1, 0.0, 0.0), point(0.2, 0.0, 0.0)]
    assert tuned_value(tied, default=0.1) == 0.1
    assert tuned_value(tied, default=0.3) == 0.05
    # No training episode ended (nan) ranks below any that did.
    assert tuned_value([point(0.1, 0.0, math.nan), point(0.2, 0.0, 0.0)], default=0.1) == 0.2


def test_runs_that_vary_two_settings_form_one_curve_of_configurations(tmp_path):
    from polyrl.reporting.run_records import RunRecord
    from polyrl.reporting.sensitivity_section import sensitivities, varied_settings

    def record(explorer, final, training):
        return RunRecord(
            path=tmp_path / repr(explorer),
            env="Pendulum-v1",
            explorer="polyrl",
            agent="ddpg",
            seed=0,
            config={"loop": {"seed": 0}, "agent": {}, "explorer": explorer},
            eval_steps=np.array([400]),
            eval_returns=np.array([float(final)]),
            results=repr(explorer),
            training_return=training,
        )

    # A 2 x 2 grid of (Lp, b0): persistence Lp / b0 of 5 and 20 steps at b0 of 0.02 and
    # 0.08. Two tie on the final return; the training return parts them.
    grid = {(0.1, 0.02): (-900, 0.0), (0.4, 0.02): (-800, -5.0), (0.4, 0.08): (-800, -2.0),
            (1.6, 0.08): (-1000, 0.0)}  # fmt: skip
    runs = [
        record({"persistence_length": lp, "step_size": b0, "boundary": "reflect"}, *result)
        for (lp, b0), result in grid.items()
    ]
    both = ("explorer.persistence_length", "explorer.step_size")
    assert varied_settings(runs) == both
    assert varied_settings(runs[:1]) is None  # nothing differs
    clipped = {"persistence_length": 0.1, "step_size": 0.02, "boundary": "clip"}
    assert varied_settings([*runs, record(clipped, 0, 0.0)]) is None  # a name differs too
    (curve,) = sensitivities({"Pendulum-v1": runs})
    assert curve.settings == both and curve.method == "polyrl + ddpg"
    assert [p.value for p in curve.points] == sorted(grid)
    assert curve.default == (0.08, 0.0004)  # the chain's defaults, (Lp, b0)
    assert curve.chosen == (0.4, 0.08)
    # The chain in its own terms: the persistence in steps, then the step.
    assert curve.reading((0.4, 0.08)) == {"persistence_steps": 5.0, "step_size": 0.08}
    assert curve.reading_text((0.4, 0.02)) == "persistence_steps=20, step_size=0.02"


def test_the_tuning_rule_ranks_configurations_as_it_ranks_values():
    # The highest mean final return wins outright, then the training return.
    best = [point((0.1, 0.02), 1.0, 0.0), point((0.4, 0.02), 2.0, 0.0)]
    assert tuned_value(best, default=None) == (0.4, 0.02)
    trained = [point((0.1, 0.02), 0.0, 0.3), point((0.1, 0.08), 0.0, 0.5)]
    assert tuned_value(trained, default=(0.1, 0.02)) == (0.1, 0.08)
    # Tied on both: the default configuration, every setting at its default, where tried;
    # one setting at its default is not the default. Else the smallest tuple, in order.
    tied = [point((0.4, 0.02), 0.0, 0.0), point((0.1, 0.08), 0.0, 0.0)]
    assert tuned_value(tied, default=(0.1, 0.08)) == (0.1, 0.08)
    assert tuned_value(tied, default=(0.4, 0.08)) == (0.1, 0.08)
    assert tuned_value([*tied, point((0.1, 0.02), 0.0, 0.0)], default=(0.4, 0.08)) == (0.1, 0.02)
    # A default written by other arithmetic is still the default, returned as tried.
    assert tuned_value(tied, default=(0.1 + 0.2 + 0.1, 0.02)) == (0.4, 0.02)


def test_a_run_record_counts_the_training_episodes_that_ended(study):
    from polyrl.reporting.run_records import load_runs

    records, skipped = load_runs([study])
    assert not skipped and len(records) == len(TASKS) * 2 * 4
    for record in records:
        last = read_csv(record.path / "metrics.csv")[-1]
        # metrics.csv's episode column counts every ended episode; a 300-step run ends
        # one 200-step Pendulum episode and no 999-step MountainCar one.
        assert record.training_episodes == int(float(last["episode"]))
        assert record.training_episodes == (1 if record.env == "Pendulum-v1" else 0)


def test_a_studys_coverage_runs_on_the_workers_measure_each_strategy_walked_alone(tmp_path):
    from collections import defaultdict

    from polyrl.experiments.grid import RunPoint
    from polyrl.experiments.runner import Execution
    from polyrl.experiments.study import run_study
    from polyrl.reporting.coverage_section import coverage_measure
    from polyrl.reporting.exploration_runs import load_exploration_runs
    from polyrl.reporting.run_records import load_runs
    from polyrl.reporting.sensitivity_section import strategy_coverage
    from polyrl.settings.explore_config import ExploreConfig
    from polyrl.training.exploration_run import explore_alone

    task = "polyrl/Maze2D-v0"  # a task whose position the coverage measure reads
    runs = []
    for sigma in SIGMAS:
        layers = {
            "loop": {**LOOP, "env": task, "explorer": "gaussian", "seed": 0},
            "agent": {"hidden_sizes": (16, 16), "batch_size": 16},
            "explorer": {"sigma": sigma},
        }
        config = resolve_config(get_preset("fast"), layers)
        runs.append(RunPoint(f"sigma-{sigma}", {"explorer.sigma": sigma}, config))
    # The two training runs and the four coverage runs (2 σ x seeds 0, 1), 2 at a time.
    summary = run_study(runs, (300, 2), tmp_path / "study.toml", tmp_path, Execution(workers=2))
    assert (summary.total, summary.completed, summary.failed) == (6, 6, 0)
    by_task = defaultdict(list)
    for record in load_runs([tmp_path])[0]:
        by_task[record.env].append(record)
    assert len(by_task[task]) == 2  # the coverage runs are no training runs
    measured, units, note = strategy_coverage(by_task, load_exploration_runs([tmp_path]))
    # One point per σ, each the mean over seeds 0 and 1 of the strategy walking alone.
    assert sorted(value for _, _, (value,) in measured) == sorted(SIGMAS)
    for (_, _, (sigma,)), value in measured.items():
        direct = []
        for seed in (0, 1):
            walk = ExploreConfig.make("gaussian", {"sigma": sigma}, env=task, steps=300, seed=seed)
            direct.append(coverage_measure(task, explore_alone(walk).trace.positions)[0])
        assert value == np.mean(direct)  # the same walks, bit for bit
    assert list(units) == [task] and note == "300 steps on each of 2 seeds"


def test_a_polyrl_form_also_meets_the_best_baseline_on_its_own_learner(tmp_path):
    from polyrl.reporting.document import Document
    from polyrl.reporting.run_records import RunRecord
    from polyrl.reporting.suite_aggregate import suite_aggregate_section

    # Final returns per (task, method, seed): SAC's uniform warm-up is the best baseline,
    # pink noise the best one on DDPG, the learner of the PolyRL form.
    finals_of = {
        "polyrl + ddpg": [[3, 5, 4], [2, 6, 1]],
        "pink + ddpg": [[4, 1, 2], [5, 3, 0]],
        "uniform + sac": [[9, 8, 7], [9, 7, 8]],
    }
    by_task = {}
    for t, task in enumerate(("TaskA", "TaskB")):
        by_task[task] = [
            RunRecord(
                path=tmp_path / f"{task}-{method}-{seed}",
                env=task,
                explorer=method.split(" + ")[0],
                agent=method.split(" + ")[1],
                seed=seed,
                config={"loop": {"seed": seed}, "agent": {}, "explorer": {}},
                eval_steps=np.array([1000]),
                eval_returns=np.array([float(value)]),
                results=f"{task}{method}{seed}",
            )
            for method, values in finals_of.items()
            for seed, value in enumerate(values[t])
        ]
    result, intervals = suite_aggregate_section(Document("t"), by_task, tmp_path)
    rows = read_csv(tmp_path / "probability_of_improvement_over_best_baseline.csv")
    assert [(r["baseline"], r["which"]) for r in rows] == [
        ("uniform + sac", "best"),
        ("pink + ddpg", "best with the same learner"),
    ]

    def direct(x_name, y_name):  # P(X > Y) + 0.5 P(X = Y) per task, averaged
        return np.mean(
            [
                np.mean(
                    [
                        (a > b) + 0.5 * (a == b)
                        for a in finals_of[x_name][t]
                        for b in finals_of[y_name][t]
                    ]
                )
                for t in range(2)
            ]
        )

    assert float(rows[0]["p"]) == pytest.approx(direct("polyrl + ddpg", "uniform + sac"))
    assert float(rows[1]["p"]) == pytest.approx(direct("polyrl + ddpg", "pink + ddpg"))
    assert result["polyrl + ddpg"][0] == pytest.approx(float(rows[0]["p"]))
    # Chosen on the runs it is compared with, and no pair declared: every one secondary.
    assert [(c.against, c.role) for c in intervals] == [
        ("uniform + sac", "secondary"),
        ("pink + ddpg", "secondary"),
    ]
    assert {r["comparison"] for r in rows} == {"secondary"}
