"""The report's figures, one function each, from run records."""

from __future__ import annotations

import itertools

import matplotlib
import matplotlib.patches

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from polyrl.diagnostics import bond_correlation
from polyrl.reporting.action_maps import principal_plane
from polyrl.reporting.chain_plots import correlation_figure
from polyrl.reporting.method_names import display_name
from polyrl.reporting.style import method_styles


def learning_curves(
    task: str, curves: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]]
) -> Figure:
    """Mean evaluation return against env steps with a 95% bootstrap band per method,
    each named in the legend by its display name (``method_names``).

    Args:
        curves: label -> (steps (K,), mean (K,), low (K,), high (K,), number of seeds).
    """
    styles = method_styles(list(curves))
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    for label, (steps, mean, low, high, n) in sorted(curves.items()):
        st = styles[label]
        ax.plot(
            steps,
            mean,
            color=st["color"],
            linestyle=st["linestyle"],
            marker=st["marker"],
            markersize=4,
            markevery=max(1, len(steps) // 8),
            lw=1.8,
            label=f"{display_name(label)} (n={n} seeds)",
        )
        ax.fill_between(steps, low, high, color=st["color"], alpha=0.18, lw=0)
    ax.set(
        xlabel="environment steps (exploration phases included)",
        ylabel="evaluation return (mean over seeds)",
        title=f"{task}: evaluation return, mean and 95% CI over seeds",
    )
    ax.grid(alpha=0.3)
    # The bands are marks too: one legend entry says what every band is.
    handles, labels = ax.get_legend_handles_labels()
    band = matplotlib.patches.Patch(color="grey", alpha=0.3, lw=0)
    ax.legend([*handles, band], [*labels, "shaded: 95% bootstrap CI"], fontsize=8)
    fig.tight_layout()
    return fig


def action_maps(
    title: str,
    episodes: dict[str, np.ndarray],
    low: np.ndarray,
    high: np.ndarray,
    max_pairs: int = 6,
) -> Figure:
    """Heatmaps of exploratory actions, one column per episode (e.g. the first and a later).

    For d = 1 one row: the action against the step. For d = 2 one row: the action plane.
    For d > 2, a first row of the first two principal components (fitted on all episodes
    together) and a row per pairwise projection of the first action dimensions, up to
    ``max_pairs`` pairs.
    """
    first = next(iter(episodes.values()))
    d = first.shape[1]
    pairs = list(itertools.combinations(range(min(d, 4)), 2))[:max_pairs]
    rows = len(pairs) + (1 if d != 2 else 0)
    cols = len(episodes)
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.4 * cols + 0.8, 3.0 * rows), dpi=100, squeeze=False
    )
    if d > 2:
        together, _ = principal_plane(np.concatenate(list(episodes.values())))
        offsets = np.cumsum([0] + [len(e) for e in episodes.values()])
    for c, (name, actions) in enumerate(episodes.items()):
        r0 = 0
        if d == 1:
            axes[0, c].plot(actions[:, 0], color="#0072B2", lw=1)
            axes[0, c].set(
                title=f"{name}: action over the phase",
                xlabel="step in phase",
                ylabel="action[0]",
                ylim=(low[0], high[0]),
            )
            axes[0, c].grid(alpha=0.3)
            continue
        if d > 2:
            pc = together[offsets[c] : offsets[c + 1]]
            _hist(axes[0, c], pc[:, 0], pc[:, 1], None)
            axes[0, c].set(title=f"{name}: PC 1 vs PC 2", xlabel="PC 1", ylabel="PC 2")
            r0 = 1
        for r, (i, j) in enumerate(pairs, start=r0):
            box = [[low[i], high[i]], [low[j], high[j]]]
            _hist(axes[r, c], actions[:, i], actions[:, j], box)
            axes[r, c].set(
                title=f"{name}: action[{i}] vs action[{j}]",
                xlabel=f"action[{i}]",
                ylabel=f"action[{j}]",
            )
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _hist(ax, x: np.ndarray, y: np.ndarray, box) -> None:
    counts, xe, ye = np.histogram2d(x, y, bins=60, range=box)
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_equal(counts.T, 0), cmap="viridis", shading="auto")
    ax.figure.colorbar(mesh, ax=ax, label="visits")
    if box is not None:
        ax.set_xlim(box[0])
        ax.set_ylim(box[1])


def state_coverage(
    title: str,
    positions: dict[str, np.ndarray],
    axis_names: tuple[str, str],
    background: np.ndarray | None = None,
    extent=None,
) -> Figure:
    """Visited 2-D positions per method (torso x–y, or the maze), as 2-D histograms."""
    cols = len(positions)
    fig, axes = plt.subplots(1, cols, figsize=(3.6 * cols + 0.6, 3.4), dpi=100, squeeze=False)
    for ax, (label, xy) in zip(axes[0], positions.items(), strict=True):
        if background is not None:
            ax.imshow(background, extent=extent, origin="upper")
        rng = extent and [[extent[0], extent[1]], [extent[2], extent[3]]]
        counts, xe, ye = np.histogram2d(xy[:, 0], xy[:, 1], bins=50, range=rng)
        mesh = ax.pcolormesh(
            xe, ye, np.ma.masked_equal(counts.T, 0), cmap="magma", shading="auto", alpha=0.85
        )
        fig.colorbar(mesh, ax=ax, label="visits")
        ax.set(title=label, xlabel=axis_names[0], ylabel=axis_names[1])
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def pictures(
    title: str,
    images: dict[str, np.ndarray],
    key: list[tuple[str, tuple[int, int, int]]] | None = None,
) -> Figure:
    """RGB images side by side (the maze with each method's exploration path), each titled
    by its key in ``images``, and below them ``key``: what each colour of the pictures
    marks, (meaning, RGB 0-255), e.g. the maze's start and goal cells."""
    cols = len(images)
    fig, axes = plt.subplots(
        1, cols, figsize=(max(5.0, 3.6 * cols), 4.3 if key else 4.0), dpi=100,
        squeeze=False, layout="constrained",
    )  # fmt: skip
    for ax, (label, image) in zip(axes[0], images.items(), strict=True):
        ax.imshow(image)
        ax.set_title(label)
        ax.set_axis_off()
    fig.suptitle(title)
    if key:
        patches = [
            matplotlib.patches.Patch(facecolor=np.array(rgb) / 255, edgecolor="black", lw=0.5)
            for _, rgb in key
        ]
        fig.legend(
            patches, [meaning for meaning, _ in key], loc="outside lower center",
            ncol=len(key) if cols >= 3 else 2, fontsize=9, frameon=False,
        )  # fmt: skip
    return fig


def chain_correlation(
    title: str, segments: list[np.ndarray], step_size: float, requested: float, max_lag: int
) -> tuple[Figure, np.ndarray, np.ndarray]:
    """Measured bond correlation of exploration action chains against exp(−k b0/Lp).

    ``segments`` are unbroken stretches of the chain (n_i + 1, d); their correlations are
    averaged with weights n_i - k. Returns the figure, the lags and the correlation.
    """
    sums = np.zeros(max_lag + 1)
    weights = np.zeros(max_lag + 1)
    for seg in segments:
        lags, corr = bond_correlation(seg, max_lag)
        w = np.maximum(len(seg) - 1 - lags, 0)
        sums[: len(corr)] += corr * w
        weights[: len(corr)] += w
    keep = weights > 0
    lags = np.arange(max_lag + 1)[keep]
    corr = sums[keep] / weights[keep]
    fig = correlation_figure(
        lags, corr, step_size, requested, title=title, label="measured (exploration phases)"
    )
    return fig, lags, corr
