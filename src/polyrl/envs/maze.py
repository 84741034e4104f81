"""``polyrl/Maze2D-v0``: a point that moves through a walled 2-D maze, in plain numpy
(``polyrl/Room2D-v0``: the same in an open room, ``maze_layout.ROOM_LAYOUT``, with
200-step episodes).

The state is the point's position (x, y) in cell units; the action is its velocity, a
vector in the box [-1, 1]², in cells per unit time, held for ``dt`` time units a step.
The reward is sparse: 1 on the step that enters the goal cell, which ends the episode,
else 0. The episode length limit comes from the registration (``max_episode_steps``).

Walls are solid and frictionless. Within one step the point moves along its velocity;
when it meets a wall face, its motion across that face stops at the face and its motion
along the face goes on (it slides). The point therefore never enters a wall cell, never
passes through one and never leaves the maze. As a step moves the point less than one
cell on each axis, it crosses at most one column line and one row line, in time order.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium
import numpy as np

from polyrl.checks import require_in_range
from polyrl.envs.maze_drawing import (
    PATH_COLOR,
    POINT_COLOR,
    draw_disc,
    draw_path,
    maze_image,
    to_pixels,
)
from polyrl.envs.maze_layout import DEFAULT_LAYOUT, MazeLayout, parse_layout

RENDER_MODES = ("rgb_array",)


class Maze2DEnv(gymnasium.Env):
    """A point in a walled maze; in the default layout the start is in one corner and the
    goal in the far one.

    Observation: float64 array (2,), the position (x, y) in cell units, in
    [0, width) × [0, height). Action: float array (2,), the velocity in [-1, 1]² (values
    outside are clipped; NaN or infinite values are refused). Reward: 1.0 on entering the
    goal cell (terminated), else 0.0. ``terminated`` means only "goal reached": the maze has
    no invalid states.

    Args:
        layout: the text grid of walls (see ``polyrl.envs.maze_layout``); the default has
            several dead ends.
        dt: time a step lasts; a step moves the point by ``action · dt`` cells at most,
            in (0, 1).
        start_spread: the reset position is the centre of the start cell plus a uniform
            offset in [-start_spread, start_spread] on each axis, in cells, in [0, 0.5).
        render_mode: None or "rgb_array".
        cell_pixels: pixels per cell side in rendered images, an integer in [2, 256].
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": list(RENDER_MODES), "render_fps": 30}

    def __init__(
        self,
        layout: str | Sequence[str] = DEFAULT_LAYOUT,
        dt: float = 0.1,
        start_spread: float = 0.1,
        render_mode: str | None = None,
        cell_pixels: int = 24,
    ) -> None:
        self.layout: MazeLayout = parse_layout(layout)
        self.dt = require_in_range("dt", dt, 0.0, 1.0, low_open=True, high_open=True)
        self.start_spread = require_in_range("start_spread", start_spread, 0.0, 0.5, high_open=True)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be None or one of {', '.join(RENDER_MODES)}, got {render_mode!r}"
            )
        if (
            isinstance(cell_pixels, bool)
            or not isinstance(cell_pixels, int)
            or not (2 <= cell_pixels <= 256)
        ):
            raise ValueError(f"cell_pixels must be an integer in [2, 256], got {cell_pixels!r}")
        self.render_mode = render_mode
        self.cell_pixels = cell_pixels
        width, height = self.layout.width, self.layout.height
        self.observation_space = gymnasium.spaces.Box(
            low=np.zeros(2), high=np.array([width, height], dtype=np.float64), dtype=np.float64
        )
        self.action_space = gymnasium.spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)
        # solid[j + 1][i + 1] is True for a wall cell (i, j); the one-cell border of True
        # around the grid makes the outside solid. Nested lists: the step reads single
        # cells, and list indexing is several times faster than numpy's for that.
        padded = np.ones((height + 2, width + 2), dtype=bool)
        padded[1:-1, 1:-1] = self.layout.walls.T
        self._solid: list[list[bool]] = padded.tolist()
        self._goal = self.layout.goal
        self._x, self._y = self._start_centre()
        self._background: np.ndarray | None = None

    @property
    def position(self) -> np.ndarray:
        """The point's position (x, y) in cell units: float64 array (2,), a copy."""
        return np.array((self._x, self._y))

    def set_position(self, xy: Sequence[float] | np.ndarray) -> None:
        """Place the point at (x, y), which must lie in a free cell of the maze."""
        x, y = (float(v) for v in np.asarray(xy, dtype=np.float64).reshape(2))
        width, height = self.layout.width, self.layout.height
        if not (0.0 <= x < width and 0.0 <= y < height):
            raise ValueError(
                f"position must lie in [0, {width}) × [0, {height}), got ({x!r}, {y!r})"
            )
        if self._solid[int(y) + 1][int(x) + 1]:
            raise ValueError(
                f"position ({x!r}, {y!r}) is inside the wall cell ({int(x)}, {int(y)})"
            )
        self._x, self._y = x, y

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        cx, cy = self._start_centre()
        spread = self.start_spread
        ox, oy = self.np_random.uniform(-spread, spread, size=2)
        self._x, self._y = cx + float(ox), cy + float(oy)
        return np.array((self._x, self._y)), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        ax, ay = float(action[0]), float(action[1])
        if not (math.isfinite(ax) and math.isfinite(ay)):
            raise ValueError(f"action must be finite, got {action!r}")
        dt = self.dt
        dx = (1.0 if ax > 1.0 else -1.0 if ax < -1.0 else ax) * dt
        dy = (1.0 if ay > 1.0 else -1.0 if ay < -1.0 else ay) * dt
        x, y = self._move(self._x, self._y, dx, dy)
        self._x, self._y = x, y
        reached = (int(x), int(y)) == self._goal
        return np.array((x, y)), (1.0 if reached else 0.0), reached, False, {}

    def _move(self, x: float, y: float, dx: float, dy: float) -> tuple[float, float]:
        """Move from (x, y) by (dx, dy), |dx|, |dy| < 1, stopping at wall faces."""
        ci, cj = int(x), int(y)  # positions are >= 0, so int() is floor()
        nx, ny = x + dx, y + dy
        # The fraction of the step at which the point crosses into the next column (tx) or
        # row (ty), and the direction of that crossing; inf when it stays.
        if nx >= ci + 1:
            tx, si = (ci + 1 - x) / dx, 1
        elif nx < ci:
            tx, si = (ci - x) / dx, -1
        else:
            tx, si = math.inf, 0
        if ny >= cj + 1:
            ty, sj = (cj + 1 - y) / dy, 1
        elif ny < cj:
            ty, sj = (cj - y) / dy, -1
        else:
            ty, sj = math.inf, 0
        if tx == ty == math.inf:
            return nx, ny
        solid = self._solid
        if tx <= ty:  # the column line comes first
            if solid[cj + 1][ci + si + 1]:
                nx = _face(ci, si)
            else:
                ci += si
            if sj and solid[cj + sj + 1][ci + 1]:
                ny = _face(cj, sj)
        else:  # the row line comes first
            if solid[cj + sj + 1][ci + 1]:
                ny = _face(cj, sj)
            else:
                cj += sj
            if si and solid[cj + 1][ci + si + 1]:
                nx = _face(ci, si)
        return nx, ny

    def render(self) -> np.ndarray | None:
        """With render_mode "rgb_array": the maze and the point, uint8 (H, W, 3)."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; returning None")
            return None
        return self.render_trajectory(np.empty((0, 2)))

    def render_trajectory(
        self, points: np.ndarray | Sequence[Sequence[float]], *, show_point: bool = True
    ) -> np.ndarray:
        """The maze with the polyline through ``points`` drawn on it.

        Works in any render mode, so coverage pictures need no rendering env.

        Args:
            points: array (N, 2) of positions (x, y) in cell units, for instance the
                observations of an episode or ``position_xy`` over a run. A row of NaN
                breaks the line (between episodes, say).
            show_point: also draw the point at its current position.

        Returns:
            uint8 array (height·cell_pixels, width·cell_pixels, 3).
        """
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2:
            raise ValueError(f"points must have shape (N, 2), got {points.shape}")
        if self._background is None:
            self._background = maze_image(self.layout, self.cell_pixels)
        image = self._background.copy()
        height, px = self.layout.height, self.cell_pixels
        draw_path(image, points, height, px, PATH_COLOR)
        if show_point:
            here = to_pixels(np.array([[self._x, self._y]]), height, px)[0]
            draw_disc(image, here, max(px / 4, 1.5), POINT_COLOR)
        return image

    def _start_centre(self) -> tuple[float, float]:
        i, j = self.layout.start
        return i + 0.5, j + 0.5


def _face(cell: int, direction: int) -> float:
    """The coordinate where the point stops against the wall next to ``cell``.

    Cells are half-open: moving up it stops just below the next line (the largest float
    still inside ``cell``); moving down it stops on the cell's own lower line.
    """
    return math.nextafter(cell + 1, -math.inf) if direction > 0 else float(cell)
