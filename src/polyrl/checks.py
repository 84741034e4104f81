"""Argument checks shared by every layer.

Each check raises a ValueError whose message names the parameter, the value it got and
the allowed range, so that the command line can print it as it is.
"""

from __future__ import annotations

import difflib
import importlib
import math
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType

import numpy as np


def require_finite(name: str, value: float) -> float:
    """Return ``value`` as a float, refusing NaN, infinities and anything not a number (a
    string such as "0.08" or a bool included: int for float is fine)."""
    if isinstance(value, bool | str) or not isinstance(value, int | float | np.number):
        raise ValueError(f"{name} must be a number, got {value!r} ({type(value).__name__})")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x


def require_positive(name: str, value: float) -> float:
    """Return ``value`` if it is finite and > 0."""
    x = require_finite(name, value)
    if x <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return x


def require_non_negative(name: str, value: float) -> float:
    """Return ``value`` if it is finite and >= 0."""
    x = require_finite(name, value)
    if x < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return x


def require_in_range(
    name: str,
    value: float,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` if it lies in the interval between ``low`` and ``high``."""
    x = require_finite(name, value)
    below = x <= low if low_open else x < low
    above = x >= high if high_open else x > high
    if below or above:
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        raise ValueError(f"{name} must be in {left}{low}, {high}{right}, got {value!r}")
    return x


def require_bool(name: str, value: bool) -> bool:
    """Return ``value`` if it is a bool (a TOML ``true``; the string "true", or 1, is not)."""
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false, got {value!r} ({type(value).__name__})")
    return value


def require_int_at_least(name: str, value: int, minimum: int) -> int:
    """Return ``value`` if it is an integer >= ``minimum`` (a bool is not; a whole float,
    as TOML's 1e6, and a numpy integer are)."""
    number = isinstance(value, int | float | np.integer) and not isinstance(value, bool)
    if not number or not math.isfinite(value) or int(value) != value:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


# The largest seed: what an int64 holds, as TensorBoard's hyperparameters and torch's
# generator take it (numpy's SeedSequence would take any size).
MAX_SEED = 2**63 - 1


def require_seed(name: str, value: int) -> int:
    """Return ``value`` if it is an integer in [0, ``MAX_SEED``]."""
    seed = require_int_at_least(name, value, 0)
    if seed > MAX_SEED:
        raise ValueError(f"{name} must be an integer in [0, 2**63 - 1], got {value!r}")
    return seed


def require_choice(name: str, value: str, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``; else name the closest valid ones."""
    options = list(choices)
    if value in options:
        return value
    raise ValueError(unknown_name_message(name, value, options))


def unknown_name_message(name: str, value: str, options: Iterable[str]) -> str:
    """A message for an unknown name that suggests the closest valid ones."""
    options = sorted(options)
    close = difflib.get_close_matches(str(value), options, n=3, cutoff=0.5)
    valid = ", ".join(options)
    if not close:
        return f"unknown {name} {value!r}; valid: {valid}"
    return f"unknown {name} {value!r}; did you mean {' or '.join(map(repr, close))}? Valid: {valid}"


def import_module_named(subject: str, module: str) -> ModuleType:
    """``importlib.import_module(module)`` for ``subject`` (``"env 'm:Env-v0'"``, say); a
    module that is missing or whose own code fails is a ValueError of one line naming
    both."""
    try:
        return importlib.import_module(module)
    except ImportError as err:
        raise ValueError(f"{subject}: cannot import module {module!r}: {err}") from None
    except Exception as err:  # the module's own code failed: say so in one line
        raise ValueError(
            f"{subject}: importing module {module!r} raised {type(err).__name__}: {err}"
        ) from None


def require_output_dir(name: str, value: str | os.PathLike) -> Path:
    """Return ``value`` as a Path if a folder can be made or written there.

    Refuses, before anything is written: an empty path (which would mean the current
    folder without saying so), a path that is a file, a path under a file, and a folder
    (or, where the path does not exist yet, its nearest existing parent) that this
    process may not write into. ``os.access`` decides the last one, so a process with
    root's permission bypass is refused only where the filesystem itself is read-only.
    """
    text = os.fspath(value)
    if text == "":
        raise ValueError(f"{name} must name a folder, got ''; pass . for the current folder")
    path = Path(text)
    existing = path
    while not _visible(existing):
        existing = existing.parent  # Path('.').parent is Path('.'), which is visible
    if existing.is_symlink() and not existing.exists():
        raise ValueError(f"{name} {text!r} passes through the broken link {str(existing)!r}")
    if not existing.is_dir():
        if existing == path:
            raise ValueError(f"{name} {text!r} is a file, not a folder; choose another path")
        raise ValueError(
            f"{name} {text!r} lies under {str(existing)!r}, which is a file, not a folder"
        )
    where = "" if existing == path else f" (its nearest existing parent {str(existing)!r})"
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(
            f"{name} {text!r} cannot be written: no write permission{where}, or a "
            "read-only filesystem; choose another path"
        )
    _require_short_names(name, text, path, existing)
    try:  # root passes os.access everywhere, and /proc or /sys take no files: try one
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as err:
        raise ValueError(
            f"{name} {text!r} cannot be written: a file cannot be made there{where} "
            f"({err.strerror or err}); choose another path"
        ) from None
    return path


def _require_short_names(name: str, text: str, path: Path, existing: Path) -> None:
    """Refuse a folder name longer than the filesystem's limit (255 bytes on most)."""
    try:
        limit = os.pathconf(existing, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    new_parts = path.parts[len(existing.parts) :] if existing != Path(".") else path.parts
    for part in new_parts:
        if len(os.fsencode(part)) > limit:
            raise ValueError(
                f"{name} {text!r} has a folder name of {len(os.fsencode(part))} bytes; "
                f"this filesystem takes names of up to {limit}"
            )


def _visible(path: Path) -> bool:
    """Whether ``path`` exists as far as this process can see (a link counts, broken or
    not); False where it is missing, lies under a file, or behind a folder this process
    may not search."""
    try:
        path.lstat()
    except OSError:
        return False
    return True


def machine_memory() -> int:
    """Bytes of physical memory of this machine (SC_PHYS_PAGES × SC_PAGE_SIZE)."""
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def format_bytes(size: int) -> str:
    """``size`` bytes in the largest binary unit that keeps it >= 1 ("16.1 GiB")."""
    for unit, scale in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size} B"
