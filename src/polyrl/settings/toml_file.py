"""Reading a TOML file (a config or a sweep file) with errors that name it."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any


def read_toml(path: str | Path, kind: str) -> dict[str, Any]:
    """The parsed TOML file ``path``; a ValueError names ``kind``, the file and, for a
    syntax error, its line and column."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ValueError(f"cannot read {kind} {str(path)!r}: {err.strerror}") from None
    except UnicodeDecodeError as err:
        raise ValueError(
            f"{kind} {str(path)!r} is not UTF-8 text (byte {err.start}: {err.reason})"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:  # its message carries the line and column
        raise ValueError(f"{kind} {str(path)!r} is not valid TOML: {err}") from None
