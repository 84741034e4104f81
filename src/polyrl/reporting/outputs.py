"""Writing a report's files: figures and CSV tables, atomically, under slug names."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import matplotlib.pyplot as plt

from polyrl import atomic


def slugify(label: str) -> str:
    """A method's label as a file-name part."""
    return label.replace(" + ", "-").replace(" ", "_").replace("/", "_")


def task_slug(task: str) -> str:
    """A task id as a file-name part: ``polyrl/Maze2D-v0`` -> ``polyrl_Maze2D-v0``, and a
    ``module:id`` one without its colon, which a Markdown link would read as a URL scheme
    (and Windows refuses in a file name)."""
    return task.replace("/", "_").replace(":", "_")


def save(fig, path: Path) -> None:
    """Write ``fig`` to ``path`` and free it."""
    atomic.save_figure(path, fig)
    plt.close(fig)


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    atomic.write_text(path, buf.getvalue())
