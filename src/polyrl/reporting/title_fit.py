"""Titles that fit their figure: wrapped onto more lines where one line runs past it.

A title names its task, and a task's label can be long (``gymnasium_robotics:
PointMaze_UMaze-v3``, or an id with its env kwargs as JSON): on one line it ran past the
canvas and the saved image cut it ("...95% CI over see"). ``fit_titles`` measures each
title as the renderer draws it and wraps the ones too wide, at spaces, onto as many lines
as they need; the layout is then made again so that the taller title gets its room.
"""

from __future__ import annotations

import textwrap

from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.text import Text

# Share of the canvas's width a title may take, so that a fitted one keeps a margin.
_CANVAS_SHARE = 0.96
# Fit and lay out again at most this often: each round only adds lines, so few are needed.
_ROUNDS = 3


def fit_titles(fig: Figure) -> None:
    """Wrap the suptitle and each axes' title of ``fig`` that is wider than its room.

    A title is centred: on the canvas for the suptitle, on its panel for a panel's title,
    so its room is twice the way from that centre to the nearer edge of the canvas; where
    several panels sit side by side, no more than the panel's own width, since a wider
    title would run into its neighbour's. A wrapped title is taller, and the layout made
    again for it moves the panels: so fitting repeats until every title fits as laid out.
    """
    for _ in range(_ROUNDS):
        renderer = fig.canvas.get_renderer()
        panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax.title.get_text()]
        rooms: list[tuple[Text, float]] = []
        for ax in panels:
            box = ax.get_window_extent(renderer)
            room = _centred_room(fig, (box.x0 + box.x1) / 2)
            rooms.append((ax.title, room if len(panels) == 1 else min(room, box.width)))
        if fig.get_suptitle():
            # No public getter of the suptitle's Text; its x is a figure fraction.
            suptitle = fig._suptitle
            rooms.append(
                (suptitle, _centred_room(fig, suptitle.get_position()[0] * fig.bbox.width))
            )
        wrapped = [_wrap(text, room, renderer) for text, room in rooms]
        if not any(wrapped):
            return
        if isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine):
            fig.canvas.draw()  # a constrained layout is made again as it is drawn
        else:
            fig.tight_layout()


def _centred_room(fig: Figure, centre: float) -> float:
    """The widest text centred at ``centre`` (pixels from the canvas's left) that keeps
    its margin on the canvas."""
    margin = fig.bbox.width * (1 - _CANVAS_SHARE) / 2
    return 2 * max(0.0, min(centre - margin, fig.bbox.width - margin - centre))


def _wrap(text: Text, room: float, renderer) -> bool:
    """Wrap each line of ``text`` at spaces onto the fewest lines no wider than ``room``
    pixels (a word wider than the room keeps a line of its own); whether it was wrapped."""
    original = text.get_text()
    if text.get_window_extent(renderer).width <= room:
        return False
    lines = original.split("\n")  # a line break the title has stays one
    for width in range(max(map(len, lines)) - 1, 0, -1):
        text.set_text("\n".join(textwrap.fill(x, width, break_long_words=False) for x in lines))
        if text.get_window_extent(renderer).width <= room:
            return True
    return True
