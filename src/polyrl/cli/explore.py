"""Drive an environment with an exploration strategy alone (no learning) and measure it.

There is no policy: noise strategies act around a zero policy action, chain strategies
follow their chain. Writes into --out: config.json (the resolved settings), exploration.npz
(actions, states, positions, episode starts), actions.png (heatmap of the visited actions:
the action plane, or the first two principal components when d > 2) and status.json.
Prints the action-space coverage, the state-space coverage over the task's 2-D position
(``polyrl.envs.position_xy``: the torso's x–y, or x–z for the planar Hopper, Walker2d and
HalfCheetah; the point's x–y in the maze), and the measured persistence length of the
actions.

Strategy parameters are passed as --param NAME=VALUE, for example
--explorer gaussian --param sigma=0.2, or --explorer pink --param beta=2; the task's own
keyword arguments as --env-kwargs KEY=VALUE ..., for example --env-kwargs threshold=0.5.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from polyrl import atomic, envs
from polyrl.checks import require_int_at_least, require_output_dir, require_positive
from polyrl.cli.env_kwargs import add_env_kwargs
from polyrl.envs import position_xy
from polyrl.explore import Explorer, explorer_names, make_explorer
from polyrl.explore.trace import ExplorationTrace, summarise
from polyrl.training.environment import check_env
from polyrl.training.run_dir import RunDirectory


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--env", default="Swimmer-v5", help="gymnasium id of the task, or module:id")
    add_env_kwargs(p, "env_kwargs", {})
    p.add_argument(
        "--explorer", default="polyrl", help=f"strategy, one of {', '.join(explorer_names())}"
    )
    p.add_argument("--steps", type=int, default=20000, help="env steps to take")
    p.add_argument("--seed", type=int, default=0, help="seed of the run (env and strategy)")
    # A string, not a Path: Path("") would turn an empty --out into the current folder.
    p.add_argument("--out", default="runs/explore", help="run directory")
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of the strategy; repeat for several",
    )
    p.add_argument(
        "--cell",
        type=float,
        default=0.05,
        help="cell side for state-space coverage, position units",
    )
    p.add_argument(
        "--force", action="store_true", help="overwrite the run already in --out, if any"
    )
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")


def _length(value: float | None, unit: str) -> str:
    return "n/a (the actions do not move)" if value is None else f"{value:.4g} {unit}"


def parse_params(items: list[str]) -> dict[str, Any]:
    """NAME=VALUE strings to a dict; values become int, float or bool where they read so."""
    params: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise ValueError(f"--param must be NAME=VALUE, got {item!r}")
        params[name.strip().replace("-", "_")] = _value(text.strip())
    return params


def _value(text: str) -> Any:
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def heatmap_points(actions: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
    """The actions to draw: in the 2-D action plane a row of NaN between episodes, so the
    walk's line breaks where a new episode (and chain) begins instead of drawing a jump.
    The principal-component view of d > 2 needs finite points, so it gets them as they are.
    """
    if actions.shape[1] != 2:
        return actions
    starts = np.flatnonzero(episode_start)[1:]
    return np.insert(actions, starts, np.nan, axis=0)


def make_env(env_id: str, env_kwargs: dict[str, Any]):
    check_env(env_id, env_kwargs)
    try:
        env = envs.make(env_id, **env_kwargs)
    except (gymnasium.error.Error, TypeError) as err:
        raise ValueError(f"cannot make env {env_id!r} with {env_kwargs}: {err}") from None
    if not isinstance(env.action_space, gymnasium.spaces.Box):
        raise ValueError(f"env {env_id!r} must have a Box action space, got {env.action_space}")
    return env


def run(args: argparse.Namespace) -> int:
    # Imported here, not at the top: `polyrl --help` builds every command's options and
    # must not wait for JAX (the seeded streams).
    from polyrl.training.pure_exploration import explore_env
    from polyrl.training.seeding import Streams

    steps = require_int_at_least("--steps", args.steps, 2)
    out = require_output_dir("--out", args.out)
    cell = require_positive("--cell", args.cell)
    params = parse_params(args.param)
    streams = Streams(args.seed)
    env, explorer, low, high = _env_and_strategy(args, params, streams.generator("explorer"))
    run_dir = _run_directory(out, args.force)
    run_dir.write_config(
        {
            "command": "explore",
            "env": args.env,
            "env_kwargs": args.env_kwargs,
            "explorer": args.explorer,
            "explorer_params": params,
            "steps": steps,
            "seed": args.seed,
            "state_cell": cell,
            "action_low": low,
            "action_high": high,
        }
    )
    run_dir.write_status("running", env_step=0)
    started = time.perf_counter()
    trace = explore_env(env, explorer, steps, rng=streams.generator("env"), progress=args.progress)
    wall = time.perf_counter() - started
    summary = summarise(trace, low, high, cell=cell)
    _write_trace(
        run_dir, trace, low, high, f"{args.explorer} on {args.env}\n{steps} steps, seed {args.seed}"
    )
    episodes = int(trace.episode_start.sum())
    run_dir.write_status(
        "completed",
        env_step=steps,
        episodes=episodes,
        wall_time=wall,
        sps=steps / max(wall, 1e-9),
        summary=summary,
    )
    _print_summary(args, steps, episodes, cell, summary)
    print(f"wrote {run_dir.path}/config.json, exploration.npz, actions.png and status.json")
    return 0


def _env_and_strategy(
    args: argparse.Namespace, params: dict[str, Any], rng: np.random.Generator
) -> tuple[gymnasium.Env, Explorer, np.ndarray, np.ndarray]:
    """The task and the strategy (drawing from ``rng``), reset, with the action box's low
    and high, shape (d,).

    Both are built, and so checked, before anything is written: the strategy's name and
    parameters, and that the task has a known 2-D position.
    """
    env = make_env(args.env, args.env_kwargs)
    low = np.asarray(env.action_space.low, dtype=np.float64)
    high = np.asarray(env.action_space.high, dtype=np.float64)
    explorer = make_explorer(
        args.explorer, low=low, high=high, dim=low.shape[0], seed=rng, **params
    )
    explorer.reset()
    env.reset(seed=0)
    position_xy(env)  # refuses a task with no known position
    return env, explorer, low, high


def _run_directory(out: Path, force: bool) -> RunDirectory:
    """The run directory at ``out``, emptied with ``force``; one that holds a run already
    is refused without it, so that a second explore never mixes its files with the first's."""
    run_dir = RunDirectory(out)
    if run_dir.holds_run_files() and not force:
        raise ValueError(
            f"--out {str(run_dir.path)!r} holds a run already; choose another directory or "
            "pass --force to overwrite it"
        )
    if force:
        run_dir.clear()
    return run_dir


def _write_trace(
    run_dir: RunDirectory, trace: ExplorationTrace, low: np.ndarray, high: np.ndarray, title: str
) -> None:
    """exploration.npz (the trace's arrays) and actions.png (the heatmap of its actions)."""
    # Imported here, not at the top: `polyrl --help` must not wait for matplotlib.
    from polyrl.reporting.action_maps import action_heatmap

    run_dir.write_exploration(
        actions=trace.actions,
        states=trace.states,
        positions=trace.positions,
        episode_start=trace.episode_start,
    )
    fig = action_heatmap(heatmap_points(trace.actions, trace.episode_start), low, high, title=title)
    atomic.save_figure(run_dir.file("actions.png"), fig)


def _print_summary(
    args: argparse.Namespace, steps: int, episodes: int, cell: float, summary: dict
) -> None:
    """The run's measures from ``summarise``, one per line, names aligned."""
    lp = summary["action_persistence_length"]
    lp_dir = summary["action_direction_persistence"]
    rows = [
        ("env / explorer", f"{args.env} / {args.explorer}"),
        ("steps (episodes)", f"{steps} ({episodes})"),
        ("action-space coverage (20 cells/dim)", f"{summary['action_coverage']:.3f}"),
        (f"state-space coverage (area of {cell:g}-cells visited)", f"{summary['state_area']:.4g}"),
        ("radius of gyration of the position", f"{summary['position_rg']:.4g}"),
        ("persistence length of the action walk", _length(lp, "action units")),
        ("persistence of action directions", _length(lp_dir, "steps")),
    ]
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}")
