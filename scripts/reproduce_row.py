"""Train one row of a report's runs.csv again and check that its final return is the same.

    python scripts/reproduce_row.py docs/results/sparse_runs.csv --row 3 [--workdir DIR]
    python scripts/reproduce_row.py docs/results/sparse_runs.csv --run NAME

A report of ``polyrl benchmark`` writes runs.csv: one row per run, with the run's final
evaluation return and the command that trains it again (``polyrl benchmark SUITE ...
--only RUN --out DIR``). This script runs that command in ``--workdir`` (a new temporary
folder by default), reads the final evaluation return of the run it trained, and compares
it with the row's. The same seed on the same machine gives the same run, so the two must
be equal to the digits the CSV holds; another machine (another CPU, other library
versions) may differ in the last digits of floating point and so in the whole run.

Exit status: 0 when equal, 1 when not, 2 for a row or file that cannot be read.
"""

from __future__ import annotations

import argparse
import csv
import math
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path


def read_row(table: Path, row: int | None, run: str | None) -> dict[str, str]:
    """Row ``row`` (1 = the first after the header) or the row of run ``run``."""
    rows = list(csv.DictReader(table.read_text(encoding="utf-8").splitlines()))
    if run is not None:
        found = [r for r in rows if r["run"] == run]
        if not found:
            raise ValueError(f"{table}: no row for run {run!r}")
        return found[0]
    if row is None or not 1 <= row <= len(rows):
        raise ValueError(f"{table}: --row must be in [1, {len(rows)}], got {row}")
    return rows[row - 1]


def final_return(metrics: Path) -> float:
    """The last evaluation return in a run's metrics.csv."""
    rows = list(csv.DictReader(metrics.read_text(encoding="utf-8").splitlines()))
    values = [float(r["eval_return"]) for r in rows if r.get("eval_return") not in (None, "")]
    values = [v for v in values if math.isfinite(v)]
    if not values:
        raise ValueError(f"{metrics}: no evaluation")
    return values[-1]


def reproduce(row: dict[str, str], workdir: Path) -> tuple[float, float]:
    """Run the row's command in ``workdir``; (the row's final return, the new one)."""
    command = shlex.split(row["command"])
    if not command or command[:2] != ["polyrl", "benchmark"]:
        raise ValueError(f"row of run {row['run']!r} holds no polyrl benchmark command")
    out = Path(command[command.index("--out") + 1])
    name = command[command.index("--only") + 1]
    # The installed polyrl, run as this interpreter runs it.
    subprocess.run(
        [sys.executable, "-m", "polyrl", *command[1:], "--no-progress"], cwd=workdir, check=True
    )
    return float(row["final_return"]), final_return(workdir / out / "runs" / name / "metrics.csv")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("table", type=Path, help="a report's runs.csv")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--row", type=int, help="row number, 1 = the first after the header")
    which.add_argument("--run", help="the run's name (the run column)")
    p.add_argument("--workdir", type=Path, help="where to train (default: a new temp folder)")
    args = p.parse_args(argv)
    try:
        row = read_row(args.table, args.row, args.run)
    except (OSError, ValueError, KeyError) as err:
        print(f"reproduce_row: {err}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        workdir = args.workdir or Path(tmp)
        workdir.mkdir(parents=True, exist_ok=True)
        expected, got = reproduce(row, workdir)
    same = float(repr(got)) == expected
    verdict = "the same" if same else "DIFFERENT"
    print(f"{row['run']}: final return {got!r} now, {expected!r} in {args.table}: {verdict}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
