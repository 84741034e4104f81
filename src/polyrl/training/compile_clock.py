"""Time spent compiling jitted functions, so that steps per second can leave it out."""

from __future__ import annotations

import threading

import jax.monitoring

# JAX reports each phase of a compilation (tracing, lowering, XLA) as a duration event.
_COMPILE_EVENT_PREFIX = "/jax/core/compile/"
_lock = threading.Lock()
_total = 0.0
_listening = False


def _listener(event: str, duration: float, **_: object) -> None:
    global _total
    if event.startswith(_COMPILE_EVENT_PREFIX):
        with _lock:
            _total += duration


def compile_seconds() -> float:
    """Seconds this process has spent compiling since the first call (which starts the
    count: one process-wide listener, never removed)."""
    global _listening
    with _lock:
        if not _listening:
            jax.monitoring.register_event_duration_secs_listener(_listener)
            _listening = True
        return _total
