"""The process that runs a sweep's runs.

    python -m polyrl.experiments.worker DIR NAME [PARENT_PID]
    python -m polyrl.experiments.worker --serve DIR PARENT_PID RESULTS_FD

The first form runs one run and exits with its code. The second serves the runs named on
its stdin, one a line, one after another, and writes ``NAME CODE`` to the file descriptor
RESULTS_FD after each: a sweep's worker process stays alive across its runs, so imports
and compiled functions are paid once per worker, not once per run (a function compiled
for one run's shapes serves the next run with the same shapes). Each run still gets its
own lock, seed streams, files, status and signal handling, and its output goes to its own
``runs/NAME/worker.log``. It stops at the end of its input, or after a run a signal
interrupted.

A run takes its lock (so no run ever trains twice at once), then starts from the
manifest's config or resumes from its checkpoint. Whatever it raises is recorded in its
status.json with the traceback, and its code says what happened:

    0  completed        1  failed        3  another process holds the run
    4  interrupted (SIGINT or SIGTERM; its status says so, and a rerun resumes it)

A run stopped by a full disk exits 1, its status interrupted, so a rerun resumes it. A run
asked to stop (``RunDirectory.request_stop``: a tuner pruning a trial) stops at its next
evaluation or checkpoint and exits 0, its status completed with ``stopped`` saying why.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
from pathlib import Path

from polyrl.experiments.store import SweepStore
from polyrl.training.lifecycle import StorageFullError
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

        run_sweep_point(
            store.config(name), path, callback=_stop_when_asked(run_dir), track=store.tracking()
        )
        return EXIT_COMPLETED
    except KeyboardInterrupt:  # the run wrote its status (polyrl.training.interruption)
        return EXIT_INTERRUPTED
    except StorageFullError:  # the run wrote interrupted, so that the next sweep resumes it
        return EXIT_FAILED
    except Exception as err:
        status = run_dir.status() if (path / "status.json").exists() else None
        if not status or status.get("state") != "failed":
            run_dir.write_failure(err)
        return EXIT_FAILED
    finally:
        lock.release()


def _stop_when_asked(run_dir: RunDirectory):
    """The run's callback: at each evaluation and checkpoint, stop the run where a stop
    was asked of it (``RunDirectory.request_stop``); it ends completed, with ``stopped``
    saying why, so that a sweep counts it done."""

    def callback(event: object) -> bool:
        reason = run_dir.stop_requested()
        if reason is None:
            return True
        print(f"stopping: {reason}", flush=True)
        return False

    return callback


def run_logged(sweep_dir: str, name: str) -> int:
    """``run_one``, with this process's stdout and stderr in the run's worker.log."""
    log = Path(sweep_dir) / "runs" / name / "worker.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(log, "ab") as out:
        os.dup2(out.fileno(), 1)
        os.dup2(out.fileno(), 2)
        try:
            return run_one(sweep_dir, name)
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, copy in zip((1, 2), saved, strict=True):
                os.dup2(copy, fd)
                os.close(copy)


def serve(sweep_dir: str, results_fd: int) -> int:
    """Run the runs named on stdin in turn, telling ``results_fd`` each one's code; stop at
    the end of the input or after an interrupted run (the sweep is stopping)."""
    with os.fdopen(results_fd, "w", buffering=1) as results:
        try:
            for line in sys.stdin:
                name = line.strip()
                code = run_logged(sweep_dir, name)
                results.write(f"{name} {code}\n")
                if code == EXIT_INTERRUPTED:
                    return EXIT_INTERRUPTED
        except KeyboardInterrupt:  # between runs: nothing to record
            return EXIT_INTERRUPTED
    return EXIT_COMPLETED


if __name__ == "__main__":
    if sys.argv[1] == "--serve":
        die_with_parent(int(sys.argv[3]))
        sys.exit(serve(sys.argv[2], int(sys.argv[4])))
    if len(sys.argv) > 3:
        die_with_parent(int(sys.argv[3]))
    sys.exit(run_one(sys.argv[1], sys.argv[2]))
