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
from typing import Any

import numpy as np

from polyrl import atomic
from polyrl.checks import require_int_at_least, require_output_dir, require_positive
from polyrl.cli.env_kwargs import add_env_kwargs
from polyrl.cli.wrappers import add_wrappers
from polyrl.envs.making import check_env_steps
from polyrl.explore import explorer_names
from polyrl.explore.trace import ExplorationTrace
from polyrl.settings.explore_config import ExploreConfig
from polyrl.training.run_dir import RunDirectory


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--env", default="Swimmer-v5", help="gymnasium id of the task, or module:id")
    add_env_kwargs(p, "env_kwargs", {})
    add_wrappers(p, "wrappers", [])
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


def run(args: argparse.Namespace) -> int:
    # Imported here, not at the top: `polyrl --help` builds every command's options and
    # must not wait for JAX (the seeded streams).
    from polyrl.training.exploration_run import run_exploration

    steps = require_int_at_least("--steps", args.steps, 2)
    out = require_output_dir("--out", args.out)
    cell = require_positive("--cell", args.cell)
    config = ExploreConfig.make(
        args.explorer, parse_params(args.param), env=args.env, env_kwargs=args.env_kwargs,
        wrappers=args.wrappers, steps=steps, seed=args.seed, state_cell=cell,
    )  # fmt: skip
    check_env_steps(config.env, config.env_kwargs, config.wrappers)  # before anything is written
    run_dir = RunDirectory(out)
    result = run_exploration(config, run_dir, force=args.force, progress=args.progress)
    title = f"{args.explorer} on {args.env}\n{steps} steps, seed {args.seed}"
    _write_heatmap(run_dir, result.trace, result.low, result.high, title)
    _print_summary(args, steps, int(result.trace.episode_start.sum()), cell, result.summary)
    print(f"wrote {run_dir.path}/config.json, exploration.npz, actions.png and status.json")
    return 0


def _write_heatmap(
    run_dir: RunDirectory, trace: ExplorationTrace, low: np.ndarray, high: np.ndarray, title: str
) -> None:
    """actions.png: the heatmap of the trace's actions."""
    # Imported here, not at the top: `polyrl --help` must not wait for matplotlib.
    from polyrl.reporting.action_maps import action_heatmap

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
