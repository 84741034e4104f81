"""One look for every report figure: colours that survive grayscale, and line styles."""

from __future__ import annotations

import itertools

# Okabe–Ito colours (distinguishable with colour-vision deficiencies), each paired with its
# own line style and marker so that a grayscale print still tells the methods apart.
COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
LINESTYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P", "X")


def method_styles(labels: list[str]) -> dict[str, dict[str, str]]:
    """A stable colour, line style and marker for each method label."""
    styles = {}
    for label, colour, ls, marker in zip(
        sorted(labels),
        itertools.cycle(COLOURS),
        itertools.cycle(LINESTYLES),
        itertools.cycle(MARKERS),
        strict=False,
    ):
        styles[label] = {"color": colour, "linestyle": ls, "marker": marker}
    return styles
