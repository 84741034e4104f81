"""One process at a time per run directory: an ``flock`` on ``RUN_DIR/.lock``.

``polyrl train`` (with or without ``--force``), ``--resume`` and a sweep's worker each hold
the lock of their run directory for the whole run, so two processes never write one run.
The file holds the pid of its holder, for the refusal to name; the kernel drops the lock
when that process ends, however it ends (SIGKILL included), so a lock file left behind
never blocks anyone.

Within one process the lock is re-entrant per thread: a sweep's worker holds it while it
decides to start or resume, and ``start_run`` / ``resume_run`` take it again inside.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import threading
import time
from collections.abc import Iterator
from pathlib import Path

LOCK = ".lock"
# A reader checking whether a run is live (``SweepStore.is_locked``) holds the lock for a
# moment; a process starting meanwhile retries for this long before it calls the run live.
_RETRY_S, _RETRY_EVERY_S = 0.5, 0.02
# (lock file's real path, thread) -> [descriptor, depth]: the locks this process holds.
_HELD: dict[tuple[str, int], list[int]] = {}
_HELD_GUARD = threading.Lock()


class RunBusyError(ValueError):
    """The run directory is live: another process holds its lock (a refusal: nothing was
    written)."""


class RunLock:
    """The exclusive lock on the run directory ``run_path`` (made if missing)."""

    def __init__(self, run_path: Path) -> None:
        run_path.mkdir(parents=True, exist_ok=True)
        self.path = run_path / LOCK
        self._key = (os.path.realpath(self.path), threading.get_ident())

    def acquire(self) -> bool:
        """Take the lock (False where another process or thread holds it)."""
        with _HELD_GUARD:
            if self._key in _HELD:
                _HELD[self._key][1] += 1
                return True
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        deadline = time.monotonic() + _RETRY_S
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    os.close(fd)
                    return False
                time.sleep(_RETRY_EVERY_S)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        with _HELD_GUARD:
            _HELD[self._key] = [fd, 1]
        return True

    def release(self) -> None:
        with _HELD_GUARD:
            held = _HELD[self._key]
            held[1] -= 1
            if held[1]:
                return
            del _HELD[self._key]
        fcntl.flock(held[0], fcntl.LOCK_UN)
        os.close(held[0])

    def holder(self) -> int | None:
        """The pid the lock file names (its holder's, where it is held), if readable."""
        try:
            return int(self.path.read_text(encoding="ascii").strip())
        except (OSError, ValueError):
            return None


def is_locked(run_path: str | os.PathLike) -> bool:
    """Whether a live process holds the lock of the run directory ``run_path``; the lock
    of a killed process is free (the kernel releases it), so a run whose status says
    running but is not locked was killed."""
    path = Path(run_path) / LOCK
    if not path.exists():
        return False
    with open(path, "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(f, fcntl.LOCK_UN)
    return False


@contextlib.contextmanager
def held(run_path: str | os.PathLike, flag: str) -> Iterator[None]:
    """Hold ``run_path``'s lock for the ``with`` block; ``flag`` (``--out``, ``--resume``)
    names the directory in the refusal.

    Raises RunBusyError, naming the pid of the holder, where the run is live in another
    process. A directory this call made and left holding nothing but the lock file (the
    run was refused) is removed again, so that a refusal writes nothing.
    """
    path = Path(run_path)
    made = not path.exists()
    lock = RunLock(path)
    if not lock.acquire():
        pid = lock.holder()
        who = f"process {pid}" if pid else "another process"
        stop = f" (kill {pid} stops it at a safe point)" if pid else ""
        raise RunBusyError(
            f"{flag} {str(path)!r} is live: {who} is training it; wait for it to end, or "
            f"stop it first{stop}"
        )
    try:
        yield
    finally:
        if made:
            with contextlib.suppress(OSError):
                if [p.name for p in path.iterdir()] == [LOCK]:
                    lock.path.unlink()
                    path.rmdir()
        lock.release()
