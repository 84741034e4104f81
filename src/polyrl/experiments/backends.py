"""Where the runs of a sweep execute: a local pool of processes, or a Ray cluster.

Both run each run in a child process of ``python -m polyrl.experiments.worker`` with its
thread counts set, so that a sweep of N workers on N cores does not oversubscribe them:
the local backend keeps one such process per worker alive across its runs
(``worker_pool``), a Ray task starts one per run. Results land in the sweep directory
itself, so on a cluster every node must see that directory at the same path (a shared
filesystem).

A local run's process has a session of its own, so that Ctrl-C in the terminal reaches
the sweep alone; the sweep then passes one SIGINT to each run (``interrupt``), which stops
at a safe point and says interrupted (``polyrl.training.interruption``).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Protocol

from polyrl.checks import require_int_at_least, unknown_name_message
from polyrl.experiments.worker_pool import RunProcess

BACKENDS = ("local", "ray")
RAY_CONNECT_TIMEOUT_S = 10.0
# How long an interrupted sweep waits for its runs to reach a safe point and stop; they
# take at most polyrl.training.interruption.BOUNDARY_WAIT_S and a checkpoint.
INTERRUPT_WAIT_S = 60.0
# The run processes this process started and has not seen end.
_CHILDREN: set[subprocess.Popen] = set()
_CHILDREN_GUARD = threading.Lock()
# The sweep directory's folder of compiled JAX functions, shared by its runs.
COMPILE_CACHE = "compile_cache"


def worker_environment(threads: int, compile_cache: Path | None = None) -> dict[str, str]:
    """The environment of a run's process: BLAS, OpenMP and XLA limited to ``threads``,
    and JAX's persistent compilation cache in ``compile_cache`` where given.

    The runs of a sweep jit the same functions at the same shapes, so each compiles what
    the first one compiled already: the cache lets every later run load it instead, some
    seconds of each run's start (docs/benchmarks.md). Every compile is cached, however
    short (JAX's default skips those under a second, most of ours). A cache the user
    chose (JAX_COMPILATION_CACHE_DIR) is kept.
    """
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = str(threads)
    eigen = "true" if threads > 1 else "false"
    env["XLA_FLAGS"] = (
        f"{env.get('XLA_FLAGS', '')} --xla_cpu_multi_thread_eigen={eigen} "
        f"intra_op_parallelism_threads={threads}"
    ).strip()
    env["TF_CPP_MIN_LOG_LEVEL"] = "2"
    if compile_cache is not None and "JAX_COMPILATION_CACHE_DIR" not in env:
        env["JAX_COMPILATION_CACHE_DIR"] = str(compile_cache)
        env["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = "0"
        env["JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES"] = "0"
    return env


def run_worker(sweep_dir: str, name: str, threads: int) -> int:
    """Run one run in a child process and wait for it; returns the worker's exit code."""
    log = Path(sweep_dir) / "runs" / name / "worker.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "ab") as out:
        proc = subprocess.Popen(
            # The worker dies with this process: it is given our pid to watch.
            [sys.executable, "-m", "polyrl.experiments.worker", sweep_dir, name, str(os.getpid())],
            env=worker_environment(threads, Path(sweep_dir) / COMPILE_CACHE),
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        with _CHILDREN_GUARD:
            _CHILDREN.add(proc)
        try:
            return proc.wait()
        finally:
            with _CHILDREN_GUARD:
                _CHILDREN.discard(proc)


def interrupt_workers(timeout: float = INTERRUPT_WAIT_S) -> None:
    """Send SIGINT to every run process this process started, and wait up to ``timeout``
    seconds for them to stop."""
    with _CHILDREN_GUARD:
        children = list(_CHILDREN)
    for child in children:
        with contextlib.suppress(ProcessLookupError):
            child.send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout
    for child in children:
        with contextlib.suppress(subprocess.TimeoutExpired):
            child.wait(max(deadline - time.monotonic(), 0.0))


class Backend(Protocol):
    def submit(self, name: str) -> cf.Future: ...

    def interrupt(self) -> None:
        """Ask the running runs to stop at a safe point (Ctrl-C or SIGTERM to the sweep)."""

    def shutdown(self) -> None: ...


class LocalBackend:
    """A pool of ``workers`` runs at a time on this machine: one long-lived process per
    worker, which runs one run after another (``worker_pool.RunProcess``), so each run after
    a worker's first pays no process start, import or compilation; a process that dies is
    replaced for the next run."""

    def __init__(self, sweep_dir: Path, workers: int, threads: int) -> None:
        self.sweep_dir = str(sweep_dir)
        self.env = worker_environment(threads, Path(sweep_dir) / COMPILE_CACHE)
        # Threads suffice here: each only hands runs to its process and waits.
        self._pool = cf.ThreadPoolExecutor(max_workers=workers)
        self._mine = threading.local()  # each thread's process
        self._processes: set[RunProcess] = set()
        self._guard = threading.Lock()

    def submit(self, name: str) -> cf.Future:
        return self._pool.submit(self._run, name)

    def _run(self, name: str) -> int:
        process = getattr(self._mine, "process", None)
        if process is None or not process.alive:
            process = self._mine.process = RunProcess(self.sweep_dir, self.env)
            with self._guard:
                self._processes.add(process)
        return process.run(name)

    def interrupt(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)  # start no further run
        with self._guard:
            processes = list(self._processes)
        for process in processes:
            process.interrupt()
        deadline = time.monotonic() + INTERRUPT_WAIT_S
        for process in processes:
            process.wait(max(deadline - time.monotonic(), 0.0))

    def shutdown(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)
        with self._guard:
            processes, self._processes = list(self._processes), set()
        for process in processes:
            process.close()


class RayBackend:
    """The same runs as Ray tasks, on a local Ray instance or the cluster at ``address``."""

    def __init__(self, sweep_dir: Path, address: str | None, threads: int) -> None:
        import ray

        if address and address != "auto":
            check_reachable(address)
        try:
            ray.init(
                address=address,
                include_dashboard=False,
                log_to_driver=False,
                ignore_reinit_error=True,
                configure_logging=False,
            )
        except (ConnectionError, RuntimeError) as err:
            raise ValueError(f"cannot connect to the Ray cluster at {address!r}: {err}") from None
        self._ray = ray
        self._task = ray.remote(num_cpus=threads)(run_worker)
        self.sweep_dir = str(Path(sweep_dir).resolve())
        self.threads = threads

    def submit(self, name: str) -> cf.Future:
        return self._task.remote(self.sweep_dir, name, self.threads).future()

    def interrupt(self) -> None:
        # Nothing to pass on: shutting Ray down ends its workers, whose run processes die
        # with them (die_with_parent); their status still says running, with no lock
        # held, which a rerun reads as interrupted and resumes from the last checkpoint.
        pass

    def shutdown(self) -> None:
        self._ray.shutdown()


def check_reachable(address: str, timeout: float = RAY_CONNECT_TIMEOUT_S) -> None:
    """Refuse, within ``timeout`` seconds, a cluster address nothing answers on."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        raise ValueError(f"--address must be HOST:PORT (or 'auto'), got {address!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as err:
        raise ValueError(
            f"cannot reach the Ray cluster at {address!r} within {timeout:g} s: {err}"
        ) from None


def make_backend(
    name: str, sweep_dir: Path, *, workers: int | None, address: str | None, threads: int
) -> Backend:
    if name not in BACKENDS:
        raise ValueError(unknown_name_message("backend", name, BACKENDS))
    threads = require_int_at_least("threads", threads, 1)
    if name == "local":
        if address:
            raise ValueError("--address is for --backend ray; the local backend needs none")
        n = require_int_at_least("workers", workers or os.cpu_count() or 1, 1)
        return LocalBackend(sweep_dir, n, threads)
    return RayBackend(sweep_dir, address, threads)
