"""How every run lives and ends, whichever library trains it: status.json says running,
then completed, interrupted (SIGINT or SIGTERM) or failed, with the error and traceback.

    lifecycle = RunLifecycle(run_dir)
    with lifecycle.running(env_step=lambda: n, resumes_from=lambda: last_checkpoint):
        ...train, stopping at a safe point once lifecycle.stop.requested...
    lifecycle.completed(env_step=n, last_eval=r, **accounting)

The caller holds the run directory's lock (``polyrl.training.run_lock``) around all of it.
Signals reach ``lifecycle.stop`` for the whole ``with`` block
(``polyrl.training.interruption``); a loop that stops for one raises ``RunInterrupted``.
"""

from __future__ import annotations

import contextlib
import errno
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from polyrl.atomic import WriteError
from polyrl.training.divergence import DivergedError
from polyrl.training.idle import idle_facts
from polyrl.training.interruption import RunInterrupted, StopRequest, stop_on_signals
from polyrl.training.run_dir import RunDirectory


@dataclass(frozen=True)
class RunResult:
    """How a run ended.

    Attributes:
        path: its run directory.
        env_step: env steps it took.
        last_eval: its last mean evaluation return (None where it never evaluated).
        sps: env steps per second over its last interval (None where not measured).
    """

    path: Path
    env_step: int
    last_eval: float | None
    sps: float | None


_STORAGE_FULL = (errno.ENOSPC, errno.EDQUOT)  # no space, or the user's quota spent


class StorageFullError(WriteError):
    """A run stopped because a file did not fit on its disk; ``str()`` is one line saying
    where it stopped and how to go on.

    Every file of a run is written whole or not at all (``polyrl.atomic``), so the run is
    interrupted, not failed: its last checkpoint and the rows it accounts for are intact,
    and it resumes once there is space, as a sweep's rerun resumes it.
    """

    def __init__(
        self,
        cause: OSError,
        run: Path,
        env_step: int,
        resumes_from: Callable[[], int | None] | None,
    ) -> None:
        super().__init__(Path(cause.filename or run), cause)
        self.env_step = env_step
        if resumes_from is None:
            self.then = f"train it again with: polyrl train --force --out {run} ..."
        else:
            at = resumes_from()
            start = "from the start" if at is None else f"from its checkpoint at env step {at}"
            self.then = f"it resumes {start} with: polyrl train --resume {run}"
        self.cause = str(cause) if isinstance(cause, WriteError) else cause.strerror or str(cause)

    def __str__(self) -> str:
        return (
            f"{self.cause}: the disk is full; the run stopped at env step {self.env_step}. "
            f"Once there is space, {self.then}"
        )


class RunLifecycle:
    """The status of one run directory across one process's work on it."""

    def __init__(self, run_dir: RunDirectory) -> None:
        self.run_dir = run_dir
        self.stop = StopRequest()

    @contextlib.contextmanager
    def running(
        self, env_step: Callable[[], int], resumes_from: Callable[[], int | None] | None
    ) -> Iterator[StopRequest]:
        """Status running for the block, signals to ``self.stop``; how the block ends is
        written: interrupted (``resumes_from()`` names the checkpoint a resume starts
        from; None: the run keeps none and starts over), failed (a divergence saying
        where), or left for ``completed``."""
        self.run_dir.write_status("running", env_step=env_step())
        try:
            with stop_on_signals(self.stop):
                yield self.stop
        except RunInterrupted as err:
            err.env_step, err.path = env_step(), self.run_dir.path
            err.resumable = resumes_from is not None
            err.resumes_from = None if err.at_once or resumes_from is None else resumes_from()
            self.run_dir.write_status(
                "interrupted", env_step=err.env_step, signal=err.signal_name, error=str(err)
            )
            raise
        except DivergedError as err:
            self.run_dir.write_failure(err, env_step=env_step(), diverged_at=err.env_step)
            raise
        except BaseException as err:
            if isinstance(err, OSError) and err.errno in _STORAGE_FULL:
                full = StorageFullError(err, self.run_dir.path, env_step(), resumes_from)
                with contextlib.suppress(OSError):  # status.json may not fit either: a run
                    # left "running" without its lock reads as interrupted (run_lock)
                    self.run_dir.write_status(
                        "interrupted", env_step=full.env_step, error=str(full),
                        cause="storage full",
                    )  # fmt: skip
                raise full from err
            self.run_dir.write_failure(err, env_step=env_step())
            raise

    def interrupted_unless_done(self, env_step: int, budget: int) -> None:
        """Raise ``RunInterrupted`` where a signal stopped the run before its budget."""
        if self.stop.requested and env_step < budget:
            raise RunInterrupted(self.stop.signal_name or "SIGINT")

    def completed(self, **status: Any) -> None:
        """Status completed, with what the run reports of itself (its accounting among
        it) and, under ``idle``, what the accounting says it never did
        (``polyrl.training.idle``)."""
        idle = idle_facts(status)
        self.run_dir.write_status("completed", **status, **({"idle": idle} if idle else {}))
