"""Each kind of report figure, drawn from real small runs, reads alone: its titles lie on
the canvas, every axis that shows values has a label, methods go by their display
names, every mark has a legend entry, normalized scores say how they are normalized, and
maze pictures have a key.

The figures are caught as the report saves them (``polyrl.atomic.save_figure``) and
measured with the renderer that writes the PNG."""

from __future__ import annotations

import csv
import itertools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

from polyrl import atomic
from polyrl.envs.maze_drawing import GOAL_COLOR, START_COLOR
from polyrl.explore.trace import ExplorationTrace
from polyrl.reporting import figures, statistics
from polyrl.reporting.build import build_report
from polyrl.reporting.coverage_section import AREA_UNIT, coverage_measure, state_coverage_section
from polyrl.reporting.document import Document
from polyrl.reporting.method_names import display_name
from polyrl.reporting.outputs import save
from polyrl.reporting.run_records import load_runs
from polyrl.reporting.sensitivity_section import sensitivity_section
from polyrl.settings.explore_config import ExploreConfig
from polyrl.training.exploration_run import explore_alone

# Tiny runs (tests/conftest.py): two cycles of Algorithm 1, evaluated every 200 steps.
TINY = {
    "steps": 400, "eval_every": 200, "checkpoint_every": 200, "learning_starts": 50,
    "train_every": 50, "exploration_steps": 150, "policy_steps": 50,
}  # fmt: skip
# Pendulum's gravity given as an env kwarg: its task label carries the JSON, long enough
# that the learning curves' title needs two lines.
LONG_TASK = {"g": 9.81}
# Five σ a factor 2 apart, as the tuning study tried: one decade and a bit on a log axis.
SIGMAS = (0.025, 0.05, 0.1, 0.2, 0.4)
MAZE = "polyrl/Maze2D-v0"  # a maze with a fixed start and goal cell
# The chain tuned on its persistence length and its step together, as the tuning-sparse
# study does: (Lp, b0) pairs of a persistence Lp / b0 of 5 and 20 steps at steps b0 of 1%
# and 4% of Pendulum's box [-2, 2]. Its angle σ, 0.05 by default, is well under the
# sqrt(2 b0 / Lp) the chain allows.
JOINT = ((0.1, 0.02), (0.4, 0.02), (0.4, 0.08), (1.6, 0.08))


@dataclass
class Drawn:
    """What one saved figure shows, measured as its PNG is drawn."""

    canvas: Bbox
    titles: dict[str, Bbox] = field(default_factory=dict)  # text -> its extent
    legends: list[Bbox] = field(default_factory=list)  # each legend's extent
    unlabelled: list[str] = field(default_factory=list)  # axes showing values, no label
    legend: list[str] = field(default_factory=list)  # every legend's entries
    legend_colours: dict[str, tuple[float, ...]] = field(default_factory=dict)
    texts: list[str] = field(default_factory=list)  # every text drawn
    overlapping_ticks: list[tuple[str, str]] = field(default_factory=list)
    ylabels: list[str] = field(default_factory=list)


def measure(fig: Figure) -> Drawn:
    """The titles, labels, legends and tick labels of ``fig`` as the renderer lays them."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    drawn = Drawn(canvas=fig.bbox)
    texts = [t for t in fig.findobj(lambda a: hasattr(a, "get_text")) if t.get_visible()]
    drawn.texts = [t.get_text() for t in texts if t.get_text()]
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            continue
        if ax.title.get_text():
            drawn.titles[ax.title.get_text()] = ax.title.get_window_extent(renderer)
        if not ax.axison:
            continue
        # A twin's x axis is hidden whole; its tick labels still say they are visible.
        x_ticks = [t for t in ax.get_xticklabels() if t.get_visible() and t.get_text()]
        x_ticks = x_ticks if ax.xaxis.get_visible() else []
        y_ticks = [t for t in ax.get_yticklabels() if t.get_visible() and t.get_text()]
        y_ticks = y_ticks if ax.yaxis.get_visible() else []
        if x_ticks and not ax.get_xlabel():
            drawn.unlabelled.append(f"x axis of {ax.get_title()!r}")
        if y_ticks and not ax.get_ylabel():
            drawn.unlabelled.append(f"y axis of {ax.get_title()!r}")
        if ax.get_ylabel():
            drawn.ylabels.append(ax.get_ylabel())
        boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in x_ticks]
        drawn.overlapping_ticks += [
            (a, b) for (a, ba), (b, bb) in itertools.combinations(boxes, 2) if ba.overlaps(bb)
        ]
    if fig.get_suptitle():
        drawn.titles[fig.get_suptitle()] = fig._suptitle.get_window_extent(renderer)
    legends = [ax.get_legend() for ax in fig.axes] + list(fig.legends)
    for legend in (g for g in legends if g is not None):
        drawn.legends.append(legend.get_window_extent(renderer))
        for text, handle in zip(legend.get_texts(), legend.legend_handles, strict=True):
            drawn.legend.append(text.get_text())
            if hasattr(handle, "get_facecolor"):
                drawn.legend_colours[text.get_text()] = tuple(handle.get_facecolor())
    return drawn


@pytest.fixture(scope="module")
def figures_out(tmp_path_factory) -> Path:
    """The folder ``drawn`` draws every report and section into."""
    return tmp_path_factory.mktemp("report")


@pytest.fixture(scope="module")
def joint_runs(tmp_path_factory, tiny_run) -> Path:
    """The folder of PolyRL-DDPG's tiny runs on the ``JOINT`` (Lp, b0) pairs, seed 0."""
    joint = tmp_path_factory.mktemp("joint")
    for lp, b0 in JOINT:
        tiny_run(
            joint / f"polyrl-{lp}-{b0}", explorer="polyrl", persistence_length=lp, step_size=b0,
            seed=0, **TINY,
        )  # fmt: skip
    return joint


@pytest.fixture(scope="module")
def drawn(tmp_path_factory, tiny_run, joint_runs, figures_out) -> dict[str, Drawn]:
    """ "FOLDER/FILE" -> what it shows, for every figure of: a report of two Pendulum tasks
    (one with a long label) with PolyRL-DDPG and DDPG with Gaussian noise at five σ, one
    seed each; a report of SAC with its two warm-ups; the sensitivity figure with the
    coverage of each σ walked alone; the sensitivity section (joint/) of PolyRL-DDPG on
    the ``JOINT`` (Lp, b0) pairs, one seed each; the maze's coverage section; a map of
    positions."""
    root = tmp_path_factory.mktemp("runs")
    for kwargs, seed in itertools.product(({}, LONG_TASK), (0,)):
        name = f"{'g' if kwargs else 'plain'}-{seed}"
        tiny_run(root / f"{name}-polyrl", explorer="polyrl", seed=seed, env_kwargs=kwargs, **TINY)
        for sigma in SIGMAS:
            tiny_run(
                root / f"{name}-gaussian-{sigma}", explorer="gaussian", sigma=sigma, seed=seed,
                env_kwargs=kwargs, **TINY,
            )  # fmt: skip
    warmups = tmp_path_factory.mktemp("warmups")
    for strategy in ("uniform", "polyrl-2021"):
        tiny_run(
            warmups / strategy, explorer="warmup", strategy=strategy, agent="sac",
            env_kwargs=LONG_TASK, **TINY,
        )  # fmt: skip
    return draw_all(root, warmups, joint_runs, figures_out)


def draw_all(root: Path, warmups: Path, joint: Path, out: Path) -> dict[str, Drawn]:
    """Every figure of the fixture's data (``drawn``), drawn into ``out`` and measured."""
    # Each strategy walking the maze alone: the coverage section's data, and the
    # positions whose area is each σ's coverage on the sensitivity figure.
    walks = {
        (strategy, sigma): [
            explore_alone(
                ExploreConfig.make(strategy, params, env=MAZE, steps=300, seed=seed)
            ).trace
            for seed in (0, 1)
        ]
        for strategy, sigma, params in [
            *(("gaussian", s, {"sigma": s}) for s in SIGMAS),
            ("polyrl-2021", None, {}),
        ]
    }
    caught: dict[str, Drawn] = {}
    original = atomic.save_figure

    def catch(path: Path, fig: Figure, **kwargs) -> None:
        # "FOLDER/FILE", the report's staging folder left out of the name.
        parts = [p for p in Path(path).relative_to(out).parts if not p.startswith(".")]
        caught["/".join(parts)] = measure(fig)
        original(path, fig, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(atomic, "save_figure", catch)
        # The figures' layout, not their intervals, is under test: 200 bootstrap resamples
        # draw the same marks as the report's 2,000, in a tenth of the time.
        patch.setattr(statistics, "BOOTSTRAP_REPS", 200)
        build_report([root], out / "both")
        build_report([warmups], out / "warmups")
        by_task: dict[str, list] = {}
        for run in load_runs([root])[0]:
            by_task.setdefault(run.task, []).append(run)
        coverage = {
            (task, "gaussian + ddpg", (sigma,)): float(
                np.mean(
                    [coverage_measure(task, t.positions)[0] for t in walks[("gaussian", sigma)]]
                )
            )
            for task in by_task
            for sigma in SIGMAS
        }
        units = {task: coverage_measure(task, np.zeros((1, 2)))[1] for task in by_task}
        sensitivity_section(Document("t"), by_task, out / "coverage", coverage, units)
        sensitivity_section(Document("t"), {"Pendulum-v1": load_runs([joint])[0]}, out / "joint")
        traces: dict[str, list[ExplorationTrace]] = {
            "gaussian": walks[("gaussian", 0.1)],
            "polyrl-2021": walks[("polyrl-2021", None)],
        }
        state_coverage_section(Document("t"), out / "maze", MAZE, traces, 300)
        # The heat map a task that is no maze gets, of the same walks' positions.
        positions = {"gaussian, seed 0": walks[("gaussian", 0.1)][0].positions}
        save(
            figures.state_coverage(
                f"{MAZE}: visited positions", positions, ("x (cells)", "y (cells)")
            ),
            out / "positions.png",
        )
    return caught


def long_task_curves(drawn: dict[str, Drawn]) -> Drawn:
    (name,) = [n for n in drawn if n.startswith("both/Pendulum-v1__") and n.endswith("_curves.png")]
    return drawn[name]


def test_every_kind_of_figure_is_drawn(drawn):
    names = set(drawn)
    kinds = (
        "_curves.png", "_actions.png", "_chain.png", "_sensitivity.png",
        "aggregate_normalized_scores.png", "performance_profiles.png",
        "_state_coverage_by_strategy.png", "_exploration_paths.png", "positions.png",
    )  # fmt: skip
    for kind in kinds:
        assert any(n.endswith(kind) for n in names), kind


def inside(box: Bbox, canvas: Bbox) -> bool:
    return (
        canvas.x0 <= box.x0 and box.x1 <= canvas.x1 and canvas.y0 <= box.y0 and box.y1 <= canvas.y1
    )


def test_every_title_and_legend_lies_inside_its_canvas(drawn):
    # The long task's title is one the canvas cannot hold on one line.
    assert any(len(t) > 80 for t in long_task_curves(drawn).titles)
    for name, d in drawn.items():
        for title, box in d.titles.items():
            assert inside(box, d.canvas), (name, title)
        for box in d.legends:
            assert inside(box, d.canvas), (name, "legend")


def test_every_axis_that_shows_values_has_a_label(drawn):
    for name, d in drawn.items():
        assert d.unlabelled == [], name


def test_tick_labels_do_not_run_into_each_other(drawn):
    for name, d in drawn.items():
        assert d.overlapping_ticks == [], name


def test_methods_go_by_their_display_names(drawn):
    warm_up = "SAC, PolyRL 2021 form warm-up"
    assert display_name("warmup + sac (strategy=polyrl-2021)") == warm_up
    assert display_name("warmup + sac (polyrl-2021)") == warm_up
    assert display_name("gaussian + ddpg (sigma=0.1)") == "Gaussian + DDPG (sigma = 0.1)"
    assert display_name("pink + ddpg") == "pink + DDPG"
    assert display_name("polyrl + ddpg") == "PolyRL first form + DDPG"
    assert display_name("none + sb3-trpo") == "SB3's TRPO"
    assert display_name("vime + sb3-trpo") == "VIME + SB3's TRPO"
    warmups = [
        d for n, d in drawn.items() if n.startswith("warmups/") and n.endswith("_curves.png")
    ]
    assert [sorted(d.legend) for d in warmups] == [
        ["SAC, PolyRL 2021 form warm-up (n=1 seeds)", "SAC, uniform warm-up (n=1 seeds)",
         "shaded: 95% bootstrap CI"]
    ]  # fmt: skip
    aggregate = drawn["both/aggregate_normalized_scores.png"]
    assert "Gaussian + DDPG (sigma = 0.025)" in aggregate.texts
    for name, d in drawn.items():
        internal = [t for t in d.texts if "warmup +" in t or "sigma=" in t or "strategy=" in t]
        assert internal == [], name


def test_normalized_scores_say_how_they_are_normalized(drawn):
    for name in ("both/aggregate_normalized_scores.png", "both/performance_profiles.png"):
        titles = " ".join(drawn[name].titles).replace("\n", " ")
        assert "over 2 tasks" in titles, name
        assert "(final return - task's lowest) / (task's highest - lowest)" in titles, name
    assert set(drawn["both/aggregate_normalized_scores.png"].legend) == {
        "95% stratified bootstrap CI",
        "point estimate",
    }


def test_the_tuning_figure_keys_every_mark_and_gives_the_area_in_square_metres(drawn):
    (name,) = [n for n in drawn if n == "coverage/Pendulum-v1_sensitivity.png"]
    figure = drawn[name]
    assert AREA_UNIT in figure.ylabels and "m²" in AREA_UNIT
    assert sorted(figure.legend) == sorted(
        [
            "final return: mean over seeds, 95% CI",
            "value the tuning rule chose",
            f"{AREA_UNIT} of the strategy alone (right axis)",
        ]
    )
    assert "sigma (action units)" in figure.texts


def test_maze_pictures_have_a_key_to_start_goal_and_path(drawn):
    (name,) = [n for n in drawn if n.endswith("_exploration_paths.png")]
    key = drawn[name]
    for meaning, rgb in (("start cell", START_COLOR), ("goal cell", GOAL_COLOR)):
        assert key.legend_colours[meaning][:3] == pytest.approx(np.array(rgb) / 255)
    assert "path" in key.legend and "wall" in key.legend


def test_a_chain_tuned_on_its_persistence_and_step_is_read_in_its_own_terms(
    drawn, figures_out, joint_runs
):
    with open(figures_out / "joint" / "sensitivity.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(JOINT)
    assert {r["setting"] for r in rows} == {"explorer.persistence_length, explorer.step_size"}
    assert sorted(r["value"] for r in rows) == sorted(f"{lp}, {b0}" for lp, b0 in JOINT)
    assert {r["value"]: r["axes"] for r in rows}["0.4, 0.02"] == (
        "persistence_steps=20, step_size=0.02"
    )
    assert {r["axes"] for r in rows} == {
        f"persistence_steps={steps}, step_size={b0}" for steps in (5, 20) for b0 in (0.02, 0.08)
    }
    # The rule's pick from the runs themselves: one seed each, so a configuration's mean is
    # its run's final return, and Pendulum's continuous returns do not tie.
    finals = {}
    for run in load_runs([joint_runs])[0]:
        explorer = run.config["explorer"]
        finals[f"{explorer['persistence_length']}, {explorer['step_size']}"] = run.final_return
    assert len(set(finals.values())) == len(JOINT)
    (chosen,) = [r["value"] for r in rows if r["chosen"] == "True"]
    assert chosen == max(finals, key=finals.get)
    assert (figures_out / "joint" / "Pendulum-v1_sensitivity.png").stat().st_size > 10_000
    figure = drawn["joint/Pendulum-v1_sensitivity.png"]
    for title, box in figure.titles.items():
        assert inside(box, figure.canvas), title
    # One line per persistence, along the step, each with its legend entry.
    assert sorted(figure.legend) == [
        "configuration the tuning rule chose",
        "persistence_steps = 20 steps",
        "persistence_steps = 5 steps",
    ]
    assert "step_size (action units)" in figure.texts
