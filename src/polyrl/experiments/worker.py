"""One run of a sweep, in its own process:
``python -m polyrl.experiments.worker DIR NAME [PARENT_PID]``.

It takes the run's lock (so no run ever trains twice at once), then starts the run from
the manifest's config or resumes it from its checkpoint. Whatever it raises is recorded
in the run's status.json with the traceback, and the exit code says what happened:

    0  completed        1  failed        3  another process holds the run
    4  interrupted (SIGINT or SIGTERM; its status says so, and a rerun resumes it)
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys

from polyrl.experiments.store import SweepStore
from polyrl.training.run_dir import RunDirectory
from polyrl.training.run_lock import RunLock

EXIT_COMPLETED, EXIT_FAILED, EXIT_BUSY, EXIT_INTERRUPTED = 0, 1, 3, 4
PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int) -> None:
    """Ask Linux to kill this process when the sweep process ``parent_pid`` dies.

    Set here, at the start of the child, rather than between fork and exec, where running
    Python in a multithreaded parent can deadlock. If the parent died before this line,
    exit now. Off Linux there is no prctl; the run lock still prevents duplicates there.
    """
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent_pid:
        sys.exit(EXIT_BUSY)


def run_one(sweep_dir: str, name: str) -> int:
    store = SweepStore(sweep_dir)
    path = store.run_path(name)
    lock = RunLock(path)
    if not lock.acquire():
        return EXIT_BUSY
    run_dir = RunDirectory(path)
    try:
        # Imported here: the training stack (JAX) loads only in the process that trains.
        from polyrl.launch import run_sweep_point

        run_sweep_point(store.config(name), path)
        return EXIT_COMPLETED
    except KeyboardInterrupt:  # the run wrote its status (polyrl.training.interruption)
        return EXIT_INTERRUPTED
    except Exception as err:
        status = run_dir.status() if (path / "status.json").exists() else None
        if not status or status.get("state") != "failed":
            run_dir.write_failure(err)
        return EXIT_FAILED
    finally:
        lock.release()


if __name__ == "__main__":
    if len(sys.argv) > 3:
        die_with_parent(int(sys.argv[3]))
    sys.exit(run_one(sys.argv[1], sys.argv[2]))
