"""Shared fixtures: tiny runs, a run's metrics rows, strict JSON, small sweep files and
polyrl run where an optional package is missing.

Each fixture gives a function, built only from polyrl's public seams (``polyrl.train``,
``polyrl.training.RunDirectory``), so that a test reads as what it checks. Those that
need no folder of their own are session-scoped and so serve module-scoped fixtures too.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

# One JAX compilation cache for the whole session: its xdist workers and every polyrl
# process a test starts (they inherit this environment) load a function that another test
# compiled at the same shapes, instead of compiling it again. Most tests train tiny runs of
# the same few shapes, so this takes about a third off a subprocess test (the SIGKILL
# resume test of VIME: 63 s cold, 52 s with the cache filling, 34 s warm). A cached function
# is the compiled one, so no result changes. Every compile is cached, however short, and
# the size bound turns on the cache's file lock, which the workers need because they read
# and write the folder at once. A cache the caller chose is kept.
if "JAX_COMPILATION_CACHE_DIR" not in os.environ:
    os.environ["JAX_COMPILATION_CACHE_DIR"] = str(
        Path(tempfile.gettempdir()) / "polyrl-tests-jax-cache"
    )
    os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = "0"
    os.environ["JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES"] = "0"
    os.environ["JAX_COMPILATION_CACHE_MAX_SIZE"] = str(4 * 2**30)

# polyrl imports JAX, which reads that environment at import.
import polyrl
from polyrl.api import Run
from polyrl.training import TIMING_COLUMNS, RunDirectory

# The tiny Pendulum run of ``tiny_run``: the fast preset, 400 steps that train from step
# 100 on, one evaluation episode of at most 50 steps at the end, a metrics row every 100
# steps, networks of 16 x 16 trained on batches of 16, no progress bar.
TINY_RUN: dict[str, Any] = {
    "env": "Pendulum-v1",
    "preset": "fast",
    "steps": 400,
    "learning_starts": 100,
    "eval_every": 400,
    "eval_episodes": 1,
    "eval_max_steps": 50,
    "log_every": 100,
    "hidden_sizes": (16, 16),
    "batch_size": 16,
    "progress": False,
}

# The [base] of ``sweep_file``'s sweeps (preset fast): a few hundred steps, one evaluation
# at the end (eval_every is steps unless given), checkpoints every 100 steps, Algorithm 1
# in cycles of 100 + 100 steps, networks of 16 x 16 on batches of 16.
TINY_SWEEP: dict[str, Any] = {
    "steps": 300,
    "eval_episodes": 1,
    "eval_max_steps": 50,
    "log_every": 100,
    "checkpoint_every": 100,
    "learning_starts": 50,
    "train_every": 50,
    "exploration_steps": 100,
    "policy_steps": 100,
}
TINY_SWEEP_AGENT: dict[str, Any] = {"hidden_sizes": [16, 16], "batch_size": 16}


def _given(defaults: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``defaults`` updated by ``overrides``; a setting given as None is left out."""
    return {k: v for k, v in {**defaults, **overrides}.items() if v is not None}


@pytest.fixture(scope="session")
def tiny_run() -> Callable[..., Run]:
    """``tiny_run(out, **settings)``: train a tiny run into ``out`` with ``polyrl.train``
    and return its ``polyrl.api.Run``.

    The run is ``TINY_RUN`` (400 steps of Pendulum-v1, fast preset, 16 x 16 networks)
    with ``settings`` over it: any keyword of ``polyrl.train`` (``explorer``, ``agent``,
    ``seed``, ``callback``, ``env``, ...). A setting given as None is not passed, so that
    the preset's value holds (``hidden_sizes=None``: the preset's networks)."""

    def run(out: str | Path, **settings: Any) -> Run:
        given = _given(TINY_RUN, settings)
        return polyrl.train(given.pop("env"), out=out, **given)

    return run


@pytest.fixture(scope="session")
def metrics_rows() -> Callable[..., list[dict[str, str]]]:
    """``metrics_rows(out, timing=True)``: the rows of run directory ``out``'s metrics.csv
    as ``RunDirectory(out).read_metrics()`` reads them (strings; no rows where there is no
    file). ``timing=False`` drops ``TIMING_COLUMNS`` (sps, wall_time), the columns that
    differ between two runs of one seed."""

    def read(out: str | Path, *, timing: bool = True) -> list[dict[str, str]]:
        rows = RunDirectory(out).read_metrics()
        if timing:
            return rows
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in rows]

    return read


@pytest.fixture(scope="session")
def strict_json() -> Callable[[str | bytes], Any]:
    """``strict_json(text)``: ``text`` parsed as RFC 8259 JSON, which has no NaN,
    Infinity or -Infinity: ``json.loads`` reads those, this raises ValueError instead."""

    def refuse(name: str) -> None:
        raise ValueError(f"not standard JSON: {name}")

    def loads(text: str | bytes) -> Any:
        return json.loads(text, parse_constant=refuse)

    return loads


@pytest.fixture
def sweep_file(tmp_path: Path) -> Callable[..., Path]:
    """``sweep_file(grid, agent=None, **base)``: write a small sweep file,
    tmp_path/sweep.toml, and return its path.

    It is ``preset = "fast"``, a [base] of ``TINY_SWEEP`` with ``base`` over it
    (``eval_every`` is ``steps`` unless given; a setting given as None is left out, to the
    preset), a [base.agent] of ``TINY_SWEEP_AGENT`` with ``agent`` over it, and then the
    [grid] table whose lines are ``grid``, as written."""

    def write(grid: str, *, agent: dict[str, Any] | None = None, **base: Any) -> Path:
        loop = _given(TINY_SWEEP, base)
        loop.setdefault("eval_every", loop["steps"])
        lines = ['preset = "fast"', "[base]"]
        # JSON's numbers, strings, booleans and lists of them are TOML's too.
        lines += [f"{key} = {json.dumps(value)}" for key, value in loop.items()]
        lines.append("[base.agent]")
        agent_values = _given(TINY_SWEEP_AGENT, agent or {})
        lines += [f"{key} = {json.dumps(value)}" for key, value in agent_values.items()]
        path = tmp_path / "sweep.toml"
        path.write_text("\n".join(lines) + "\n[grid]\n" + grid)
        return path

    return write


# Runs polyrl's command line with the module sys.argv[1] unimportable, as where its
# package is not installed; the command's arguments follow it.
_WITHOUT_MODULE = """
import sys
from importlib.abc import MetaPathFinder

hidden = sys.argv.pop(1)

class Hide(MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == hidden or name.startswith(hidden + "."):
            raise ImportError(f"No module named {name!r}")
        return None

sys.meta_path.insert(0, Hide())
from polyrl.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.fixture(scope="session")
def polyrl_without() -> Callable[..., subprocess.CompletedProcess]:
    """``polyrl_without(module, *argv)``: ``polyrl *argv`` in a fresh process where
    ``module`` (e.g. ``imageio_ffmpeg``) cannot be imported; its CompletedProcess, with
    stdout and stderr as text. The process imports this checkout's polyrl."""
    src = str(Path(polyrl.__file__).resolve().parents[1])

    def run(module: str, *argv: str) -> subprocess.CompletedProcess:
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
        return subprocess.run(
            [sys.executable, "-c", _WITHOUT_MODULE, module, *argv],
            capture_output=True, text=True, env=env, timeout=300, check=False,
        )  # fmt: skip

    return run
