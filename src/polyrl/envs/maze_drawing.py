"""Drawing a maze, a point and a path as an RGB image, in plain numpy.

Maze coordinates (x to the right, y upwards, one unit a cell) map to pixels with
``cell_pixels`` pixels a cell; image row 0 is the top of the maze.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from polyrl.envs.maze_layout import MazeLayout

WALL_COLOR = (60, 60, 70)
FREE_COLOR = (245, 245, 240)
START_COLOR = (190, 230, 190)
GOAL_COLOR = (250, 210, 120)
POINT_COLOR = (30, 90, 200)
PATH_COLOR = (220, 60, 50)


def maze_image(layout: MazeLayout, cell_pixels: int) -> np.ndarray:
    """The maze alone, its start and goal cells coloured: uint8 array
    (height·cell_pixels, width·cell_pixels, 3)."""
    marks = ((layout.start, START_COLOR), (layout.goal, GOAL_COLOR))
    return walls_image(layout.walls, cell_pixels, marks)


def walls_image(
    walls: np.ndarray,
    cell_pixels: int,
    marks: Iterable[tuple[tuple[int, int], tuple[int, int, int]]] = (),
) -> np.ndarray:
    """A grid of walls alone: uint8 array (height·cell_pixels, width·cell_pixels, 3).

    Args:
        walls: bool array (width, height), ``walls[i, j]`` for the cell in column ``i``
            from the left and row ``j`` from the bottom (``maze_layout``'s convention).
        cell_pixels: pixels per cell side.
        marks: (cell (i, j), colour) pairs, each cell painted in its colour.
    """
    height = walls.shape[1]
    cells = np.empty((height, walls.shape[0], 3), dtype=np.uint8)
    cells[:] = FREE_COLOR
    cells[walls.T[::-1]] = WALL_COLOR  # (x, y) grid -> (row from top, column)
    for (i, j), color in marks:
        cells[height - 1 - j, i] = color
    return np.repeat(np.repeat(cells, cell_pixels, axis=0), cell_pixels, axis=1)


def to_pixels(points: np.ndarray, height: int, cell_pixels: int) -> np.ndarray:
    """Maze coordinates (N, 2) -> float pixel coordinates (N, 2) as (column, row)."""
    points = np.asarray(points, dtype=np.float64)
    return np.stack([points[:, 0] * cell_pixels, (height - points[:, 1]) * cell_pixels], axis=1)


def draw_path(
    image: np.ndarray,
    points: np.ndarray,
    height: int,
    cell_pixels: int,
    color: tuple[int, int, int],
) -> None:
    """Draw the polyline through ``points`` (N, 2; maze coordinates) onto ``image`` in place.

    Each segment is sampled at least once a pixel, so the line has no gaps. A row of NaN
    breaks the line: no segment is drawn to or from it.
    """
    points = np.asarray(points, dtype=np.float64)
    if len(points) == 0:
        return
    if len(points) == 1:
        samples = points[np.isfinite(points).all(axis=1)]
    else:
        starts, ends = points[:-1], points[1:]
        drawn = np.isfinite(starts).all(axis=1) & np.isfinite(ends).all(axis=1)
        starts, ends = starts[drawn], ends[drawn]
        lengths = np.abs(ends - starts).max(axis=1) * cell_pixels  # in pixels
        counts = np.ceil(lengths).astype(np.int64) + 1
        segment = np.repeat(np.arange(len(starts)), counts)
        # Position of each sample within its segment, from 0 to 1.
        offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        frac = (offsets / np.maximum(np.repeat(counts, counts) - 1, 1))[:, None]
        samples = starts[segment] + frac * (ends[segment] - starts[segment])
    rows, cols = _pixel_of(samples, height, cell_pixels)
    image[np.clip(rows, 0, image.shape[0] - 1), np.clip(cols, 0, image.shape[1] - 1)] = color


def draw_disc(
    image: np.ndarray, center: np.ndarray, radius: float, color: tuple[int, int, int]
) -> None:
    """Draw a filled disc at pixel ``center`` (column, row) onto ``image`` in place."""
    rows, cols = image.shape[:2]
    c0, r0 = float(center[0]), float(center[1])
    r_lo, r_hi = max(int(r0 - radius), 0), min(int(r0 + radius) + 1, rows)
    c_lo, c_hi = max(int(c0 - radius), 0), min(int(c0 + radius) + 1, cols)
    rr, cc = np.mgrid[r_lo:r_hi, c_lo:c_hi]
    inside = (rr + 0.5 - r0) ** 2 + (cc + 0.5 - c0) ** 2 <= radius**2
    image[rr[inside], cc[inside]] = color


def _pixel_of(points: np.ndarray, height: int, cell_pixels: int) -> tuple[np.ndarray, np.ndarray]:
    """The (row, column) of the pixel under each point, always a pixel of the point's cell.

    Computed from the cell index and the offset within the cell rather than from the scaled
    coordinate, which rounding can push across a cell line: a point that stops just below
    a wall's face stays in a pixel of its own, free, cell.
    """
    cell = np.floor(points).astype(np.int64)
    inner = np.minimum(np.floor((points - cell) * cell_pixels).astype(np.int64), cell_pixels - 1)
    cols = cell[:, 0] * cell_pixels + inner[:, 0]
    rows = (height - 1 - cell[:, 1]) * cell_pixels + (cell_pixels - 1 - inner[:, 1])
    return rows, cols
