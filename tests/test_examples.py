"""Every script of examples/ runs, at a tiny budget, as a user would run it: in its own
process, from a fresh working folder, printing what it says it prints."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
RUNS = {
    "train_and_load.py": (["--steps", "300", "--out", "run"], "one episode of the loaded policy"),
    "sb3_drop_in.py": (["--steps", "300"], "TD3 with PolyRL action noise, 300 steps: return"),
    "tune_noise.py": (
        ["--trials", "2", "--steps", "400", "--out", "tune"],
        "the dense suite would run with sigma",
    ),
    "sweep_and_report.py": (
        ["--steps", "300", "--seeds", "2", "--out", "sweep"],
        "4 of 4 runs completed",
    ),
}


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(RUNS)


@pytest.mark.parametrize("name", sorted(RUNS))
def test_an_example_runs_to_its_end(name, tmp_path):
    args, printed = RUNS[name]
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        cwd=tmp_path, capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert printed in done.stdout
    if name == "sweep_and_report.py":
        assert (tmp_path / "sweep" / "report" / "report.html").is_file()
