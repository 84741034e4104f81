"""Atomic writes on real filesystems: standard JSON, and a full disk refused in one line."""

from __future__ import annotations

import errno
import math
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from polyrl import atomic


def test_write_json_writes_non_finite_floats_as_null_at_any_depth(tmp_path, strict_json):
    path = tmp_path / "status.json"
    atomic.write_json(
        path,
        {
            "last_eval": math.nan,
            "best": np.float32("inf"),
            "worst": -math.inf,
            "losses": [1.5, np.float64("nan"), (np.inf, 2)],
            "curve": np.array([[0.5, np.nan], [-np.inf, 3.0]]),
            "nested": {"summary": [{"lp": np.float16("nan"), "steps": np.int64(7)}]},
            "where": Path("runs/a"),
            "ok": np.bool_(True),
        },
    )
    assert strict_json(path.read_text()) == {
        "last_eval": None,
        "best": None,
        "worst": None,
        "losses": [1.5, None, [None, 2]],
        "curve": [[0.5, None], [None, 3.0]],
        "nested": {"summary": [{"lp": None, "steps": 7}]},
        "where": "runs/a",
        "ok": True,
    }


def test_write_json_refuses_what_json_cannot_hold_and_writes_nothing(tmp_path):
    path = tmp_path / "x.json"
    with pytest.raises(TypeError, match="cannot write object to JSON"):
        atomic.write_json(path, {"x": object()})
    assert list(tmp_path.iterdir()) == []


def mount_tiny_tmpfs(where: Path, size: str = "64k") -> bool:
    """Mount a tmpfs of ``size`` at ``where``; False where this process may not mount."""
    where.mkdir()
    try:
        res = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
            capture_output=True,
            check=False,
        )
    except FileNotFoundError:
        return False
    return res.returncode == 0


@pytest.fixture
def full_disk(tmp_path):
    """A real 64 KiB filesystem (tmpfs); needs the right to mount, as root in a sandbox."""
    where = tmp_path / "tiny"
    if not mount_tiny_tmpfs(where):
        pytest.skip("cannot mount a tmpfs here (needs root or CAP_SYS_ADMIN)")
    yield where
    subprocess.run(["umount", str(where)], check=True)


def test_a_full_disk_is_a_write_error_naming_the_file_and_the_old_file_survives(
    full_disk, strict_json
):
    path = full_disk / "status.json"
    atomic.write_json(path, {"state": "running"})
    with pytest.raises(atomic.WriteError) as caught:
        atomic.write_bytes(path, os.urandom(200_000))  # random bytes: nothing to share
    err = caught.value
    assert err.errno == errno.ENOSPC and isinstance(err, OSError)
    assert str(err) == f"cannot write {str(path)!r}: No space left on device"
    assert strict_json(path.read_text()) == {"state": "running"}  # the old file, whole
    assert sorted(p.name for p in full_disk.iterdir()) == ["status.json"]  # no temporary


def polyrl_chain(out: Path, **kwargs) -> subprocess.CompletedProcess:
    """``polyrl chain --steps 20000 --out OUT`` in a process of its own (``kwargs`` for
    ``subprocess.run``): 320 KB of positions to write."""
    cmd = [sys.executable, "-m", "polyrl.cli.main", "chain", "--steps", "20000", "--out", str(out)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False, **kwargs)


def test_polyrl_refuses_a_full_disk_in_one_line_naming_the_file(full_disk):
    out = full_disk / "chain"
    res = polyrl_chain(out)
    assert res.returncode == 1
    assert res.stderr.count("\n") == 1, res.stderr  # one line, no traceback
    assert res.stderr.startswith(f"polyrl chain: error: cannot write '{out}/")
    assert res.stderr.endswith(": No space left on device\n")
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def limit_file_size() -> None:
    """In the child: files may not grow past 64 KiB (EFBIG), and that does not kill it."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))


def test_a_file_size_limit_is_refused_in_one_line_without_mounting(tmp_path):
    # The same failure as a full disk where no filesystem can be mounted: the kernel
    # refuses the write (EFBIG) once chain.npz (320 KB of positions) passes 64 KiB.
    out = tmp_path / "chain"
    res = polyrl_chain(out, preexec_fn=limit_file_size)
    assert res.returncode == 1
    assert res.stderr == (
        f"polyrl chain: error: cannot write '{out / 'chain.npz'}': File too large\n"
    )
    assert sorted(p.name for p in out.iterdir()) == ["chain.png", "correlation.png"]
