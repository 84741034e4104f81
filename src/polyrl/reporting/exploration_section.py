"""A report's exploration figures: action heatmaps, state-coverage maps and the chain's
diagnostics, for runs that recorded their exploration (exploration.npz)."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from polyrl.chain.time_scale import chain_time_scale
from polyrl.diagnostics import persistence_length_from_correlation
from polyrl.envs import MazeMap, maze_map_of
from polyrl.reporting import figures
from polyrl.reporting.action_maps import broken_at_jumps
from polyrl.reporting.document import Document
from polyrl.reporting.method_names import display_name
from polyrl.reporting.outputs import save, slugify, write_csv
from polyrl.reporting.run_records import RunRecord
from polyrl.reporting.task_labels import task_env


def exploration_figures(doc: Document, task: str, slug: str, methods: dict, out: Path) -> None:
    positions = {}
    for label, rs in sorted(methods.items()):
        run = min(rs, key=lambda r: r.seed)
        data = run.exploration()
        if "action" not in data or len(data["action"]) < 2:
            continue
        actions, cycles = data["action"], data.get("cycle", np.zeros(len(data["action"])))
        low, high = _action_box(run, actions)
        first, last = int(cycles.min()), int(cycles.max())
        episodes = {f"episode {first + 1}": actions[cycles == first]}
        if last != first:
            episodes[f"episode {last + 1}"] = actions[cycles == last]
        name = f"{slug}_{slugify(label)}_actions.png"
        save(
            figures.action_maps(
                f"{task}, {display_name(label)} (seed {run.seed}): exploratory actions",
                episodes,
                low,
                high,
            ),
            out / name,
        )
        doc.figure(
            out / name,
            f"{task}: exploratory actions of {label}, seed {run.seed}, "
            "first and last exploration phase.",
        )
        if "position" in data:
            positions[f"{display_name(label)}, seed {run.seed}"] = data["position"]
        if run.explorer == "polyrl":
            chain_section(doc, task, slug, label, run, data, out)
    if positions:
        name = f"{slug}_state_coverage.png"
        maze = task_maze_map(task)
        if maze is not None:
            images = {k: maze.picture(broken_at_jumps(xy)) for k, xy in positions.items()}
            fig = figures.pictures(
                f"{task}: exploration paths in the maze", images, maze.picture_key()
            )
        else:
            axes = ("x (m)", "height z (m)") if _planar(task) else ("x (m)", "y (m)")
            fig = figures.state_coverage(
                f"{task}: visited torso positions during exploration", positions, axes
            )
        save(fig, out / name)
        doc.figure(out / name, f"{task}: where the exploration phases took the agent.")


def chain_section(doc, task, slug, label, run: RunRecord, data, out: Path) -> None:
    params = run.config.get("explorer", {})
    b0, lp = params.get("step_size"), params.get("persistence_length")
    every = run.config["loop"].get("record_exploration_every", 1)
    if not b0 or not lp or every != 1:
        doc.paragraph(
            f"{label}: chain diagnostics need every exploration step recorded "
            f"(record_exploration_every = 1, this run: {every})."
        )
        return
    actions, steps = data["action"], data["env_step"]
    # Unbroken stretches: consecutive env steps whose bond has the chain's length.
    bond = np.linalg.norm(np.diff(actions, axis=0), axis=1)
    breaks = (np.diff(steps) != 1) | ~np.isclose(bond, b0, rtol=1e-3)
    bounds = np.flatnonzero(breaks) + 1
    segments = [s for s in np.split(actions, bounds) if len(s) > 20]
    if not segments:
        return
    max_lag = int(min(3 * lp / b0, max(len(s) for s in segments) - 2))
    fig, lags, corr = figures.chain_correlation(
        f"{task}, {display_name(label)}: bond correlation of the action chain",
        segments,
        b0,
        lp,
        max_lag,
    )
    name = f"{slug}_{slugify(label)}_chain.png"
    save(fig, out / name)
    write_csv(
        out / f"{slug}_{slugify(label)}_chain.csv",
        ["lag", "correlation", "theory"],
        [[k, c, float(np.exp(-k * b0 / lp))] for k, c in zip(lags, corr, strict=True)],
    )
    measured = persistence_length_from_correlation(lags[:11], corr[:11], b0)
    doc.figure(
        out / name,
        f"{task}: measured bond correlation of {label}'s action chain against the theory curve.",
    )
    doc.paragraph(
        f"{label}: requested persistence length {lp:g}, measured {measured:.4g} "
        f"(from lags 1-10 over {len(segments)} unbroken stretches; walls and "
        "restarts shorten it)."
    )
    _time_scale_table(doc, slug, label, run, actions, b0, lp, out)


def _time_scale_table(doc, slug, label, run: RunRecord, actions, b0, lp, out: Path) -> None:
    """The chain's parameters in steps, episodes and box widths, beside the paper's units."""
    episode = _episode_steps(run.env)
    scale = chain_time_scale(lp, b0, episode, _box_width(run, actions))
    name = f"{slug}_{slugify(label)}_chain_time_scale.csv"
    write_csv(
        out / name,
        ["quantity", "value", "unit"],
        [
            ["persistence_length", lp, "action units"],
            ["step_size", b0, "action units"],
            ["persistence_steps", scale.persistence_steps, "env steps"],
            ["episode_steps", episode, "env steps"],
            ["episode_contour", scale.episode_contour, "action units"],
            ["episode_contour_fraction", scale.episode_contour_fraction, "box widths"],
            ["episode_end_to_end", scale.episode_end_to_end, "action units"],
            ["episode_end_to_end_fraction", scale.episode_end_to_end_fraction, "box widths"],
            ["relative_step", scale.relative_step, "box widths per step"],
        ],
    )
    doc.paragraph(
        f"{label}: the chain in steps and box widths (Lp = {lp:g}, b0 = {b0:g} action "
        f"units; episodes of {episode} steps; the narrowest side of the action box):"
    )
    doc.table(["quantity", "value"], [list(row) for row in scale.lines()], name)


# --- the paper's table ---------------------------------------------------------------------------


def _action_box(run: RunRecord, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The action box of the run's task (from gymnasium), or the actions' own range."""
    try:
        from polyrl.envs import task_info

        info = task_info(run.env)
        return np.asarray(info.action_low), np.asarray(info.action_high)
    except ValueError:
        return actions.min(axis=0), actions.max(axis=0)


def _box_width(run: RunRecord, actions: np.ndarray) -> float:
    """The narrowest side of the task's action box (gymnasium's), else of the actions."""
    import gymnasium

    try:
        env = gymnasium.make(run.env)
    except gymnasium.error.Error:
        low, high = _action_box(run, actions)
        return float(np.min(np.asarray(high) - low))
    space = env.action_space
    env.close()
    return float(np.min(space.high - space.low))


def _episode_steps(task: str) -> int:
    """The task's episode length from its registration (1000 where it sets none)."""
    import gymnasium

    try:
        return int(gymnasium.spec(task).max_episode_steps or 1000)
    except gymnasium.error.Error:
        return 1000


@functools.cache
def task_maze_map(task: str) -> MazeMap | None:
    """The task's maze grid (``envs.maze_map_of``), or None for a task that is no maze.

    Cached: a report asks once per section and per coverage run, and each answer would
    otherwise make (and for the robotics mazes compile) the env again; the grid is
    read-only. A task given env kwargs or wrappers (``reporting.task_labels``) is made
    with them: a maze's kwargs may change its layout.
    """
    env_id, env_kwargs, wrappers = task_env(task)
    if not (env_kwargs or wrappers):
        return maze_map_of(env_id)
    from polyrl.envs.making import make_env

    try:
        env = make_env(env_id, env_kwargs, wrappers)
    except (ValueError, ModuleNotFoundError):
        return None
    try:
        return maze_map_of(env)
    finally:
        env.close()


def _planar(task: str) -> bool:
    """Whether the task moves in the x–z plane (position_xy gives x and height)."""
    return any(name in task for name in ("Hopper", "Walker2d", "HalfCheetah"))
