"""The benchmark suites: the files shipped, what they expand to, and what they refuse."""

from __future__ import annotations

import re
from collections import Counter

import pytest

from polyrl.experiments import suites
from polyrl.experiments.estimate import Job, LearnerRate, estimate_job, makespan
from polyrl.experiments.study import coverage_points
from polyrl.experiments.suites import budget_names, load_suite, suite_names

DDPG_STRATEGIES = {"polyrl", "polyrl-2021", "gaussian", "ou", "pink"}
TASKS = {
    "dense": {
        "Swimmer-v5",
        "Reacher-v5",
        "Hopper-v5",
        "HalfCheetah-v5",
        "Walker2d-v5",
        "Humanoid-v5",
    },
    "sparse": {
        "polyrl/SparseHopper-v0",
        "polyrl/SparseHalfCheetah-v0",
        "polyrl/SparseAnt-v0",
        "polyrl/SparseSwimmer-v0",
    },
    "navigation": {
        "polyrl/Maze2D-v0",
        "gymnasium_robotics:PointMaze_UMaze-v3",
        "gymnasium_robotics:PointMaze_Medium-v3",
    },
}


def methods(runs):
    """(task, strategy, learner, warm-up strategy or None) -> seeds."""
    return Counter(
        (
            r.config.loop.env,
            r.config.loop.explorer,
            r.config.loop.agent,
            getattr(r.config.explorer, "strategy", None)
            if r.config.loop.explorer == "warmup"
            else None,
        )
        for r in runs
    )


@pytest.mark.parametrize("name", ["dense", "sparse", "navigation"])
@pytest.mark.parametrize("budget", ["small", "paper"])
def test_each_suite_runs_every_strategy_with_ddpg_and_sac_with_either_warm_up(name, budget):
    suite = load_suite(name, budget)
    expected = {(t, s, "ddpg", None) for t in TASKS[name] for s in DDPG_STRATEGIES} | {
        (t, "warmup", "sac", w) for t in TASKS[name] for w in ("polyrl-2021", "uniform")
    }
    if budget == "paper":  # gSDE with SB3's SAC: too costly for the small budget
        expected |= {(t, "gsde", "sb3-sac", None) for t in TASKS[name]}
    if name != "dense":  # VIME, the seed paper's baseline, on TRPO and on DDPG; TRPO alone
        expected |= {
            (t, e, a, None) for t in TASKS[name] for e, a in
            (("none", "sb3-trpo"), ("vime", "sb3-trpo"), ("vime", "ddpg"))
        }  # fmt: skip
    counts = methods(suite.runs)
    assert set(counts) == expected
    # Ten seeds where exploration decides the result, five on the dense tasks.
    assert set(counts.values()) == {suite.seeds} and suite.seeds == (5 if name == "dense" else 10)
    assert len({r.name for r in suite.runs}) == len(suite.runs) == len(expected) * suite.seeds
    assert {r.config.loop.seed for r in suite.runs} == set(range(suite.seeds))


def test_budgets_size_every_run_alike_and_paper_keeps_the_paper_numbers():
    assert suite_names() == [
        "dense", "navigation", "seed", "sensitivity-navigation", "sensitivity-sparse", "sparse",
        "tuning-sparse",
    ]  # fmt: skip
    assert all(budget_names(n) == ["small", "paper"] for n in ("dense", "navigation", "sparse"))
    small, paper = load_suite("sparse", "small"), load_suite("sparse", "paper")
    assert {r.config.loop.steps for r in small.runs} == {30_000}
    assert {r.config.loop.steps for r in paper.runs} == {1_000_000}
    ddpg = [r for r in paper.runs if r.config.loop.explorer == "polyrl"]
    assert {(r.config.loop.exploration_steps, r.config.agent.batch_size) for r in ddpg} == {
        (20_000, 32)
    }
    # The small budget's warm-up length reaches the warm-up strategy only.
    warm = {r.config.explorer.steps for r in small.runs if r.config.loop.explorer == "warmup"}
    assert warm == {5_000}
    maze = load_suite("navigation", "small")
    assert {r.config.agent.hidden_sizes for r in maze.runs} == {(64, 64)}


def test_seeds_and_steps_overrides_replace_the_budgets():
    suite = load_suite("navigation", "small", seeds=2, steps=1500)
    assert suite.seeds == 2 and len(suite.runs) == 10 * 3 * 2  # 10 methods, 3 mazes
    assert {r.config.loop.steps for r in suite.runs} == {1500}
    assert {r.config.loop.eval_every for r in suite.runs} == {10_000}  # the budget's own


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: load_suite("sprase"), "unknown suite 'sprase'; did you mean 'sparse'"),
        (lambda: load_suite("dense", "tiny"), "suite 'dense': unknown budget 'tiny'"),
        (lambda: load_suite("dense", seeds=0), "--seeds must be an integer >= 1, got 0"),
        (lambda: load_suite("dense", steps=-5), "--steps must be an integer >= 1, got -5"),
    ],
)
def test_unknown_names_and_bad_overrides_are_refused_in_one_line(call, message):
    with pytest.raises(ValueError, match=re.escape(message)) as err:
        call()
    assert "\n" not in str(err.value)


def write_suite(root, grid_lines: str, second_part: str = "") -> None:
    (root / "mine.toml").write_text(
        'env = ["polyrl/Maze2D-v0"]\n[budget.small]\nseeds = 1\nsteps = 1000\n'
        f'[[part]]\nname = "a"\n[part.grid]\n{grid_lines}\n{second_part}'
    )


def test_a_part_may_not_name_the_suites_axes_nor_repeat_a_run(tmp_path, monkeypatch):
    monkeypatch.setattr(suites, "SUITE_DIR", tmp_path)
    write_suite(tmp_path, 'explorer = ["gaussian"]\nseed = [0, 1]')
    with pytest.raises(ValueError, match="part 'a': the suite gives the 'seed' axis"):
        load_suite("mine")
    again = '[[part]]\nname = "b"\n[part.grid]\nexplorer = ["gaussian"]\n'
    write_suite(tmp_path, 'explorer = ["gaussian"]', again)
    with pytest.raises(ValueError, match=r"part 'b': run .* is also in an earlier part"):
        load_suite("mine")
    write_suite(tmp_path, 'explorer = ["gausian"]')
    with pytest.raises(ValueError, match="did you mean 'gaussian'"):
        load_suite("mine")


def test_the_estimate_adds_fixed_training_and_evaluation_costs_and_packs_the_workers():
    run = load_suite("navigation", "small", seeds=1, steps=20_000).runs[1]
    # 10 s fixed for a worker's first run of the kind, 1 s for a later one.
    rate = LearnerRate("ddpg", "off-policy", "polyrl/Maze2D-v0", 2000.0, 0.5, 10.0, 1.0)
    # Fixed + 20000 / 2000 s training + 2 evaluations (every 10000) of 0.5 s.
    job = estimate_job(run, rate, {"polyrl/Maze2D-v0": 1e-5})
    assert (job.first, job.later) == (pytest.approx(21.0), pytest.approx(12.0))
    assert job.evaluation == pytest.approx(1.0)
    # Measured on a task whose step costs 1e-4 s less: every training step, and each of
    # an evaluation's 5 x 1000 steps at most, pays the difference.
    other = LearnerRate("ddpg", "off-policy", "Other-v0", 2000.0, 0.5, 10.0, 1.0)
    costs = {"Other-v0": 1e-5, "polyrl/Maze2D-v0": 1.1e-4}
    assert estimate_job(run, other, costs).first == pytest.approx(
        10 + 20_000 * (1 / 2000 + 1e-4) + 2 * (0.5 + 5000 * 1e-4)
    )
    a, b = ("ddpg", "off-policy", "A-v0"), ("sac", "off-policy", "A-v0")
    assert makespan([Job(3.0, 3.0, a, 0.0)] * 3, workers=2) == 6.0
    assert makespan([Job(5.0, 5.0, a, 0.0), *[Job(1.0, 1.0, a, 0.0)] * 3], workers=2) == 5.0
    # Each worker pays the first-run cost once per kind: 10 + 1 on both workers, then a
    # new kind costs its first run again.
    assert makespan([Job(10.0, 1.0, a, 0.0)] * 4, workers=2) == 11.0
    assert makespan([*[Job(10.0, 1.0, a, 0.0)] * 2, Job(7.0, 2.0, b, 0.0)], workers=2) == 17.0
    assert makespan([Job(2.0, 2.0, a, 0.0)], workers=8) == 2.0 and makespan([], workers=2) == 0.0


def test_the_estimate_times_a_strategy_apart_where_it_trains_a_model_of_its_own():
    from polyrl.experiments.estimate import learner_key

    keys = {
        (r.config.loop.agent, r.config.loop.explorer): learner_key(r)
        for r in load_suite("seed", "small", seeds=1).runs
    }
    # VIME trains its dynamics model beside TRPO: a run of it is timed apart from TRPO's.
    assert keys["sb3-trpo", "vime"] == ("sb3-trpo", "off-policy", "vime")
    assert keys["sb3-trpo", "none"] == ("sb3-trpo", "off-policy", "")
    # An action strategy costs what the learner's loop costs: one timing for them all.
    assert keys["ddpg", "gaussian"] == ("ddpg", "off-policy", "")
    assert keys["ddpg", "polyrl"] == ("ddpg", "polyrl-ddpg", "")
    run = next(
        r for r in load_suite("seed", "small", seeds=1).runs if r.config.loop.explorer == "vime"
    )
    rate = LearnerRate("sb3-trpo", "off-policy", run.config.loop.env, 500.0, 1.0, 10.0, 1.0, "vime")
    assert estimate_job(run, rate, {run.config.loop.env: 1e-4}).kind == (
        "sb3-trpo", "off-policy", "vime", run.config.loop.env
    )  # fmt: skip


SENSITIVITY = {
    "sensitivity-sparse": "polyrl/SparseHopper-v0",
    "sensitivity-navigation": "polyrl/Maze2D-v0",
}
SCALE = {
    "polyrl": "step_size",
    "polyrl-2021": "angle_mean",
    "gaussian": "sigma",
    "ou": "sigma",
    "pink": "sigma",
}


@pytest.mark.parametrize("name", sorted(SENSITIVITY))
def test_the_sensitivity_studies_try_five_values_per_strategy_on_two_disjoint_seeds(name):
    suite = load_suite(name)
    assert suite.envs == [SENSITIVITY[name]] and suite.first_seed == 100
    reported = {
        r.config.loop.seed for n in ("dense", "sparse", "navigation") for r in load_suite(n).runs
    }
    tuning = {r.config.loop.seed for r in suite.runs}
    assert tuning == {100, 101} and not tuning & reported
    values = Counter()
    for r in suite.runs:
        assert r.config.loop.agent == "ddpg"
        values[
            (r.config.loop.explorer, getattr(r.config.explorer, SCALE[r.config.loop.explorer]))
        ] += 1
    per_strategy = Counter(strategy for strategy, _ in values)
    # The tuning study gives every strategy the same budget; the maze's studies the two
    # PolyRL forms alone.
    tried = SCALE if name == "sensitivity-sparse" else ("polyrl", "polyrl-2021")
    assert per_strategy == {s: 5 for s in tried}
    assert set(values.values()) == {2}  # each value on both tuning seeds
    # The first form's persistence Lp / b0 spans two orders of magnitude.
    persistence = [0.08 / b for (s, b) in values if s == "polyrl"]
    assert max(persistence) / min(persistence) == pytest.approx(100)
    # The report measures each strategy alone at each value.
    assert suite.coverage_steps == 20_000 and suite.coverage_seeds == 3


# Each method of the tuning study: its scale setting (the one every strategy spans by 16).
TUNED_SCALE = {**SCALE, "vime": "eta"}


def test_the_tuning_study_gives_every_method_nine_configurations_spanning_16_on_three_seeds():
    suite = load_suite("tuning-sparse")
    # The tuning task is one task, reported apart; its seeds are disjoint from the suites'.
    assert suite.envs == ["polyrl/SparseHopper-v0"]
    reported = {
        r.config.loop.seed for n in ("dense", "sparse", "navigation") for r in load_suite(n).runs
    }
    tuning = {r.config.loop.seed for r in suite.runs}
    assert tuning == {100, 101, 102} and not tuning & reported
    configs: dict[tuple[str, str], Counter] = {}
    for r in suite.runs:
        explorer = r.config.loop.explorer
        method = (explorer, r.config.loop.agent)
        key = (getattr(r.config.explorer, TUNED_SCALE[explorer]),)
        if explorer == "polyrl":  # the chain's own two axes: its persistence and its step
            key += (r.config.explorer.persistence_length / r.config.explorer.step_size,)
        configs.setdefault(method, Counter())[key] += 1
    assert set(configs) == {
        *((s, "ddpg") for s in SCALE), ("vime", "ddpg"), ("vime", "sb3-trpo")
    }  # fmt: skip
    for method, counts in configs.items():
        assert len(counts) == 9 and set(counts.values()) == {3}, method  # 9 configs x 3 seeds
        scales = [key[0] for key in counts]
        assert max(scales) / min(scales) == pytest.approx(16, rel=0.01), method
    # The first form's persistence Lp / b0 (5, 20, 80 steps) moves apart from its step b0.
    grid = {(round(p), b) for b, p in configs[("polyrl", "ddpg")]}
    assert grid == {(p, b) for p in (5, 20, 80) for b in (0.004, 0.016, 0.064)}


SEED_TASKS = TASKS["dense"] | {"polyrl/SwimmerGather-v0"}


@pytest.mark.parametrize("budget", ["small", "paper"])
def test_the_seed_suite_sets_the_paper_s_methods_side_by_side_at_its_preset(budget):
    suite = load_suite("seed", budget)
    by_method = Counter(
        (r.config.loop.env, r.config.loop.algorithm, r.config.loop.agent, r.config.loop.explorer)
        for r in suite.runs
    )
    methods = {
        ("polyrl-ddpg", "ddpg", "polyrl"),
        ("off-policy", "ddpg", "gaussian"),
        ("off-policy", "sb3-trpo", "none"),
        ("off-policy", "sb3-trpo", "vime"),
    }
    assert set(by_method) == {(t, *m) for t in SEED_TASKS for m in methods}
    assert set(by_method.values()) == {5}
    assert {r.config.loop.steps for r in suite.runs} == {
        {"small": 100_000, "paper": 1_000_000}[budget]
    }
    ddpg = [r.config for r in suite.runs if r.config.loop.agent == "ddpg"]
    # every DDPG run, PolyRL's and the noise's, learns with the paper preset's settings
    assert {
        (c.agent.hidden_sizes, c.agent.batch_size, c.agent.actor_lr, c.agent.reward_scale)
        for c in ddpg
    } == {((32, 32), 32, 1e-3, 0.01)}
    gaussian = [c for c in ddpg if c.loop.explorer == "gaussian"]
    assert {c.explorer.sigma for c in gaussian} == {0.1}
    chain = [c for c in ddpg if c.loop.explorer == "polyrl"]
    assert {(c.explorer.step_size, c.explorer.persistence_length) for c in chain} == {
        (0.0004, 0.08)
    }
    assert {(c.loop.exploration_steps, c.loop.policy_steps) for c in chain} == {(20_000, 1000)}


def test_a_part_may_run_at_some_budgets_only_and_seeds_may_start_elsewhere(tmp_path, monkeypatch):
    monkeypatch.setattr(suites, "SUITE_DIR", tmp_path)
    (tmp_path / "mine.toml").write_text(
        'env = ["polyrl/Maze2D-v0"]\n[budget.small]\nseeds = 2\nfirst_seed = 7\nsteps = 1000\n'
        "[budget.paper]\nseeds = 1\n"
        '[[part]]\nname = "a"\n[part.grid]\nexplorer = ["gaussian"]\n'
        '[[part]]\nname = "b"\nbudgets = ["paper"]\n[part.grid]\nexplorer = ["pink"]\n'
    )
    small, paper = load_suite("mine", "small"), load_suite("mine", "paper")
    assert {(r.config.loop.explorer, r.config.loop.seed) for r in small.runs} == {
        ("gaussian", 7),
        ("gaussian", 8),
    }
    assert {r.config.loop.explorer for r in paper.runs} == {"gaussian", "pink"}
    text = (tmp_path / "mine.toml").read_text()
    (tmp_path / "mine.toml").write_text(text.replace('budgets = ["paper"]', 'budgets = ["papr"]'))
    with pytest.raises(ValueError, match="part 'b': unknown budget 'papr'; did you mean 'paper'"):
        load_suite("mine")


def test_select_runs_keeps_the_named_runs_and_refuses_an_unknown_one():
    suite = load_suite("navigation", seeds=2)
    name = suite.runs[3].name
    chosen = suites.select_runs(suite, [name, name])
    assert [r.name for r in chosen.runs] == [name] and chosen.envs == ["polyrl/Maze2D-v0"]
    sparse = load_suite("sparse")
    hopper = [r.name for r in sparse.runs if r.config.loop.env == "polyrl/SparseHopper-v0"]
    assert suites.select_runs(sparse, hopper).envs == ["polyrl/SparseHopper-v0"]
    with pytest.raises(ValueError, match=r"unknown run .*; did you mean"):
        suites.select_runs(suite, [name + "x"])


# The study each suite's small budget takes its values from.
TUNED_BY = {"dense": "sensitivity-sparse", "sparse": "tuning-sparse", "navigation": "tuning-sparse"}


def _configuration(run) -> tuple[str, str, tuple[float, ...]]:
    """(strategy, learner, the values of the settings a tuning study varies)."""
    explorer, params = run.config.loop.explorer, run.config.explorer
    if explorer == "polyrl":
        values = (params.persistence_length, params.step_size)
    else:
        values = (getattr(params, TUNED_SCALE[explorer]),)
    return explorer, run.config.loop.agent, values


@pytest.mark.parametrize("name", sorted(TUNED_BY))
def test_small_budgets_take_a_configuration_their_tuning_study_tried_paper_the_defaults(name):
    study = load_suite(TUNED_BY[name]).runs
    tried = {_configuration(r) for r in study}
    angles = {
        r.config.explorer.angle_mean for r in study if r.config.loop.explorer == "polyrl-2021"
    }
    small: dict[tuple[str, str], set] = {}
    for r in load_suite(name, "small").runs:
        if r.config.loop.explorer in TUNED_SCALE:
            small.setdefault((r.config.loop.explorer, r.config.loop.agent), set()).add(
                _configuration(r)
            )
        elif getattr(r.config.explorer, "strategy", None) == "polyrl-2021":  # SAC's warm-up
            assert r.config.explorer.params["angle_mean"] in angles
    vime = set() if name == "dense" else {("vime", "ddpg"), ("vime", "sb3-trpo")}
    assert set(small) == {(s, "ddpg") for s in SCALE} | vime
    for configurations in small.values():
        (configuration,) = configurations  # one per method, on every task and seed
        assert configuration in tried
    paper = load_suite(name, "paper").runs
    b0 = {r.config.explorer.step_size for r in paper if r.config.loop.explorer == "polyrl"}
    assert b0 == {0.0004}  # the paper's own
    eta = {r.config.explorer.eta for r in paper if r.config.loop.explorer == "vime"}
    assert eta == (set() if name == "dense" else {0.001})  # VIME's own


def test_a_budget_takes_its_included_settings_under_its_own_values(tmp_path, monkeypatch):
    monkeypatch.setattr(suites, "SUITE_DIR", tmp_path)
    monkeypatch.setattr(suites, "SETTINGS_DIR", tmp_path / "settings")
    (tmp_path / "settings").mkdir()
    (tmp_path / "settings" / "shared.toml").write_text(
        "steps = 3000\n[explorer.gaussian]\nsigma = 0.4\n[explorer.ou]\nsigma = 0.6\n"
    )
    suite = (
        'env = ["polyrl/Maze2D-v0"]\n[budget.small]\nseeds = 1\ninclude = ["shared"]\n'
        "steps = 1000\n[budget.small.explorer.ou]\nsigma = 0.9\n"
        '[[part]]\nname = "a"\n[part.grid]\nexplorer = ["gaussian", "ou"]\n'
    )
    (tmp_path / "mine.toml").write_text(suite)
    runs = {r.config.loop.explorer: r.config for r in load_suite("mine").runs}
    assert runs["gaussian"].explorer.sigma == 0.4  # from the included file
    assert runs["ou"].explorer.sigma == 0.9  # the budget's own value wins
    assert {c.loop.steps for c in runs.values()} == {1000}
    (tmp_path / "mine.toml").write_text(suite.replace('["shared"]', '["shard"]'))
    with pytest.raises(
        ValueError,
        match=r"\[budget.small\] include: unknown settings 'shard'; did you mean 'shared'",
    ):
        load_suite("mine")
    (tmp_path / "mine.toml").write_text(suite.replace('["shared"]', '"shared"'))
    with pytest.raises(ValueError, match="include must be a list of settings names"):
        load_suite("mine")


def test_the_suites_state_the_tuned_values_once():
    # Each suite takes them from one file, not a copy of its own: the dense suite the
    # earlier study's (its committed results reproduce), sparse and navigation the later.
    included = {"dense": "tuned-small", "sparse": "tuning-sparse", "navigation": "tuning-sparse"}
    for name, settings in included.items():
        text = suites.suite_path(name).read_text()
        assert f'include = ["{settings}"]' in text and "sigma" not in text
    sigma = {
        (name, r.config.loop.explorer): r.config.explorer.sigma
        for name in included
        for r in load_suite(name).runs
        if r.config.loop.explorer in ("gaussian", "ou", "pink")
    }
    assert sigma == {
        ("dense", "gaussian"): 0.4, ("dense", "ou"): 0.6, ("dense", "pink"): 0.3,
        **{(n, "gaussian"): 0.4 for n in ("sparse", "navigation")},
        **{(n, "ou"): 1.2 for n in ("sparse", "navigation")},
        **{(n, "pink"): 0.6 for n in ("sparse", "navigation")},
    }  # fmt: skip


def test_a_suite_s_tasks_can_be_chosen_and_an_unknown_one_is_refused():
    from polyrl.experiments.study import study_command, study_run_names
    from polyrl.experiments.suites import select_tasks

    medium = "gymnasium_robotics:PointMaze_Medium-v3"
    suite = select_tasks(load_suite("navigation", "small"), [medium])
    assert suite.envs == [medium] and {r.config.loop.env for r in suite.runs} == {medium}
    assert len(suite.runs) == 10 * 10  # 10 methods, 10 seeds
    assert study_command(suite, None)[5:7] == ["--task", medium]
    # Its study directory holds its 100 runs and 15 coverage runs (5 walks x 3 seeds).
    names = study_run_names(suite)
    assert len(names) == 100 + 15 and all("PointMaze_Medium" in n for n in names)
    with pytest.raises(ValueError, match=r"unknown task .*did you mean 'gymnasium_robotics:Po"):
        select_tasks(load_suite("navigation", "small"), ["gymnasium_robotics:PointMaze_Medim-v3"])


def test_benchmark_refuses_an_unknown_task_before_anything_is_written(tmp_path, capsys):
    from polyrl.cli.main import main

    out = tmp_path / "study"
    assert main(["benchmark", "navigation", "--task", "polyrl/Maze3D-v0", "--out", str(out)]) == 2
    assert "did you mean 'polyrl/Maze2D-v0'" in capsys.readouterr().err
    assert not out.exists()


def test_the_sparse_and_navigation_suites_declare_how_their_report_reads_them():
    from polyrl.experiments.suites import SuiteReport

    for budget in ("small", "paper"):
        sparse, navigation = load_suite("sparse", budget), load_suite("navigation", budget)
        primary = ("polyrl + ddpg", "gaussian + ddpg")
        assert sparse.report == SuiteReport(3, primary, ("polyrl/SparseHopper-v0",))
        assert navigation.report == SuiteReport(3, primary, ())
    assert load_suite("dense").report == SuiteReport()  # no [report]: today's reading


REPORT_SUITE = (
    'env = ["polyrl/Maze2D-v0", "Pendulum-v1"]\n[budget.small]\nseeds = 1\nsteps = 1000\n'
    '[[part]]\nname = "a"\n[part.grid]\nexplorer = ["gaussian", "polyrl"]\n'
)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("primery = 1", "unknown key 'primery'; did you mean 'primary'"),
        ("final_evaluations = 0", "final_evaluations must be an integer >= 1, got 0"),
        (
            'primary = { method = "polyrl + ddpg", against = "gausian + ddpg" }',
            "primary against: unknown method 'gausian + ddpg'; did you mean 'gaussian + ddpg'",
        ),
        (
            'primary = { method = "polyrl + ddpg", against = "polyrl + ddpg" }',
            "primary compares 'polyrl + ddpg' with itself",
        ),
        ('primary = { method = "polyrl + ddpg" }', "primary must be { method = "),
        (
            'apart = ["Pendulum-v2"]',
            "apart: unknown task 'Pendulum-v2'; did you mean 'Pendulum-v1'",
        ),
    ],
)
def test_a_suite_s_report_table_is_refused_in_one_line_naming_the_nearest(
    tmp_path, monkeypatch, table, message
):
    monkeypatch.setattr(suites, "SUITE_DIR", tmp_path)
    (tmp_path / "mine.toml").write_text(REPORT_SUITE + f"[report]\n{table}\n")
    with pytest.raises(ValueError, match=re.escape(message)) as err:
        load_suite("mine")
    assert "[report]" in str(err.value) and "\n" not in str(err.value)


def test_a_suite_s_report_table_names_its_methods_as_the_report_labels_them(tmp_path, monkeypatch):
    monkeypatch.setattr(suites, "SUITE_DIR", tmp_path)
    report = (
        '[report]\nfinal_evaluations = 2\napart = ["Pendulum-v1"]\n'
        'primary = { method = "polyrl + ddpg", against = "gaussian + ddpg" }\n'
    )
    # A grid axis the pair varies names the method by its value, as the report does.
    grid = REPORT_SUITE.replace('explorer = ["gaussian", "polyrl"]', 'explorer = ["gaussian"]')
    grid += '"explorer.sigma" = [0.1, 0.3]\n'
    grid += '[[part]]\nname = "b"\n[part.grid]\nexplorer = ["polyrl"]\n'
    (tmp_path / "mine.toml").write_text(grid + report)
    nearest = "did you mean 'gaussian + ddpg (sigma=0.3)' or 'gaussian + ddpg (sigma=0.1)'"
    with pytest.raises(ValueError, match=re.escape(nearest)):
        load_suite("mine")
    text = grid + report.replace('"gaussian + ddpg"', '"gaussian + ddpg (sigma=0.3)"')
    (tmp_path / "mine.toml").write_text(text)
    suite = load_suite("mine")
    assert suite.report.primary == ("polyrl + ddpg", "gaussian + ddpg (sigma=0.3)")
    assert suite.report.apart == ("Pendulum-v1",) and suite.report.final_evaluations == 2


def test_a_study_measures_each_walk_alone_and_not_a_bonus_or_a_policy():
    # The navigation suite runs VIME (a bonus on the rewards), TRPO with no strategy and
    # SAC's warm-ups beside the five walks: only the walks have a coverage of their own.
    suite = load_suite("navigation")
    points = coverage_points(suite.runs, suite.coverage_steps, suite.coverage_seeds)
    assert {p.config.explorer for p in points} == {
        "polyrl",
        "polyrl-2021",
        "gaussian",
        "ou",
        "pink",
    }
    assert len(points) == len(suite.envs) * 5 * suite.coverage_seeds
