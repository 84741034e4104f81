"""How the benchmarks time a call: the best of several rounds, in seconds per call."""

from __future__ import annotations

import time
from collections.abc import Callable

import jax


def best_seconds(
    run: Callable[[], object], calls: int, rounds: int = 3, *, wait_each: bool = False
) -> float:
    """Seconds per call of ``run``, best of ``rounds`` rounds of ``calls`` calls each.

    A round waits for its last result (``block_until_ready``), so JAX's calls pipeline
    as a loop's do; ``wait_each`` waits for every call instead, for the cost of a call
    whose result the caller needs before going on. Compile and warm ``run`` first: every
    call is timed.
    """
    best = float("inf")
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(calls):
            out = run()
            if wait_each:
                jax.block_until_ready(out)
        jax.block_until_ready(out)
        best = min(best, (time.perf_counter() - t0) / calls)
    return best
