"""Writing a report's files: figures and CSV tables, atomically, under slug names."""

from __future__ import annotations

import csv
import hashlib
import io
from pathlib import Path

import matplotlib.pyplot as plt

from polyrl import atomic
from polyrl.reporting.title_fit import fit_titles


def slugify(label: str) -> str:
    """A method's label as a file-name part."""
    return label.replace(" + ", "-").replace(" ", "_").replace("/", "_")


def task_slug(task: str) -> str:
    """A task as a file-name part: ``polyrl/Maze2D-v0`` -> ``polyrl_Maze2D-v0``, and a
    ``module:id`` one without its colon, which a Markdown link would read as a URL scheme
    (and Windows refuses in a file name). A task given env kwargs or wrappers
    (``reporting.task_labels``) adds 8 hex digits of its JSON's SHA-256, so that each
    setting has files of its own and no file name holds JSON."""
    env_id, _, given = task.partition(" ")
    slug = env_id.replace("/", "_").replace(":", "_")
    if given:
        slug += "__" + hashlib.sha256(given.encode("utf-8")).hexdigest()[:8]
    return slug


def save(fig, path: Path) -> None:
    """Write ``fig`` to ``path``, its titles wrapped to fit it (``title_fit``), and free it."""
    fit_titles(fig)
    atomic.save_figure(path, fig)
    plt.close(fig)


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    atomic.write_text(path, buf.getvalue())
