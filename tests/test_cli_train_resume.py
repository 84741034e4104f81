"""A run killed by SIGKILL, or stopped by SIGINT or SIGTERM, and resumed writes the same
metrics as one never interrupted."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import jax
import numpy as np
import pytest
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from polyrl.training.jax_run import restore_run
from polyrl.training.run_dir import RunDirectory

COMMON = [
    "--env", "Pendulum-v1", "--preset", "fast", "--steps", "2000", "--seed", "4",
    "--learning-starts", "200", "--train-every", "25", "--hidden-sizes", "32,32",
    "--batch-size", "32", "--eval-every", "500", "--eval-episodes", "2",
    "--eval-max-steps", "100", "--log-every", "100", "--checkpoint-every", "400",
    "--no-progress",
]  # fmt: skip
LOOPS = {
    # Plain loop: checkpoints at episode ends (every 200 steps), mid-block.
    "plain": ["--explorer", "gaussian", "--agent", "ddpg"],
    # Algorithm 1: checkpoints at cycle ends; both buffers, the chain and the noise.
    "polyrl": [
        "--explorer", "polyrl", "--agent", "ddpg", "--exploration-steps", "300",
        "--policy-steps", "300", "--block-size", "100",
    ],
    # Plain loop with VIME's bonus: the BNN, its Adam state, the buffer's statistics, the
    # queue of medians, VIME's key and the bonus column, all in the checkpoint (the BNN
    # trains every 300 steps, so checkpoints fall between its trainings and a block's
    # bonus is computed after a resume from the restored model).
    "vime": [
        "--explorer", "vime", "--agent", "ddpg", "--eta", "0.5", "--hidden-units", "8",
        "--weight-samples", "2", "--updates-per-batch", "20", "--minibatch-size", "8",
        "--min-pool-size", "100", "--model-every", "300",
    ],
}  # fmt: skip


def _train(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "polyrl.cli.main", "train", *args],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip


def _read(path: Path) -> str | None:
    try:
        return path.read_text()
    except FileNotFoundError:
        return None


def _kill_after_a_checkpoint(process: subprocess.Popen, out: Path, metrics_rows) -> int:
    """SIGKILL once a checkpoint exists and the run has logged past it; the env step of
    the last checkpoint."""
    deadline = time.monotonic() + 480  # VIME's compilations take minutes on a loaded CPU
    while time.monotonic() < deadline:
        status = json.loads(_read(out / "status.json") or "{}")
        saved = status.get("env_step", 0) if status.get("state") == "running" else 0
        rows = metrics_rows(out)
        if saved and rows and int(rows[-1]["env_step"]) >= saved + 200:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()
            return saved
        assert process.poll() is None, process.stderr.read().decode()
        time.sleep(0.01)
    raise AssertionError("the run never got past a checkpoint")


def _logged_steps(run, tag: str) -> list[int]:
    events = EventAccumulator(str(run / "tensorboard"))
    events.Reload()
    return [e.step for e in events.Scalars(tag)]


@pytest.mark.slow
# The vime case is the plain loop acting with Gaussian noise (VIME's inner strategy) and
# VIME's state beside it: it resumes the plain loop's learner, buffer, block and noise
# after a SIGKILL as the plain case would, so the plain case is left to the SIGINT test.
@pytest.mark.parametrize("loop", ["polyrl", "vime"])
def test_killed_and_resumed_run_matches_an_uninterrupted_one(tmp_path, loop, metrics_rows) -> None:
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    reference = _train(*COMMON, *LOOPS[loop], "--out", str(whole))
    interrupted = _train(*COMMON, *LOOPS[loop], "--out", str(killed))
    saved = _kill_after_a_checkpoint(interrupted, killed, metrics_rows)
    assert saved < 2000
    assert json.loads((killed / "status.json").read_text())["state"] == "running"
    resumed = _train("--resume", str(killed), "--no-progress")
    assert resumed.wait(timeout=240) == 0, resumed.stderr.read().decode()
    assert reference.wait(timeout=240) == 0, reference.stderr.read().decode()

    expected = metrics_rows(whole, timing=False)
    assert len(expected) == 20  # a row every 100 of 2000 steps
    # Every column but the timings (sps and wall_time), exactly.
    assert metrics_rows(killed, timing=False) == expected
    # TensorBoard hides what the killed process logged past its checkpoint: each step once.
    assert _logged_steps(killed, "critic_loss") == _logged_steps(whole, "critic_loss")
    assert _logged_steps(killed, "train/episode_return") == _logged_steps(
        whole, "train/episode_return"
    )
    assert json.loads((killed / "status.json").read_text())["state"] == "completed"
    if loop == "vime":
        rows = metrics_rows(killed, timing=False)
        assert float(rows[-1]["bonus_mean"]) > 0 and int(rows[-1]["model_updates"]) == 6 * 20
        a, b = (restore_run(d).loop for d in (whole, killed))
        assert a.bonus.model_updates == b.bonus.model_updates == 6 * 20
        vime_a, vime_b = (
            jax.tree.leaves((s.bonus.model, s.bonus.queue, s.bonus.key, s.replay.data))
            for s in (a, b)
        )
        assert len(vime_a) == len(vime_b)
        assert all(np.array_equal(x, y) for x, y in zip(vime_a, vime_b, strict=True))
    if loop == "polyrl":
        a, b = RunDirectory(whole).read_exploration(), RunDirectory(killed).read_exploration()
        # The exploration phase of each 600-step cycle: three whole and 200 steps of a fourth.
        assert sorted(a) == sorted(b) and len(a["action"]) == 3 * 300 + 200
        for name in a:
            np.testing.assert_array_equal(a[name], b[name])


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "loop"), [(signal.SIGINT, "plain"), (signal.SIGTERM, "polyrl")])
def test_an_interrupted_run_says_so_in_its_status_and_resumes_exactly(
    tmp_path, sig, loop, metrics_rows
) -> None:
    whole, out = tmp_path / "whole", tmp_path / "interrupted"
    steps = ["--steps", "4000"]  # the signal comes at the first row, at step 100
    reference = _train(*COMMON, *LOOPS[loop], *steps, "--out", str(whole))
    process = _train(*COMMON, *LOOPS[loop], *steps, "--out", str(out))
    while not metrics_rows(out):
        assert process.poll() is None, process.stderr.read().decode()
        time.sleep(0.01)
    os.kill(process.pid, sig)
    assert process.wait(timeout=120) == 128 + sig  # as a shell reports a process it ended
    err = process.stderr.read().decode()
    assert "Traceback" not in err
    status = json.loads((out / "status.json").read_text())  # standard JSON
    assert status["state"] == "interrupted" and status["signal"] == sig.name
    stopped = status["env_step"]
    assert 100 <= stopped < 4000
    last = err.strip().splitlines()[-1]
    resume = f"continue it with: polyrl train --resume {out}"
    if last == f"polyrl train: interrupted by {sig.name} at env step {stopped}, " + (
        f"checkpointed there; {resume}"
    ):
        # It ran on to the next episode's (cycle's) end and checkpointed there.
        assert int(metrics_rows(out)[-1]["env_step"]) == stopped
    else:
        # No safe point came within BOUNDARY_WAIT_S (a loaded machine): it stopped at once
        # and resumes from its last checkpoint instead, as exactly.
        assert re.fullmatch(
            rf"polyrl train: interrupted by {sig.name} at env step {stopped}; it resumes from "
            rf"its checkpoint at env step \d+; {re.escape(resume)}",
            last,
        ), last
    # A stray row past the checkpoint and a cut-off last line: resuming drops both.
    with open(out / "metrics.csv", "a") as f:
        f.write("99999,train,0,1,,,1.0,1.0,1.0,1.0\n12345,tra")
    resumed = _train("--resume", str(out), "--no-progress")
    assert resumed.wait(timeout=240) == 0, resumed.stderr.read().decode()
    assert reference.wait(timeout=240) == 0, reference.stderr.read().decode()
    assert len(metrics_rows(whole)) == 40
    # As if never interrupted, every column but timings.
    assert metrics_rows(out, timing=False) == metrics_rows(whole, timing=False)
    assert json.loads((out / "status.json").read_text())["state"] == "completed"
