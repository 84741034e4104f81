"""The command line answers help and argument errors without loading the heavy libraries.

Each case runs ``polyrl`` in a fresh interpreter and lists the modules it imported: help
and a refused argument must not import JAX, torch, Stable-Baselines3, Ray or MuJoCo (nor
matplotlib), which take seconds to load.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import polyrl

HEAVY = ("jax", "torch", "stable_baselines3", "ray", "mujoco", "matplotlib")

# Runs polyrl's main with the given arguments, then prints the exit code and the
# top-level names of the modules imported, as JSON on the last line.
_PROBE = """
import json, sys
from polyrl.cli.main import main
try:
    code = main(sys.argv[1:])
except SystemExit as exit:
    code = exit.code
print(json.dumps([code, sorted({name.split(".")[0] for name in sys.modules})]))
"""


def _run(args: list[str], cwd: Path) -> tuple[int, set[str], str]:
    src = str(Path(polyrl.__file__).parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=120,
    )
    code, modules = json.loads(done.stdout.strip().splitlines()[-1])
    return code, set(modules), done.stderr


@pytest.mark.parametrize(
    "args",
    [
        ["--help"],
        ["train", "--help"],
        *([name, "--help"] for name in ("demo", "chain", "evaluate", "explore", "sweep")),
        *([name, "--help"] for name in ("envs", "status", "report", "benchmark", "tune")),
    ],
    ids=" ".join,
)
def test_help_imports_none_of_the_heavy_libraries(args, tmp_path):
    code, modules, _ = _run(args, tmp_path)
    assert code == 0
    assert not modules & set(HEAVY), sorted(modules & set(HEAVY))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["train", "--steps", "many", "--out", "r"], "expected an integer, got 'many'"),
        (["train", "--agent", "ddqn", "--out", "r"], "unknown agent 'ddqn'"),
        (["train", "--env-kwargs", "threshold=high", "--out", "r"], "not a TOML value"),
        (["sweep", "missing.toml"], "cannot read sweep file"),
        (["benchmark", "sprase", "--dry-run"], "unknown suite 'sprase'"),
    ],
)
def test_an_argument_error_is_refused_without_the_heavy_libraries(args, message, tmp_path):
    code, modules, stderr = _run(args, tmp_path)
    assert code == 2 and message in stderr
    assert not modules & set(HEAVY), sorted(modules & set(HEAVY))
    assert list(tmp_path.iterdir()) == []  # nothing written
