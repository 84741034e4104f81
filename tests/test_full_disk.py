"""A full disk interrupts a run, it does not fail it: on a real tmpfs of 300 KiB, mounted
in a mount namespace of its own (``unshare``), a run stops when its checkpoint at env
step 3000 does not fit, says so in one line, leaves status interrupted with its last
checkpoint (2000) intact, and once the tmpfs is remounted larger resumes to the same
rows as a run on an ordinary disk."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from polyrl.cli.main import main
from polyrl.training import RunDirectory

pytestmark = pytest.mark.slow

# Sizes measured: this run's checkpoint grows by 36 bytes a buffer row, from about 100 kB
# at env step 1000 to 280 kB at 6000; a checkpoint is written beside the old one, so the
# one at 3000 (170 kB next to the 2000 one's 140 kB) is the first that cannot fit.
RUN = [
    "--env", "Pendulum-v1", "--explorer", "gaussian", "--agent", "ddpg", "--preset", "fast",
    "--steps", "6000", "--checkpoint-every", "1000", "--eval-every", "100000",
    "--hidden-sizes", "32,32", "--no-progress",
]  # fmt: skip
POLYRL = [sys.executable, "-m", "polyrl"]


def _namespaces_work(tmp: Path) -> bool:
    """Whether this kernel lets the test mount a tmpfs in a namespace of its own."""
    if shutil.which("unshare") is None:
        return False
    (tmp / "probe").mkdir()
    probe = "mount -t tmpfs -o size=64k tmpfs probe"
    done = subprocess.run(["unshare", "-r", "-m", "sh", "-c", probe], cwd=tmp, check=False)
    return done.returncode == 0


def test_a_full_disk_leaves_the_run_interrupted_and_it_resumes_once_there_is_space(
    tmp_path, metrics_rows
):
    if not _namespaces_work(tmp_path):
        pytest.skip("this kernel refuses user and mount namespaces (unshare -r -m)")
    train = " ".join([*POLYRL, "train", *RUN])
    resume = " ".join([*POLYRL, "train", "--resume", "disk/run", "--no-progress"])
    script = f"""
        mount -t tmpfs -o size=300k tmpfs disk
        {train} --out disk/run 2> first.err; echo $? > first.rc
        cp disk/run/status.json first-status.json
        mount -o remount,size=10m disk
        {resume} 2> second.err; echo $? > second.rc
        cp -r disk/run resumed
    """
    (tmp_path / "disk").mkdir()
    subprocess.run(["unshare", "-r", "-m", "sh", "-c", script], cwd=tmp_path, check=True)

    assert (tmp_path / "first.rc").read_text().strip() == "1"
    [line] = (tmp_path / "first.err").read_text().strip().splitlines()
    assert line == (
        "polyrl train: error: cannot write 'disk/run/checkpoint.npz': No space left on "
        "device: the disk is full; the run stopped at env step 3000. Once there is space, "
        "it resumes from its checkpoint at env step 2000 with: polyrl train --resume disk/run"
    )
    status = json.loads((tmp_path / "first-status.json").read_text())
    assert status["state"] == "interrupted" and status["cause"] == "storage full"
    assert status["env_step"] == 3000

    assert (tmp_path / "second.rc").read_text().strip() == "0"
    resumed = tmp_path / "resumed"
    assert RunDirectory(resumed).status()["state"] == "completed"
    assert main(["train", *RUN, "--out", str(tmp_path / "plain")]) == 0
    assert metrics_rows(resumed, timing=False) == metrics_rows(tmp_path / "plain", timing=False)
