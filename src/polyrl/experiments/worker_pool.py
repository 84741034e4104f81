"""Long-lived run processes: each serves the runs it is handed, one after another.

A run's fixed cost (the process's start, its imports, JAX's compilation of the learner's
functions) is paid once per ``RunProcess``, not once per run: the process stays alive and
keeps what it compiled (``polyrl.experiments.worker``, ``--serve``). A process that dies
takes only its current run with it; the next run gets a fresh process.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from pathlib import Path

from polyrl.experiments.worker import EXIT_FAILED

# How long a process that was told to stop may take before it is killed.
_CLOSE_WAIT_S = 10.0


class RunProcess:
    """One worker process of the sweep directory ``sweep_dir`` with ``env`` as its
    environment (threads limited, the compilation cache: ``backends.worker_environment``).

    Its own output (before its first run, between runs) goes to ``SWEEP/workers.log``; each
    run's to that run's ``worker.log``.
    """

    def __init__(self, sweep_dir: str, env: dict[str, str]) -> None:
        read_fd, write_fd = os.pipe()
        with open(Path(sweep_dir) / "workers.log", "ab") as log:
            self._process = subprocess.Popen(
                [sys.executable, "-m", "polyrl.experiments.worker", "--serve", sweep_dir,
                 str(os.getpid()), str(write_fd)],
                env=env, stdin=subprocess.PIPE, stdout=log, stderr=subprocess.STDOUT,
                pass_fds=(write_fd,), start_new_session=True,
            )  # fmt: skip
        os.close(write_fd)  # the child's end: the parent keeps only its reading end
        self._results = os.fdopen(read_fd, "r")

    @property
    def alive(self) -> bool:
        return self._process.poll() is None

    def run(self, name: str) -> int:
        """Run ``name`` in this process and wait for it; the worker's exit code for it
        (``polyrl.experiments.worker``), or the process's own where it died on the way."""
        try:
            assert self._process.stdin is not None
            self._process.stdin.write(f"{name}\n".encode())
            self._process.stdin.flush()
        except (BrokenPipeError, OSError):
            return self._ended()
        line = self._results.readline()
        if not line:  # the process ended without answering: it crashed, or was killed
            return self._ended()
        return int(line.rsplit(" ", 1)[1])

    def interrupt(self) -> None:
        """SIGINT to the process: its run stops at a safe point, then the process ends."""
        with contextlib.suppress(ProcessLookupError):
            self._process.send_signal(signal.SIGINT)

    def wait(self, timeout: float) -> None:
        """Wait up to ``timeout`` seconds for the process to end."""
        with contextlib.suppress(subprocess.TimeoutExpired):
            self._process.wait(timeout)

    def close(self) -> None:
        """End the process once its current run is over: no more input; killed if it does
        not end within ``_CLOSE_WAIT_S``."""
        with contextlib.suppress(OSError):
            assert self._process.stdin is not None
            self._process.stdin.close()
        try:
            self._process.wait(_CLOSE_WAIT_S)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.wait()
        self._results.close()

    def _ended(self) -> int:
        code = self._process.wait()
        return code if code not in (0, None) else EXIT_FAILED
