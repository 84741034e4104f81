"""A report's opening on exploration: how much of the task each strategy reaches.

Two measures, each stated with what it is:

- state coverage under pure exploration (``polyrl.experiments.coverage_study``): each
  strategy alone, equal steps, several seeds; in a maze (``envs.maze_map_of``: Maze2D,
  gymnasium-robotics' PointMaze and AntMaze), the free cells of its grid visited, and
  everywhere the area of the small cells the 2-D position passed through;
- in a maze with a sparse reward, the goals reached in training, read from each run's
  metrics.csv as the summed training-episode returns, which count what the maze's reward
  counts (``MazeMap.reward_counts``): in Maze2D an episode earns 1 if it reached the
  goal, which ends it, so the sum counts goal episodes; in gymnasium-robotics' mazes each
  step at the goal earns 1 and the episode goes on, so the sum counts steps at the goal.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import matplotlib.lines
import matplotlib.patches

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from polyrl.envs import GOAL_EPISODES, GOAL_STEPS
from polyrl.explore.trace import ExplorationTrace, visited_area
from polyrl.reporting import figures
from polyrl.reporting.action_maps import broken_at_jumps
from polyrl.reporting.document import Document
from polyrl.reporting.exploration_section import task_maze_map
from polyrl.reporting.outputs import save, task_slug, write_csv
from polyrl.reporting.run_records import RunRecord
from polyrl.reporting.style import method_styles

AREA_CELL = 0.05  # side of an area cell, position units (Maze2D's cells, else metres)
# The area's unit where a task is no maze, so its positions are metres: squared metres,
# counted in cells of AREA_CELL a side.
AREA_UNIT = f"area visited (m², {AREA_CELL:g} m cells)"


@dataclass(frozen=True)
class _GoalCount:
    """How a maze's goal count is named and said, by what its summed reward counts."""

    column: str  # the CSV column
    header: str  # the table's column
    counted: str  # what is counted, for the paragraph
    none: str  # the paragraph when no run counted any
    file: str  # the CSV's name after the task's slug


_GOAL_COUNTS = {
    GOAL_EPISODES: _GoalCount(
        column="goal_episodes",
        header="goal episodes",
        counted="episodes that reached the goal (the only reward, 1 on reaching it, which "
        "ends the episode)",
        none="No training episode of any method reached the goal at this budget",
        file="goal_episodes",
    ),
    GOAL_STEPS: _GoalCount(
        column="goal_steps",
        header="training steps at the goal",
        counted="steps at the goal (the only reward, 1 on each step within 0.45 m of the "
        "goal; the episode goes on, so this counts steps, not episodes)",
        none="No training step of any method was at the goal at this budget",
        file="goal_steps",
    ),
}


def state_coverage_section(
    doc: Document, out: Path, task: str, traces: dict[str, list[ExplorationTrace]], steps: int
) -> None:
    """The coverage heading, figures, table and CSV of ``traces`` (label -> per seed)."""
    slug = task_slug(task)
    maze = task_maze_map(task)
    free = maze.free_cells if maze is not None else None
    rows, measure = [], {}
    for label, per_seed in traces.items():
        values = []
        for seed, trace in enumerate(per_seed):
            area = visited_area(trace.positions, AREA_CELL)
            cells = maze.free_cells_visited(trace.positions) if maze is not None else None
            rows.append([label, seed, steps, cells, free, area])
            values.append(cells if maze is not None else area)
        measure[label] = values
    seeds = len(next(iter(traces.values())))
    doc.heading(f"{task}: state coverage of each strategy")
    unit = f"free cells visited (of {free})" if maze is not None else AREA_UNIT
    doc.paragraph(
        f"Each strategy alone drives {task} for {steps} steps on each of {seeds} seed(s), "
        "with no learning and the parameters its training runs use. Noise strategies act "
        "around a zero action here (in training, around the actor's action); chain "
        "strategies follow their chain, as in their exploration phases. Measured: "
        f"{unit}, and the area of the {AREA_CELL:g}-side cells the position passed "
        "through."
    )
    name = f"{slug}_state_coverage_by_strategy.png"
    save(_bars(f"{task}: {unit} under pure exploration", measure, unit), out / name)
    doc.figure(out / name, f"{task}: {unit}; the dots are seeds, the bars their mean.")
    first = {label: per_seed[0].positions for label, per_seed in traces.items()}
    paths = f"{slug}_exploration_paths.png"
    if maze is not None:
        images = {k: maze.picture(broken_at_jumps(xy)) for k, xy in first.items()}
        fig = figures.pictures(
            f"{task}: paths under pure exploration, seed 0", images, maze.picture_key()
        )
        save(fig, out / paths)
    else:
        save(
            figures.state_coverage(f"{task}: visited positions, seed 0", first, ("x", "y")),
            out / paths,
        )
    doc.figure(out / paths, f"{task}: where each strategy went on seed 0.")
    csv_name = f"{slug}_state_coverage.csv"
    write_csv(
        out / csv_name,
        ["strategy", "seed", "steps", "free_cells_visited", "free_cells", "area"],
        rows,
    )
    table = []
    for label, values in measure.items():
        areas = [r[5] for r in rows if r[0] == label]
        table.append([label, str(len(values)), _spread(values), _spread(areas)])
    doc.table(
        ["strategy", "seeds", unit + " (mean [min, max])", "area (mean [min, max])"],
        table,
        csv_name,
    )
    doc.bullets(_coverage_statements(measure, unit))


def goal_episodes_section(
    doc: Document, out: Path, task: str, methods: dict[str, list[RunRecord]]
) -> None:
    """In a maze with a sparse reward: the goals reached in training, per method (label ->
    runs), counted in what its reward counts (goal episodes, or steps at the goal)."""
    maze = task_maze_map(task)
    if maze is None or maze.reward_counts is None:
        return
    words = _GOAL_COUNTS[maze.reward_counts]
    slug = task_slug(task)
    rows, table = [], []
    for label, runs in sorted(methods.items()):
        counts = [(r.training_episodes, _summed_reward(r)) for r in runs]
        for r, (episodes, reached) in zip(runs, counts, strict=True):
            rows.append([label, r.seed, episodes, reached])
        found = sum(1 for _, reached in counts if reached > 0)
        total = sum(reached for _, reached in counts)
        table.append([label, str(len(runs)), str(total), f"{found} of {len(runs)}"])
    csv_name = f"{slug}_{words.file}.csv"
    write_csv(out / csv_name, ["method", "seed", "episodes", words.column], rows)
    doc.paragraph(
        f"{task}, during training: {words.counted}, summed over seeds, and the runs in "
        "which any did. A learner can only learn the way to the goal from runs that "
        "found it."
    )
    doc.table(["method", "seeds", words.header, "runs that found the goal"], table, csv_name)
    finals = [r.final_return for runs in methods.values() for r in runs]
    if all(row[2] == "0" for row in table):
        doc.paragraph(
            f"{words.none}: no learner had a reward to learn from, so the returns below "
            "compare nothing learned."
        )
    elif all(value == 0 for value in finals):
        found = ", ".join(f"{row[0]} ({row[2]} {words.header})" for row in table if row[2] != "0")
        doc.paragraph(
            f"Training found the goal only in {found}, and no learned policy reaches it "
            "at the last evaluation: every final return is 0, so the returns below tie at "
            "zero and do not tell the methods apart at this budget."
        )


def coverage_measure(task: str, positions: np.ndarray) -> tuple[float, str]:
    """The coverage of ``positions`` (T, 2) on ``task`` and its unit: the free cells visited
    in a maze, else the area of the AREA_CELL-side cells the position passed through."""
    maze = task_maze_map(task)
    if maze is not None:
        visited = maze.free_cells_visited(positions)
        return float(visited), f"free cells visited (of {maze.free_cells})"
    return float(visited_area(positions, AREA_CELL)), AREA_UNIT


def _spread(values: list[float]) -> str:
    v = np.asarray(values, dtype=np.float64)
    return f"{v.mean():.3g} [{v.min():.3g}, {v.max():.3g}]"


def _coverage_statements(measure: dict[str, list[float]], unit: str) -> list[str]:
    means = {k: float(np.mean(v)) for k, v in measure.items()}
    order = sorted(means, key=means.get, reverse=True)
    best, rest = order[0], order[1:]
    ranking = f"{order[0]} ({means[order[0]]:.3g})"
    for above, k in itertools.pairwise(order):
        # Equal means as printed are "=", not ">": the order of a tie says nothing.
        sign = "=" if f"{means[above]:.3g}" == f"{means[k]:.3g}" else ">"
        ranking += f" {sign} {k} ({means[k]:.3g})"
    notes = [f"By mean, {ranking} ({unit})."]
    if rest:
        lowest_best = min(measure[best])
        beaten = [k for k in rest if max(measure[k]) < lowest_best]
        tied = [k for k in rest if k not in beaten]
        if beaten:
            notes.append(
                f"Every seed of {best} covers more than every seed of {', '.join(beaten)}."
            )
        if tied:
            notes.append(
                f"The seeds of {best} and of {', '.join(tied)} overlap: these seeds do "
                "not separate them."
            )
    notes.append(
        "Coverage under pure exploration says where a strategy can take the agent, not "
        "what a learner makes of it; the returns follow."
    )
    return notes


def _summed_reward(run: RunRecord) -> int:
    """The reward a maze run earned over its ended training episodes (mean return times
    their number), each unit a goal reached (``MazeMap.reward_counts`` says which)."""
    if not run.training_episodes:
        return 0
    return round(run.training_return * run.training_episodes)


def _bars(title: str, values: dict[str, list[float]], ylabel: str) -> Figure:
    labels = list(values)
    styles = method_styles(labels)
    fig, ax = plt.subplots(figsize=(max(5.0, 1.3 * len(labels) + 2), 3.6), dpi=100)
    for i, label in enumerate(labels):
        v = np.asarray(values[label], dtype=np.float64)
        colour = styles[label]["color"]
        ax.bar(i, v.mean(), color=colour, alpha=0.45, edgecolor=colour)
        jitter = np.linspace(-0.15, 0.15, len(v)) if len(v) > 1 else np.zeros(1)
        ax.plot(i + jitter, v, linestyle="none", marker=styles[label]["marker"], color=colour)
    # Slanted and anchored at their right end: side by side, long names ran into each other.
    ax.set_xticks(range(len(labels)), labels, rotation=25, ha="right", rotation_mode="anchor")
    ax.set(xlabel="strategy (alone, no learning)", ylabel=ylabel, title=title)
    bar = matplotlib.patches.Patch(facecolor="grey", alpha=0.45, edgecolor="grey")
    seed = matplotlib.lines.Line2D([], [], color="grey", marker="o", linestyle="none")
    ax.legend([bar, seed], ["mean over seeds", "one seed"], fontsize=8)
    fig.tight_layout()
    return fig
