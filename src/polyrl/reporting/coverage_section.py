"""A report's opening on exploration: how much of the task each strategy reaches.

Two measures, each stated with what it is:

- state coverage under pure exploration (``polyrl.experiments.coverage_study``): each
  strategy alone, equal steps, several seeds; in the maze, the free cells visited, and
  everywhere the area of the small cells the 2-D position passed through;
- in the maze, the training episodes that reached the goal, read from each run's
  metrics.csv: an episode's return there is 1 if it reached the goal, else 0, so the sum
  of training-episode returns counts them.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from polyrl.explore.trace import ExplorationTrace, visited_area
from polyrl.reporting import figures
from polyrl.reporting.action_maps import broken_at_jumps
from polyrl.reporting.document import Document
from polyrl.reporting.exploration_section import task_maze
from polyrl.reporting.outputs import save, write_csv
from polyrl.reporting.run_records import RunRecord
from polyrl.reporting.style import method_styles

AREA_CELL = 0.05  # side of an area cell, position units (0.05 maze cells)


def state_coverage_section(
    doc: Document, out: Path, task: str, traces: dict[str, list[ExplorationTrace]], steps: int
) -> None:
    """The coverage heading, figures, table and CSV of ``traces`` (label -> per seed)."""
    slug = task.replace("/", "_")
    maze = task_maze(task)
    free = int((~maze.layout.walls).sum()) if maze is not None else None
    rows, measure = [], {}
    for label, per_seed in traces.items():
        values = []
        for seed, trace in enumerate(per_seed):
            area = visited_area(trace.positions, AREA_CELL)
            cells = _free_cells_visited(trace.positions) if maze is not None else None
            rows.append([label, seed, steps, cells, free, area])
            values.append(cells if maze is not None else area)
        measure[label] = values
    seeds = len(next(iter(traces.values())))
    doc.heading(f"{task}: state coverage of each strategy")
    unit = f"free cells visited (of {free})" if maze is not None else "area visited"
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
        images = {
            k: maze.render_trajectory(broken_at_jumps(xy), show_point=False)
            for k, xy in first.items()
        }
        save(figures.pictures(f"{task}: paths under pure exploration, seed 0", images), out / paths)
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
    """In the maze: training episodes that reached the goal, per method (label -> runs)."""
    if task_maze(task) is None:
        return
    slug = task.replace("/", "_")
    rows, table = [], []
    for label, runs in sorted(methods.items()):
        # The maze rewards 1 for the goal and nothing else: an episode's return is
        # whether it reached the goal, so their sum counts the goal episodes.
        counts = [(r.training_episodes, _goal_count(r)) for r in runs]
        for r, (episodes, reached) in zip(runs, counts, strict=True):
            rows.append([label, r.seed, episodes, reached])
        found = sum(1 for _, reached in counts if reached > 0)
        total = sum(reached for _, reached in counts)
        table.append([label, str(len(runs)), str(total), f"{found} of {len(runs)}"])
    write_csv(
        out / f"{slug}_goal_episodes.csv", ["method", "seed", "episodes", "goal_episodes"], rows
    )
    doc.paragraph(
        f"{task}, during training: episodes that reached the goal (the only reward), summed "
        "over seeds, and the runs in which any did. A learner can only learn the way to "
        "the goal from runs that found it."
    )
    doc.table(
        ["method", "seeds", "goal episodes", "runs that found the goal"],
        table,
        f"{slug}_goal_episodes.csv",
    )
    finals = [r.final_return for runs in methods.values() for r in runs]
    if all(row[2] == "0" for row in table):
        doc.paragraph(
            "No training episode of any method reached the goal at this budget: no "
            "learner had a reward to learn from, so the returns below compare nothing "
            "learned."
        )
    elif all(value == 0 for value in finals):
        found = ", ".join(f"{row[0]} ({row[2]})" for row in table if row[2] != "0")
        doc.paragraph(
            f"Training episodes found the goal only in {found}, and no learned policy "
            "reaches it at the last evaluation: every final return is 0, so the returns "
            "below tie at zero and do not tell the methods apart at this budget."
        )


def coverage_measure(task: str, positions: np.ndarray) -> tuple[float, str]:
    """The coverage of ``positions`` (T, 2) on ``task`` and its unit: the free cells visited
    in the maze, else the area of the AREA_CELL-side cells the position passed through."""
    maze = task_maze(task)
    if maze is not None:
        free = int((~maze.layout.walls).sum())
        return float(_free_cells_visited(positions)), f"free cells visited (of {free})"
    return float(visited_area(positions, AREA_CELL)), f"area visited ({AREA_CELL:g}-side cells)"


def _free_cells_visited(positions: np.ndarray) -> int:
    return int(np.unique(np.floor(positions).astype(np.int64), axis=0).shape[0])


def _spread(values: list[float]) -> str:
    v = np.asarray(values, dtype=np.float64)
    return f"{v.mean():.3g} [{v.min():.3g}, {v.max():.3g}]"


def _coverage_statements(measure: dict[str, list[float]], unit: str) -> list[str]:
    means = {k: float(np.mean(v)) for k, v in measure.items()}
    order = sorted(means, key=means.get, reverse=True)
    best, rest = order[0], order[1:]
    notes = ["By mean, " + " > ".join(f"{k} ({means[k]:.3g})" for k in order) + f" ({unit})."]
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


def _goal_count(run: RunRecord) -> int:
    """The training episodes of a maze run that reached the goal."""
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
    ax.set_xticks(range(len(labels)), labels, rotation=15)
    ax.set(ylabel=ylabel, title=title)
    fig.tight_layout()
    return fig
