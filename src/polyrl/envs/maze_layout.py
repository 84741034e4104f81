"""Maze layouts: a small text grid of walls, parsed and checked.

A layout is written row by row, the top (north) row first, one character a cell:

- ``#`` a wall,
- ``.`` a free cell,
- ``S`` the start (a free cell, exactly one),
- ``G`` the goal (a free cell, exactly one).

Cells are unit squares. Cell ``(i, j)`` covers ``[i, i + 1) × [j, j + 1)`` with ``i`` the
column counted from the left and ``j`` the row counted from the bottom, so ``y`` grows
upwards as on a map. Everything outside the grid counts as wall.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

WALL, FREE, START, GOAL = "#", ".", "S", "G"
LAYOUT_CHARACTERS = (WALL, FREE, START, GOAL)

# Start in the bottom-left corner, goal in the top-right one. The shortest path climbs the
# left column and winds right along the top; the open region at the bottom right, the
# pocket beside the start and the stub at the right edge are dead ends.
DEFAULT_LAYOUT = """\
#########
#...#..G#
#.#.#.###
#.#...#.#
#.#####.#
#.....#.#
#.###...#
#S#.....#
#########
"""

# An open room, 5 x 4 free cells: start and goal in opposite corners, 4 cells right and 3
# up, about 60 steps at full speed, which a persistent walk covers and a walk that turns
# every step does not (polyrl/Room2D-v0).
ROOM_LAYOUT = """\
#######
#....G#
#.....#
#.....#
#S....#
#######
"""


@dataclass(frozen=True)
class MazeLayout:
    """A parsed layout.

    Attributes:
        walls: bool array (width, height); ``walls[i, j]`` is True where cell (i, j) is wall.
        start: (column, row-from-bottom) of the start cell.
        goal: (column, row-from-bottom) of the goal cell.
    """

    walls: np.ndarray
    start: tuple[int, int]
    goal: tuple[int, int]

    @property
    def width(self) -> int:
        """Number of columns (the maze spans x in [0, width))."""
        return int(self.walls.shape[0])

    @property
    def height(self) -> int:
        """Number of rows (the maze spans y in [0, height))."""
        return int(self.walls.shape[1])


def parse_layout(layout: str | Sequence[str]) -> MazeLayout:
    """Parse a layout given as one string (rows on separate lines) or as a list of rows.

    Blank lines around the grid and indentation common to all rows are ignored, so a
    layout can be written as an indented triple-quoted string.

    Raises:
        ValueError: on an unknown character, rows of different lengths, an empty layout,
            a layout without exactly one start and one goal, or one whose goal cannot be
            reached from the start.
    """
    if isinstance(layout, str):
        rows = textwrap.dedent(layout).strip("\n").split("\n")
    elif isinstance(layout, Sequence) and all(isinstance(r, str) for r in layout):
        rows = list(layout)
    else:
        raise ValueError(
            f"layout must be a string or a list of strings, got {type(layout).__name__}"
        )
    rows = [r.rstrip() for r in rows]
    allowed = _allowed_characters()
    if not rows or not any(rows):
        raise ValueError(f"layout is empty; write a grid of the characters {allowed}")
    lengths = {len(r) for r in rows}
    if len(lengths) > 1:
        counts = ", ".join(str(len(r)) for r in rows)
        raise ValueError(
            f"layout rows must all have the same length, got lengths {counts} (rows {rows!r})"
        )
    for r, row in enumerate(rows):
        for c, ch in enumerate(row):
            if ch not in LAYOUT_CHARACTERS:
                raise ValueError(
                    f"unknown layout character {ch!r} at row {r}, column {c}; "
                    f"allowed characters: {allowed}"
                )
    height, width = len(rows), len(rows[0])
    walls = np.zeros((width, height), dtype=bool)
    marks: dict[str, list[tuple[int, int]]] = {START: [], GOAL: []}
    for r, row in enumerate(rows):
        j = height - 1 - r  # text rows run top to bottom, y runs bottom to top
        for i, ch in enumerate(row):
            walls[i, j] = ch == WALL
            if ch in marks:
                marks[ch].append((i, j))
    for ch, name in ((START, "start"), (GOAL, "goal")):
        if len(marks[ch]) != 1:
            raise ValueError(
                f"layout must have exactly one {name} {ch!r}, got {len(marks[ch])} in "
                f"{rows!r}; allowed characters: {allowed}"
            )
    start, goal = marks[START][0], marks[GOAL][0]
    if goal not in _reachable_cells(walls, start):
        raise ValueError(
            f"layout has no free path from the start {START!r} to the goal {GOAL!r} in {rows!r}"
        )
    return MazeLayout(walls=walls, start=start, goal=goal)


def _reachable_cells(walls: np.ndarray, start: tuple[int, int]) -> set[tuple[int, int]]:
    """Free cells reachable from ``start`` through shared edges (the point cannot squeeze
    between two walls that touch at a corner)."""
    width, height = walls.shape
    seen, frontier = {start}, [start]
    while frontier:
        i, j = frontier.pop()
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= a < width and 0 <= b < height and not walls[a, b] and (a, b) not in seen:
                seen.add((a, b))
                frontier.append((a, b))
    return seen


def _allowed_characters() -> str:
    names = {WALL: "wall", FREE: "free", START: "start", GOAL: "goal"}
    return ", ".join(f"{ch!r} ({names[ch]})" for ch in LAYOUT_CHARACTERS)
