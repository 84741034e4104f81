"""One process per run directory: a live run refuses train, --force and --resume from
another process, naming the process; the lock is re-entrant in its own thread only."""

from __future__ import annotations

import hashlib
import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from polyrl.training.run_lock import LOCK, RunLock, held

# A run far longer than the test: it is stopped with SIGTERM at the end.
LONG = [
    "--env", "Pendulum-v1", "--preset", "fast", "--explorer", "gaussian", "--agent", "ddpg",
    "--steps", "1000000", "--learning-starts", "200", "--train-every", "25",
    "--hidden-sizes", "16,16", "--batch-size", "16", "--eval-every", "100000",
    "--log-every", "100", "--checkpoint-every", "400", "--no-progress",
]  # fmt: skip


def _polyrl(*args: str) -> list[str]:
    return [sys.executable, "-m", "polyrl.cli.main", "train", *args]


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_live_run_refuses_a_second_train_force_and_resume(tmp_path, metrics_rows) -> None:
    out = tmp_path / "live"
    first = subprocess.Popen(_polyrl(*LONG, "--out", str(out)), stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while not metrics_rows(out):
            assert first.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        config = _digest(out / "config.json")
        attempts = {
            "train": [*LONG, "--out", str(out)],
            "force": [*LONG, "--out", str(out), "--force"],
            "resume": ["--resume", str(out)],
        }
        for name, args in attempts.items():
            second = subprocess.run(_polyrl(*args), capture_output=True, text=True, timeout=120)
            assert second.returncode == 2, name
            lines = second.stderr.strip().splitlines()
            flag = "--resume" if name == "resume" else "--out"
            assert lines[-1] == (
                f"polyrl train: error: {flag} {str(out)!r} is live: process {first.pid} is "
                f"training it; wait for it to end, or stop it first (kill {first.pid} stops "
                "it at a safe point)"
            ), name
            assert "Traceback" not in second.stderr
            assert first.poll() is None, name  # the live run goes on, its files untouched
            assert _digest(out / "config.json") == config
        rows = len(metrics_rows(out))
        time.sleep(1.0)
        assert len(metrics_rows(out)) > rows  # still training after --force was refused
    finally:
        first.send_signal(signal.SIGTERM)
        first.wait(timeout=120)
    assert json.loads((out / "status.json").read_text())["state"] == "interrupted"
    # Not live any more: now the message may say how to continue.
    again = subprocess.run(_polyrl(*LONG, "--out", str(out)), capture_output=True, text=True)
    assert again.returncode == 2
    assert again.stderr.strip().splitlines()[-1] == (
        f"polyrl train: error: --out {str(out)!r} holds an unfinished run (interrupted); "
        f"continue it with --resume {str(out)!r}, or pass --force to start it over"
    )


def test_the_lock_is_re_entrant_in_its_thread_and_refuses_another_thread(tmp_path) -> None:
    outer = RunLock(tmp_path)
    assert outer.acquire()
    inner = RunLock(tmp_path)
    assert inner.acquire()  # the sweep's worker holds it, then start_run takes it again
    inner.release()
    refused: list[bool] = []
    other = threading.Thread(target=lambda: refused.append(RunLock(tmp_path).acquire()))
    other.start()
    other.join()
    assert refused == [False]  # a second run in one process is refused as well
    outer.release()
    after = RunLock(tmp_path)
    assert after.acquire()  # released: anyone may take it
    after.release()


def test_a_refused_run_leaves_no_folder_behind(tmp_path) -> None:
    new = tmp_path / "new"
    try:
        with held(new, "--out"):
            assert (new / LOCK).exists()
            raise ValueError("refused after the lock was taken")
    except ValueError:
        pass
    assert not new.exists()
