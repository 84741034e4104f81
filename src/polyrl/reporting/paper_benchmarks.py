"""The PolyRL paper's benchmark table: max returns of TRPO and DDPG (rllab).

From the paper's "Few Benchmark Results (Max Return)", which takes them from Duan et al.
(2016) and Gu et al. (2016). Those ran rllab's versions of the tasks for far larger
budgets than a laptop run; they frame our numbers, they are not a like-for-like baseline.
"""

from __future__ import annotations

# task name -> (action dim, TRPO max return, DDPG max return)
PAPER_MAX_RETURNS: dict[str, tuple[int, float, float]] = {
    "Swimmer": (2, 110.0, 150.0),
    "Reacher": (2, -6.7, -6.6),
    "Hopper": (3, 2486.0, 2604.0),
    "HalfCheetah": (6, 4734.0, 7490.0),
    "Walker2d": (6, 3567.0, 3626.0),
    "Humanoid": (17, 918.0, 552.0),
}


def paper_task(env_id: str) -> str | None:
    """The paper's task for a gymnasium id, e.g. 'Hopper-v5' -> 'Hopper'; None if absent,
    and for a task given env kwargs or wrappers (a report's label with a space,
    ``reporting.task_labels``), which is not the paper's task."""
    if " " in env_id:
        return None
    name = env_id.rpartition("/")[2].split("-")[0]
    return name if name in PAPER_MAX_RETURNS else None
