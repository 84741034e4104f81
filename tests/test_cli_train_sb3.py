"""`polyrl train --agent sb3-*`: Stable-Baselines3 baselines through polyrl's CLI and format."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
import torch

from polyrl.cli.main import main
from polyrl.reporting.run_records import load_runs
from polyrl.training.run_dir import RunDirectory

TINY = [
    "--env",
    "Pendulum-v1",
    "--steps",
    "400",
    "--eval-every",
    "200",
    "--eval-episodes",
    "1",
    "--log-every",
    "200",
    "--batch-size",
    "32",
    "--hidden-sizes",
    "32,32",
    "--no-progress",
]


def test_sb3_ddpg_trains_through_the_cli_into_a_run_directory_reports_can_read(
    tmp_path, metrics_rows
):
    out = tmp_path / "run"
    args = ["--agent", "sb3-ddpg", *TINY, "--learning-starts", "300", "--seed", "3"]
    assert main(["train", *args, "--out", str(out)]) == 0
    rows = metrics_rows(out)
    assert [int(r["env_step"]) for r in rows] == [200, 400]
    runs, skipped = load_runs([out])
    assert not skipped
    assert runs[0].agent == "sb3-ddpg" and runs[0].explorer == "gaussian" and runs[0].seed == 3


def test_sb3_agent_settings_map_onto_sb3_and_refuse_what_sb3_cannot_take(tmp_path, capsys):
    out = tmp_path / "never"
    assert (
        main(["train", "--agent", "sb3-td3", *TINY, "--exploration-steps", "5", "--out", str(out)])
        == 2
    )
    err = capsys.readouterr().err
    assert "sb3-td3 cannot take these settings" in err
    assert "exploration_steps (--exploration-steps): Algorithm 1's" in err
    assert (
        main(
            [
                "train",
                "--agent",
                "sb3-sac",
                *TINY,
                "--actor-lr",
                "1e-3",
                "--critic-lr",
                "3e-4",
                "--out",
                str(out),
            ]
        )
        == 2
    )
    assert "one learning rate" in capsys.readouterr().err
    assert main(["train", "--agent", "sb3-ddpg", "--env", "Pendulm-v1", "--out", str(out)]) == 2
    assert "did you mean 'Pendulum-v1'" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_an_sb3_run_as_interrupted_and_it_refuses_to_resume(tmp_path, sig):
    out = tmp_path / "run"
    args = [
        "train", "--agent", "sb3-td3", "--env", "Pendulum-v1", "--preset", "fast",
        "--steps", "100000", "--learning-starts", "100", "--random-steps", "100",
        "--train-every", "1", "--hidden-sizes", "16,16", "--batch-size", "16",
        "--eval-every", "50000", "--eval-episodes", "1", "--log-every", "100",
        "--no-progress", "--out", str(out),
    ]  # fmt: skip
    process = subprocess.Popen(
        [sys.executable, "-m", "polyrl.cli.main", *args],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    deadline = time.monotonic() + 180
    while not (out / "metrics.csv").exists():  # training has begun: SB3's loop is running
        assert process.poll() is None, process.stderr.read().decode()
        assert time.monotonic() < deadline, "the run never wrote a row"
        time.sleep(0.01)
    os.kill(process.pid, sig)
    assert process.wait(timeout=60) == 128 + sig  # as a shell reports a process it ended
    err = process.stderr.read().decode()
    assert "Traceback" not in err
    status = RunDirectory(out).status()
    assert status["state"] == "interrupted" and status["signal"] == sig.name
    assert 100 <= status["env_step"] < 100_000
    assert err.strip().splitlines()[-1] == (
        f"polyrl train: interrupted by {sig.name} at env step {status['env_step']}; it keeps "
        f"no checkpoint: train it again with --force --out {out}"
    )
    assert main(["train", "--resume", str(out)]) == 2  # refused: nothing to resume from


@pytest.mark.parametrize(("omp", "threads"), [(None, 1), ("2", 2), ("abc", 1)])
def test_an_sb3_run_trains_on_one_torch_thread_unless_omp_num_threads_says(
    tmp_path, monkeypatch, omp, threads
):
    """As a sweep's workers do (they run with OMP_NUM_THREADS set to their --threads)."""
    torch.set_num_threads(3)
    if omp is None:
        monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    else:
        monkeypatch.setenv("OMP_NUM_THREADS", omp)
    args = ["--agent", "sb3-ddpg", *TINY, "--steps", "200", "--eval-every", "200"]
    assert main(["train", *args, "--out", str(tmp_path / "run")]) == 0
    assert torch.get_num_threads() == threads
