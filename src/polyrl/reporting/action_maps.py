"""Pictures of visited actions: the heatmaps of the paper's Figures 3, 5 and 6."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure


def principal_plane(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Project (n, d) points on their first two principal components.

    Returns:
        (projected (n, 2), explained variance ratio (2,)). For d <= 2 the points are
        returned as they are (padded with zeros when d = 1).
    """
    x = np.asarray(points, dtype=np.float64)
    if x.shape[1] == 1:
        return np.hstack([x, np.zeros_like(x)]), np.array([1.0, 0.0])
    if x.shape[1] == 2:
        return x, np.array([np.nan, np.nan])
    centred = x - x.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    var = s**2
    return centred @ vt[:2].T, var[:2] / var.sum()


def broken_at_jumps(points: np.ndarray, factor: float = 5.0) -> np.ndarray:
    """The (n, 2) path with NaN rows inserted where a step is ``factor`` times longer than
    the median of the steps that move at all: a restarted chain or a new episode is drawn
    as separate pieces, not joined by lines across the picture.

    Held steps, a point pinned against a wall, would drag a plain median down to nothing
    and break the path at every real step: Maze2D's point moves not at all then, and
    MuJoCo's PointMaze ball creeps by its soft contact, about 1e-7 m a step against real
    steps of centimetres. So a step counts as moving only above a thousandth of the 90th
    percentile step (a level that restarts, being rare, do not set)."""
    if len(points) < 3:
        return points
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    held = max(1e-3 * float(np.percentile(steps, 90)), 1e-12 * float(steps.max()))
    moving = steps[steps > held]
    if moving.size == 0:
        return points
    jumps = np.flatnonzero(steps > factor * np.median(moving)) + 1
    return np.insert(points, jumps, np.nan, axis=0)


def action_heatmap(
    actions: np.ndarray,
    low: np.ndarray | float,
    high: np.ndarray | float,
    *,
    title: str = "Visited actions",
    bins: int = 100,
) -> Figure:
    """A 2-D histogram of visited actions with the walk drawn over it.

    Args:
        actions: (n, d) actions in order. d = 2 shows the action plane in the box; d > 2
            shows the first two principal components.
        low, high: the action box, scalars or (d,).
    """
    x = np.asarray(actions, dtype=np.float64)
    d = x.shape[1]
    plane, ratio = principal_plane(x)
    fig, ax = plt.subplots(figsize=(5.6, 4.8), dpi=110)
    if d == 2:
        lo = np.broadcast_to(np.asarray(low, dtype=np.float64), (2,))
        hi = np.broadcast_to(np.asarray(high, dtype=np.float64), (2,))
        extent = [[lo[0], hi[0]], [lo[1], hi[1]]]
        xlabel, ylabel = "action[0]", "action[1]"
    else:
        pad = 0.05 * (plane.max(axis=0) - plane.min(axis=0) + 1e-12)
        extent = [
            [plane[:, 0].min() - pad[0], plane[:, 0].max() + pad[0]],
            [plane[:, 1].min() - pad[1], plane[:, 1].max() + pad[1]],
        ]
        xlabel = f"PC 1 ({100 * ratio[0]:.0f}% of variance)"
        ylabel = f"PC 2 ({100 * ratio[1]:.0f}% of variance)"
    counts, xe, ye = np.histogram2d(plane[:, 0], plane[:, 1], bins=bins, range=extent)
    shown = np.ma.masked_equal(counts.T, 0)
    mesh = ax.pcolormesh(xe, ye, shown, cmap="viridis", shading="auto")
    fig.colorbar(mesh, ax=ax, label="visits per cell")
    path = broken_at_jumps(plane)
    ax.plot(path[:, 0], path[:, 1], color="black", lw=0.4, alpha=0.5)
    ax.plot(*plane[0], "o", color="white", mec="black", ms=7, label="start")
    ax.plot(*plane[-1], "s", color="black", ms=6, label="end")
    ax.set(xlim=extent[0], ylim=extent[1], xlabel=xlabel, ylabel=ylabel, title=title)
    ax.set_aspect("equal" if d == 2 else "auto")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig
