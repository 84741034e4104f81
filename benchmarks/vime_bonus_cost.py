"""What VIME's bonus costs per env step in the plain off-policy loop, at a task's sizes.

The loop (``polyrl.training.vime_bonus``) pays two things: each ``train_every`` block's
IG and normalization (one jitted call, waited for), and every ``model_every`` env steps
``updates_per_batch`` Adam steps of the BNN on the replay buffer. This times both with
VIME's default settings on random transitions of the task's sizes in a buffer of
``--buffer`` rows, compilation left out, and prints µs per env step:

    python benchmarks/vime_bonus_cost.py --task pendulum --block 1
    python benchmarks/vime_bonus_cost.py --task halfcheetah --block 50

Figures hold for the machine and its load at the time; run it on an idle machine.
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np

from polyrl.agents.vime import Pool, VimeParams, jitted_vime

# (obs_dim, action_dim) of the tasks.
TASKS = {"pendulum": (3, 1), "halfcheetah": (17, 6)}


def measure(obs_dim: int, action_dim: int, block: int, rows: int, repeats: int) -> dict:
    """Seconds of one block's bonus and of one BNN training, each the median of
    ``repeats`` timed calls after a first (compiling) one."""
    params = VimeParams()
    vime = jitted_vime(obs_dim, action_dim, params)
    rng = np.random.default_rng(0)
    pool = Pool(
        *(jnp.asarray(rng.standard_normal((rows, d)), jnp.float32)
          for d in (obs_dim, action_dim, obs_dim))
    )  # fmt: skip
    state, queue = vime.init(jax.random.PRNGKey(0)), vime.normalizer()
    block_rows = [np.asarray(a[:block]) for a in pool]

    def train(i: int) -> None:
        nonlocal state
        state, losses = vime.train(state, pool, rows, jax.random.PRNGKey(i))
        np.asarray(losses)

    def bonus(i: int) -> None:
        nonlocal queue
        normalized, queue = vime.normalized_gain(state, queue, *block_rows, jax.random.PRNGKey(i))
        np.asarray(normalized)

    timings = {}
    for name, call, n in (("train", train, max(3, repeats // 20)), ("bonus", bonus, repeats)):
        call(0)  # compiles
        seconds = []
        for i in range(1, n + 1):
            start = time.perf_counter()
            call(i)
            seconds.append(time.perf_counter() - start)
        timings[name] = float(np.median(seconds))
    return {"params": params, **timings}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", choices=sorted(TASKS), default="pendulum")
    parser.add_argument("--block", type=int, default=1, help="the loop's train_every")
    parser.add_argument("--buffer", type=int, default=100_000, help="replay buffer rows")
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    obs_dim, action_dim = TASKS[args.task]
    m = measure(obs_dim, action_dim, args.block, args.buffer, args.repeats)
    p = m["params"]
    ig = m["bonus"] / args.block
    train = m["train"] / p.model_every
    print(
        f"{args.task} (obs {obs_dim}, action {action_dim}), block {args.block}, buffer "
        f"{args.buffer}: IG {m['bonus'] * 1e6:.0f} µs a block ({ig * 1e6:.1f} µs a step); "
        f"BNN training {m['train'] * 1e3:.0f} ms for {p.updates_per_batch} updates every "
        f"{p.model_every} steps ({train * 1e6:.1f} µs a step); total {(ig + train) * 1e6:.1f} "
        "µs per env step"
    )


if __name__ == "__main__":
    main()
