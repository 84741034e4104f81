"""Resuming what cannot be resumed as it is: a Stable-Baselines3 run, a corrupt checkpoint
(whose hint is followed here), and a metrics.csv damaged within the checkpoint's rows."""

from __future__ import annotations

import hashlib
import pickle
from pathlib import Path

import numpy as np
import pytest

from polyrl.cli.main import main
from polyrl.training import RunDirectory

# A tiny run (tests/conftest.py) of 1000 steps, checkpointed every 400.
RUN = {
    "explorer": "gaussian", "agent": "ddpg", "steps": 1000, "seed": 3, "train_every": 25,
    "eval_every": 500, "checkpoint_every": 400,
}  # fmt: skip


@pytest.fixture
def stopped(tmp_path, tiny_run) -> Path:
    """A run its callback stopped at its first checkpoint (env step 400): resumable."""
    out = tmp_path / "run"
    tiny_run(out, callback=lambda e: e.kind != "checkpoint", **RUN)
    return out


def _digests(out: Path) -> dict[str, str]:
    """The run's files (the lock file, which names its last holder, aside)."""
    files = [p for p in out.iterdir() if p.is_file() and p.name != ".lock"]
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in files}


def test_resuming_a_stable_baselines3_run_is_refused_in_one_line(tmp_path, capsys) -> None:
    out = tmp_path / "sb3"
    args = ["--agent", "sb3-ddpg", "--steps", "100", "--eval-every", "100"]
    assert main(["train", "--env", "Pendulum-v1", *args, "--eval-episodes", "1",
                 "--no-progress", "--out", str(out)]) == 0  # fmt: skip
    capsys.readouterr()
    before = _digests(out)
    assert main(["train", "--resume", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line == (
        f"polyrl train: error: --resume {str(out)!r} is a Stable-Baselines3 run (sb3-ddpg), "
        "which keeps no checkpoint and does not resume: train it again with --force"
    )
    assert _digests(out) == before


def test_the_corrupt_checkpoint_hint_is_one_that_works(stopped, metrics_rows, capsys) -> None:
    out = stopped
    first_rows = metrics_rows(out, timing=False)
    (out / "checkpoint.npz").write_bytes(b"PK\x03\x04 cut off")
    assert main(["train", "--resume", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.endswith("; delete it to restart the run from the beginning")
    # Doing as it says: the run starts over and goes to its end.
    (out / "checkpoint.npz").unlink()
    assert main(["train", "--resume", str(out), "--no-progress"]) == 0
    assert RunDirectory(out).status()["state"] == "completed"
    rows = metrics_rows(out, timing=False)
    assert [int(r["env_step"]) for r in rows] == list(range(100, 1001, 100))
    assert rows[: len(first_rows)] == first_rows  # the same seed from the start: the same rows


def test_a_damaged_row_the_checkpoint_accounts_for_is_refused(stopped, capsys) -> None:
    out = stopped
    text = (out / "metrics.csv").read_text()
    (out / "metrics.csv").write_text(text[: text.rindex(",")])  # the last row cut short
    before = _digests(out)
    assert main(["train", "--resume", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line == (
        f"polyrl train: error: {out / 'metrics.csv'} is damaged at row 4, one of the 4 its "
        f"checkpoint accounts for; restore it from a copy, or delete {out / 'checkpoint.npz'} "
        "and resume to restart the run from the beginning"
    )
    assert _digests(out) == before  # nothing rewritten


def test_a_metrics_csv_that_is_not_text_is_refused_naming_it(stopped, capsys) -> None:
    out = stopped
    (out / "metrics.csv").write_bytes(pickle.dumps({"env_step": [400]}))
    before = _digests(out)
    assert main(["train", "--resume", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(
        f"polyrl train: error: {out / 'metrics.csv'} cannot be read as UTF-8 text: 'utf-8' "
        "codec can't decode byte 0x80 in position 0"
    )
    assert _digests(out) == before


def test_a_planted_buffer_over_its_capacity_is_refused_naming_the_file(stopped, capsys) -> None:
    """Rows past those its counters hold: each array alone has the template's
    dtype and width, so only the buffer's counters, read together, tell."""
    out = stopped
    path = out / "checkpoint.npz"
    with np.load(path, allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    grown = [k for k, a in arrays.items() if a.ndim and a.shape[0] == 400]
    assert len(grown) == 5  # the replay buffer's five arrays, 400 rows each
    np.savez(path, **{k: np.concatenate([a] * 3) if k in grown else a for k, a in arrays.items()})
    before = _digests(out)
    assert main(["train", "--resume", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"polyrl train: error: checkpoint {str(path)!r} cannot be restored: ")
    assert "a replay buffer of capacity 100000 with count 400, cursor 400 and [1200] rows" in line
    assert _digests(out) == before
