"""A task's maze as a grid of cells, read from the env itself: its walls, where positions
fall in it, and what its reward counts (``MazeMap``, built by ``maze_map_of``).

Two kinds of env have one:

- polyrl's ``Maze2DEnv`` (``polyrl/Maze2D-v0``, ``polyrl/Room2D-v0``): its layout, whose
  positions are in cell units already; a fixed start and goal cell.
- gymnasium-robotics' PointMaze and AntMaze: ``env.unwrapped.maze.maze_map``, rows top
  first, 1 a wall and anything else (0, or "g", "r", "c" for goal, reset and combined
  cells) free. Their positions (``position_xy``) are world (x, y) in metres, x to the
  right and y up, the map's centre at the origin, ``maze_size_scaling`` metres a cell.
  Start and goal are drawn among the free cells each episode, so there is none to mark.

The grid follows ``maze_layout``'s convention: ``walls[i, j]`` is the cell in column ``i``
from the left and row ``j`` from the bottom, covering [i, i + 1) × [j, j + 1) in cell units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from polyrl.envs.maze_drawing import (
    FREE_COLOR,
    GOAL_COLOR,
    PATH_COLOR,
    START_COLOR,
    WALL_COLOR,
    draw_path,
    walls_image,
)
from polyrl.envs.maze_layout import MazeLayout
from polyrl.envs.quiet import make

# What a task's reward, summed over training, counts (``MazeMap.reward_counts``).
# Maze2D, and a gymnasium-robotics maze made with continuing_task=False: 1 on the step
# that reaches the goal, which ends the episode, so the sum counts the goal episodes.
GOAL_EPISODES = "goal episodes"
# A gymnasium-robotics maze as registered (continuing_task=True): 1 on every step within
# 0.45 m of the goal, and the episode goes on, so the sum counts steps at the goal.
GOAL_STEPS = "steps at the goal"


# eq=False: equality and hashing by identity, as a field-wise == on a numpy grid has no
# single truth value.
@dataclass(frozen=True, eq=False)
class MazeMap:
    """One task's maze grid.

    Attributes:
        walls: bool array (width, height), True for a wall cell (module docstring); read-only.
        origin: the position, in the task's position units, of the grid's bottom-left corner.
        cell_size: position units per cell side (1 for Maze2D, metres for the robotics mazes).
        start: (column, row from bottom) of a fixed start cell, or None where there is none.
        goal: (column, row from bottom) of a fixed goal cell, or None where there is none.
        reward_counts: what the task's summed sparse reward counts, GOAL_EPISODES or
            GOAL_STEPS, or None where it counts neither (a dense reward).
    """

    walls: np.ndarray
    origin: tuple[float, float] = (0.0, 0.0)
    cell_size: float = 1.0
    start: tuple[int, int] | None = None
    goal: tuple[int, int] | None = None
    reward_counts: str | None = None

    def __post_init__(self) -> None:
        walls = np.array(self.walls, dtype=bool)  # a copy, so that freezing it is ours to do
        if walls.ndim != 2 or 0 in walls.shape:
            raise ValueError(f"walls must be a non-empty 2-D grid, got shape {walls.shape}")
        if not (self.cell_size > 0):
            raise ValueError(f"cell_size must be > 0, got {self.cell_size!r}")
        walls.setflags(write=False)
        object.__setattr__(self, "walls", walls)

    @property
    def width(self) -> int:
        """Number of columns."""
        return int(self.walls.shape[0])

    @property
    def height(self) -> int:
        """Number of rows."""
        return int(self.walls.shape[1])

    @property
    def free_cells(self) -> int:
        """Number of free cells in the grid."""
        return int((~self.walls).sum())

    def to_cells(self, positions: np.ndarray) -> np.ndarray:
        """Positions (T, 2) as ``position_xy`` gives them -> float64 (T, 2) in cell units.

        A row of NaN stays NaN (a break in a path).
        """
        points = np.asarray(positions, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2:
            raise ValueError(f"positions must have shape (T, 2), got {points.shape}")
        return (points - np.asarray(self.origin)) / self.cell_size

    def free_cells_visited(self, positions: np.ndarray) -> int:
        """The distinct free cells that positions (T, 2) fall in.

        Only free cells count: a PointMaze ball's centre can press a hair into a wall cell
        (the contact is soft), and a position outside the grid is in no cell. NaN rows
        are skipped.
        """
        cells = np.floor(self.to_cells(positions))
        cells = cells[np.isfinite(cells).all(axis=1)].astype(np.int64)
        inside = (cells >= 0).all(axis=1) & (cells < np.array(self.walls.shape)).all(axis=1)
        cells = cells[inside]
        free = cells[~self.walls[cells[:, 0], cells[:, 1]]]
        return int(np.unique(free, axis=0).shape[0])

    def picture(self, positions: np.ndarray, cell_pixels: int = 24) -> np.ndarray:
        """The walls with the polyline through positions (T, 2) drawn on it; a row of NaN
        breaks the line. The start and goal cells are coloured where the maze has them.

        Returns:
            uint8 array (height·cell_pixels, width·cell_pixels, 3).
        """
        fixed = ((self.start, START_COLOR), (self.goal, GOAL_COLOR))
        marks = [(cell, color) for cell, color in fixed if cell is not None]
        image = walls_image(self.walls, cell_pixels, marks)
        draw_path(image, self.to_cells(positions), self.height, cell_pixels, PATH_COLOR)
        return image

    def picture_key(self) -> list[tuple[str, tuple[int, int, int]]]:
        """What each colour of ``picture`` marks, (meaning, RGB): a picture's legend. The
        start and goal cells are named where the maze has them fixed; where it draws them
        anew each episode, the key says so."""
        key = [("wall", WALL_COLOR), ("free cell", FREE_COLOR)]
        if self.start is not None:
            key.append(("start cell", START_COLOR))
        if self.goal is not None:
            key.append(("goal cell", GOAL_COLOR))
        if self.start is None and self.goal is None:
            key[-1] = ("free cell (start and goal drawn each episode)", FREE_COLOR)
        key.append(("path", PATH_COLOR))
        return key


def maze_map_of(env_or_task: gymnasium.Env | str) -> MazeMap | None:
    """The maze grid of an env (wrapped or not) or of a task id, or None for an env that
    is no maze (module docstring) or an id that cannot be made here (unknown, or its
    package not installed). A task's env is made, read and closed."""
    if isinstance(env_or_task, str):
        try:
            env = make(env_or_task)
        except (gymnasium.error.Error, ModuleNotFoundError):
            return None
        try:
            return maze_map_of(env)
        finally:
            env.close()
    base = env_or_task.unwrapped
    # Imported here, not at the top, so that importing polyrl.envs imports no env module.
    from polyrl.envs.maze import Maze2DEnv

    if isinstance(base, Maze2DEnv):
        return _from_layout(base.layout)
    # gymnasium-robotics' mazes, recognised by their Maze object rather than by class, so
    # that nothing here imports gymnasium_robotics.
    if hasattr(getattr(base, "maze", None), "maze_map"):
        return _from_robotics(base)
    return None


def _from_layout(layout: MazeLayout) -> MazeMap:
    return MazeMap(
        walls=layout.walls, start=layout.start, goal=layout.goal, reward_counts=GOAL_EPISODES
    )


def _from_robotics(base: Any) -> MazeMap:
    """A gymnasium-robotics MazeEnv's grid: its map flipped to rows from the bottom."""
    maze = base.maze
    rows_from_top = np.array([[cell == 1 for cell in row] for row in maze.maze_map], dtype=bool)
    if base.reward_type != "sparse":
        counts = None  # the dense reward, exp(-distance), counts nothing
    else:
        counts = GOAL_STEPS if base.continuing_task else GOAL_EPISODES
    return MazeMap(
        walls=rows_from_top[::-1].T,
        origin=(-float(maze.x_map_center), -float(maze.y_map_center)),
        cell_size=float(maze.maze_size_scaling),
        reward_counts=counts,
    )
