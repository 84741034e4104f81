"""Finding the run directories a report is given: named directly, or under sweep
directories' ``runs/``."""

from __future__ import annotations

from pathlib import Path


def find_run_dirs(paths: list[Path]) -> list[Path]:
    """Run directories named directly, or found under sweep directories' ``runs/``.

    Each directory comes once, at its first mention, however often it is reached.
    """
    found: list[Path] = []
    for p in paths:
        p = Path(p)
        if (p / "config.json").exists() or (p / "status.json").exists():
            found.append(p)
        elif (p / "runs").is_dir():
            found.extend(sorted(d for d in (p / "runs").iterdir() if d.is_dir()))
        elif p.is_dir():
            found.extend(sorted(d for d in p.iterdir() if (d / "status.json").exists()))
    first: dict[Path, Path] = {}
    for d in found:
        first.setdefault(d.resolve(), d)
    return list(first.values())
