"""`polyrl chain` end to end, and refusals that write nothing."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from PIL import Image

from polyrl.cli.main import main


def test_chain_command_writes_a_picture_and_the_walk(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["chain", "--dim", "3", "--steps", "3000", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "measured persistence length" in printed
    x = np.load(out / "chain.npz")["positions"]
    assert x.shape == (3001, 3)
    img = np.asarray(Image.open(out / "chain.png").convert("L"))
    assert img.shape[0] > 300 and img.shape[1] > 300
    assert img.std() > 10  # not blank


def test_bad_chain_parameters_exit_non_zero_and_write_nothing(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["chain", "--persistence-length", "-1", "--out", str(out)]) == 2
    assert "persistence_length must be > 0" in capsys.readouterr().err
    assert main(["chain", "--boundary", "reflekt", "--out", str(out)]) == 2
    assert "did you mean 'reflect'" in capsys.readouterr().err
    assert not out.exists()


def test_console_script_help_lists_subcommands():
    res = subprocess.run(
        [sys.executable, "-m", "polyrl.cli.main", "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "chain" in res.stdout


def test_drawn_paths_break_at_restarts_but_not_at_held_steps():
    from polyrl.reporting.action_maps import broken_at_jumps

    walk = np.cumsum(np.full((20, 2), 0.01), axis=0)
    held = np.repeat(walk[-1:], 30, axis=0)  # a point pinned at a wall: steps of zero
    restart = walk - 5.0  # a new chain far away
    path = broken_at_jumps(np.concatenate([walk, held, restart]))
    breaks = np.flatnonzero(np.isnan(path[:, 0]))
    assert breaks.tolist() == [50]  # exactly one break, before the restart
    # A MuJoCo ball pressed against a wall creeps by about 1e-7 a step: held all the same.
    creep = held + 1e-7 * np.arange(30)[:, None]
    path = broken_at_jumps(np.concatenate([walk, creep, restart]))
    assert np.flatnonzero(np.isnan(path[:, 0])).tolist() == [50]
