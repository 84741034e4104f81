"""Atomically written files get the mode a plain open() gives under the process umask."""

from __future__ import annotations

import contextlib
import os
import stat
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from polyrl import atomic
from polyrl.video import video_file


@contextlib.contextmanager
def umask(mask: int) -> Iterator[None]:
    # The umask is per process; tests in one worker run one at a time, and it is restored.
    previous = os.umask(mask)
    try:
        yield
    finally:
        os.umask(previous)


def _save_figure(path: Path) -> None:
    fig = Figure()  # no pyplot: nothing global to choose or close
    fig.add_subplot().plot([0, 1], [1, 0])
    atomic.save_figure(path, fig)


def _replace(path: Path) -> None:
    with atomic.replacing(path) as tmp:
        tmp.write_bytes(b"written by name")


def _write_video(path: Path) -> None:
    with video_file(path, fps=30) as video:
        video.write(np.zeros((16, 16, 3), np.uint8))


WRITERS: dict[str, tuple[str, Callable[[Path], None]]] = {
    "write_bytes": ("data.bin", lambda p: atomic.write_bytes(p, b"\x00\x01")),
    "replacing": ("by-name.bin", _replace),
    "video_file": ("episode.mp4", _write_video),
    "write_text": ("notes.txt", lambda p: atomic.write_text(p, "hello\n")),
    "write_json": ("config.json", lambda p: atomic.write_json(p, {"a": np.arange(3)})),
    "save_npz": ("arrays.npz", lambda p: atomic.save_npz(p, x=np.zeros((2, 3)))),
    "save_figure": ("figure.png", _save_figure),
}


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.parametrize("writer", sorted(WRITERS))
@pytest.mark.parametrize(
    ("mask", "expected"),
    [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)],
    ids=["umask-022", "umask-077", "umask-002"],
)
def test_atomic_writers_follow_the_umask(tmp_path, writer, mask, expected):
    name, write = WRITERS[writer]
    path = tmp_path / name
    with umask(mask):
        write(path)
        plain = tmp_path / "plain"
        plain.write_bytes(b"")  # what open() gives under the same umask
    assert _mode(path) == expected == _mode(plain)
    assert path.stat().st_size > 0
    # Only the file itself and the plain one: no temporary file is left behind.
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([name, "plain"])


def test_overwriting_a_file_keeps_the_new_contents_and_the_umask_mode(tmp_path):
    path = tmp_path / "status.json"
    with umask(0o022):
        atomic.write_json(path, {"state": "running"})
        path.chmod(0o600)
        atomic.write_json(path, {"state": "completed"})
    assert path.read_text() == '{\n  "state": "completed"\n}\n'
    assert _mode(path) == 0o644


def test_explore_run_directory_is_readable_by_others_under_umask_022(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "polyrl.cli.main", "explore", "--env", "polyrl/Maze2D-v0"]
    cmd += ["--steps", "200", "--out", str(out), "--no-progress"]
    with umask(0o022):  # the child inherits it
        subprocess.run(cmd, check=True, capture_output=True, text=True)
    files = [p for p in out.rglob("*") if p.is_file()]
    names = {p.name for p in files}
    assert {"config.json", "status.json", "exploration.npz", "actions.png"} <= names
    assert {p.relative_to(out).as_posix(): oct(_mode(p)) for p in files} == {
        p.relative_to(out).as_posix(): oct(0o644) for p in files
    }
