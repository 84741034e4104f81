"""List the tasks polyrl knows: the gymnasium v5 MuJoCo tasks, their sparse variants, the
gather tasks and the 2-D maze.

For each task: its gymnasium id, observation and action dimensions, action bounds (read
from the action space), episode length, whether the reward is dense or sparse, and what
counts as an invalid state. An invalid state is one where gymnasium reports
``terminated``; PolyRL restarts its action chain there. With --details, also the sparse
reward rule and the position that state-coverage maps use.
"""

from __future__ import annotations

import argparse

from polyrl.envs import TaskInfo, known_env_ids, task_info

_COLUMNS = ("id", "obs", "act", "action bounds", "steps", "reward", "invalid state (terminated)")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "env_ids",
        nargs="*",
        metavar="ID",
        help="tasks to show (default: all); one of " + ", ".join(known_env_ids()),
    )
    p.add_argument(
        "--details",
        action="store_true",
        help="add the sparse reward rule and the position coverage maps use",
    )


def run(args: argparse.Namespace) -> int:
    ids = args.env_ids or known_env_ids()
    # task_info refuses unknown ids with the closest known ones, before anything is printed.
    infos = [task_info(env_id) for env_id in ids]
    columns = list(_COLUMNS)
    if args.details:
        columns += ["reward rule", "position_xy"]
    rows = [_row(info, args.details) for info in infos]
    widths = [max(len(c), *(len(r[k]) for r in rows)) for k, c in enumerate(columns)]
    print("  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True)).rstrip())
    for r in rows:
        print("  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)).rstrip())
    return 0


def _row(info: TaskInfo, details: bool) -> list[str]:
    row = [
        info.env_id,
        str(info.observation_dim),
        str(info.action_dim),
        _bounds(info),
        "-" if info.max_episode_steps is None else str(info.max_episode_steps),
        info.reward,
        info.invalid_state,
    ]
    if details:
        row += [info.reward_rule or "-", info.position]
    return row


def _bounds(info: TaskInfo) -> str:
    """The box as "[low, high]" when all dimensions share their bounds, else per dimension."""
    lows, highs = set(info.action_low), set(info.action_high)
    if len(lows) == 1 and len(highs) == 1:
        return f"[{info.action_low[0]:g}, {info.action_high[0]:g}]"
    return " ".join(
        f"[{lo:g}, {hi:g}]" for lo, hi in zip(info.action_low, info.action_high, strict=True)
    )
