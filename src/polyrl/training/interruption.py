"""SIGINT and SIGTERM stop a run at a safe point, and its status says ``interrupted``.

The first signal asks the run to stop. It trains on to the training env's next
checkpointable point (an episode's end in the plain loop, a cycle's end in Algorithm 1)
if one comes within ``BOUNDARY_WAIT_S`` seconds, checkpoints there and stops; otherwise
it stops after the env step it is in, and its last checkpoint is the one it resumes
from. Either way ``--resume`` (or a sweep's rerun) continues it exactly as if it had
never stopped: checkpoints are taken only where no simulator state needs saving
(``polyrl.training.checkpoint``), so a checkpoint in the middle of an episode would change
the run. A second signal stops it at once, from its last checkpoint as well.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

# Long enough for a MuJoCo episode of 1000 steps at a few hundred steps/s; shorter than
# the grace period a cluster's scheduler gives between SIGTERM and SIGKILL (30 s or more).
BOUNDARY_WAIT_S = 10.0
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class RunInterrupted(KeyboardInterrupt):
    """A run stopped by ``signal_name``; ``str()`` is the one line the command line prints.

    A KeyboardInterrupt, so that code catching Exception lets it through as it does Ctrl-C.
    ``exit_code`` is the shell's for a process ended by that signal (128 + its number).
    """

    def __init__(self, signal_name: str, *, at_once: bool = False) -> None:
        super().__init__(signal_name)
        self.signal_name = signal_name
        self.exit_code = 128 + int(signal.Signals[signal_name])
        self.at_once = at_once  # a second signal: stopped wherever the run was
        self.env_step: int | None = None  # filled in by the run, with the fields below
        self.resumes_from: int | None = None
        self.resumable = True  # False: the run keeps no checkpoint and starts over
        self.path: Path | None = None

    def __str__(self) -> str:
        text = f"interrupted by {self.signal_name}"
        if self.env_step is None:
            return text
        text += f" at env step {self.env_step}"
        if not self.resumable:
            return text + f"; it keeps no checkpoint: train it again with --force --out {self.path}"
        if self.env_step == 0:  # stopped as it started: nothing to keep, nothing lost
            return (
                text + f" (before its first step); start it with: polyrl train --resume {self.path}"
            )
        if self.resumes_from == self.env_step:
            text += ", checkpointed there"
        elif self.resumes_from is not None:
            text += f"; it resumes from its checkpoint at env step {self.resumes_from}"
        else:
            text += "; it resumes from its last checkpoint"
        return text + f"; continue it with: polyrl train --resume {self.path}"


@dataclass
class StopRequest:
    """Whether a signal asked the run to stop, and until when it may look for a safe point.

    Attributes:
        signal_name: the signal that asked (``SIGINT``, ``SIGTERM``), or None.
        deadline: ``time.monotonic()`` after which the run stops without a checkpoint.
        checkpointed: the run checkpointed at a safe point after the request.
    """

    signal_name: str | None = None
    deadline: float = 0.0
    checkpointed: bool = False

    @property
    def requested(self) -> bool:
        return self.signal_name is not None

    def stop_now(self) -> bool:
        """Whether the loop must take no further env step."""
        return self.requested and (self.checkpointed or time.monotonic() >= self.deadline)

    def ask(self, signum: int) -> None:
        """The signal handler's work: the first signal asks, a second stops at once."""
        name = signal.Signals(signum).name
        if self.requested:
            raise RunInterrupted(name, at_once=True)
        self.signal_name = name
        self.deadline = time.monotonic() + BOUNDARY_WAIT_S


# Signals that came while a run was starting (``signals_held``), for its loop to take.
_HELD = StopRequest()
_holding = False  # whether a signals_held block is open (blocks nest: the outer one holds)


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM are recorded, not raised, for the ``with`` block: a run's start
    (its first files, its envs, compilation) is not cut at an arbitrary line, where a
    KeyboardInterrupt may be lost (one raised in a garbage-collection callback is printed
    and dropped) or leave status.json saying running. The run's loop takes a recorded
    signal over when its own handlers are set (``stop_on_signals``) and stops at once,
    status interrupted (one that comes after the loop, while the run's last files are
    written, is dropped: the run has completed). A second signal raises at once, as in a
    run. Blocks nest: the outermost holds (``polyrl train`` holds from its first line,
    ``polyrl.launch`` from a run's). Outside the main thread, where Python sets no
    handlers, the block runs as it is."""
    global _holding
    if _holding or threading.current_thread() is not threading.main_thread():
        yield  # held already by an outer block (the command's), or not settable here
        return
    _holding = True
    try:
        with _signals_to(_HELD):
            yield
    finally:
        _holding = False
        _HELD.signal_name = None


@contextlib.contextmanager
def stop_on_signals(request: StopRequest) -> Iterator[None]:
    """SIGINT and SIGTERM go to ``request`` during the ``with`` block; the handlers from
    before come back after it. A signal ``signals_held`` recorded is taken over: the run
    stops at once. Python lets only the main thread set handlers, so a run in another
    thread leaves them as they are."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _HELD.requested:
        request.signal_name, request.deadline = _HELD.signal_name, time.monotonic()
        _HELD.signal_name = None
    with _signals_to(request):
        yield


@contextlib.contextmanager
def _signals_to(request: StopRequest) -> Iterator[None]:
    """SIGINT and SIGTERM call ``request.ask`` during the block (main thread only); the
    handlers from before come back after it."""
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    for s in SIGNALS:
        signal.signal(s, lambda signum, _frame: request.ask(signum))
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
