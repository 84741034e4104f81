"""Atomic file writes: write to a temporary name in the same folder, then rename.

A reader, or a run resumed after a kill, sees either the old file or the new one, never
a half-written one. The file gets the permissions a plain ``open(path, "w")`` would give
it (0644 under umask 022), so run directories can be shared like any other files.
A write that fails (a full disk, a read-only folder, a path under a file) raises
``WriteError`` naming the file, and leaves no temporary file behind.

JSON is written as standard JSON (RFC 8259), which has no NaN or Infinity: non-finite
floats, numpy's included, are written as ``null``.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import secrets
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np


class WriteError(OSError):
    """A file could not be written; ``str()`` is one line naming the file and the cause.

    An OSError, so that code handling I/O failures keeps handling it; ``errno`` and
    ``filename`` are those of the failure.
    """

    def __init__(self, path: Path, cause: OSError) -> None:
        super().__init__(cause.errno, cause.strerror or str(cause), str(path))
        self.path = path

    def __str__(self) -> str:
        return f"cannot write {str(self.path)!r}: {self.strerror}"


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (fsync, then rename).

    Raises:
        WriteError: when the folder cannot be made or the file cannot be written.
    """
    with replacing(path) as tmp, open(tmp, "wb") as f:
        f.write(data)


@contextlib.contextmanager
def replacing(path: str | os.PathLike) -> Iterator[Path]:
    """A new, empty temporary file beside ``path`` (``.NAME.<16 hex>.tmp``) for the block
    to fill, by name: for a writer that opens the file itself, such as ffmpeg. Once the
    block ends, the file is synced and renamed onto ``path``; where the block raises, it
    is removed and ``path`` is left as it was.

    Raises:
        WriteError: when the folder cannot be made or the file cannot be written (an
            OSError of the block's included).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = _create_temp_file(path)
        os.close(fd)
    except OSError as err:
        raise WriteError(path, err) from err
    try:
        yield tmp
        with open(tmp, "rb") as f:  # fsync syncs the file, whichever descriptor asks
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as err:
        tmp.unlink(missing_ok=True)
        if isinstance(err, OSError) and not isinstance(err, WriteError):
            raise WriteError(path, err) from err
        raise


def _create_temp_file(path: Path) -> tuple[int, Path]:
    """Create a new empty file beside ``path`` and open it for writing: (descriptor, path).

    The file is created with mode 0666 less the process umask, which the kernel applies,
    as ``open()`` does. ``tempfile.mkstemp`` would create it 0600, and the rename would then
    leave every atomically written file readable by its owner alone. Letting the kernel
    apply the umask (rather than reading it and calling chmod) is free of the race that
    reading it has: ``os.umask`` can only be read by setting it, for every thread at once.
    """
    # O_EXCL: never open an existing file. 64 random bits make a name already in use
    # (left by a killed writer, or another writer's) vanishingly unlikely.
    tmp = path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp"
    return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), tmp


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` as UTF-8 to ``path`` atomically."""
    write_bytes(path, text.encode("utf-8"))


def write_json(path: str | os.PathLike, obj: Any) -> None:
    """Write ``obj`` as standard JSON, non-finite floats as ``null`` (see ``finite_json``)."""
    text = json.dumps(finite_json(obj), indent=2, sort_keys=True, allow_nan=False)
    write_text(path, text + "\n")


def finite_json(obj: Any) -> Any:
    """``obj`` with numpy values as Python ones and NaN / ±Infinity as None, recursively.

    Dicts, lists and tuples are walked; numpy arrays and scalars become lists and Python
    numbers; paths become strings. Raises TypeError for anything JSON cannot hold.
    """
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite_json(v) for v in obj]
    if isinstance(obj, np.ndarray | np.generic):
        return finite_json(obj.tolist())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, str | int | bool) or obj is None:
        return obj
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot write {type(obj).__name__} to JSON")


def save_npz(path: str | os.PathLike, **arrays: np.ndarray) -> None:
    """Write ``arrays`` as one compressed .npz file, atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    write_bytes(path, buf.getvalue())


def save_figure(path: str | os.PathLike, fig: Any, **kwargs: Any) -> None:
    """Save a matplotlib figure atomically; the format follows the suffix of ``path``."""
    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".") or "png", **kwargs)
    write_bytes(path, buf.getvalue())
