"""What VIME's bonus costs, against the env step it is paid on.

    python benchmarks/vime_cost.py [--env HalfCheetah-v5] [--repeats 3]

At the env's sizes (HalfCheetah-v5: 17-float states, 6-float actions) and VIME's declared
defaults (``polyrl.explore.vime.VimeParams``: one hidden layer of 32, minibatches of 10,
500 Adam steps per batch), it times, each call waited for, the best of ``--repeats``:

- the information gain per transition, second-order form and exact form, for a batch of
  50 transitions (a plain-loop block) and of 2,048 (one TRPO rollout of SB3's);
- one BNN update (an Adam step on a minibatch's ELBO), from a 500-step training call;
- the median normalizer, once per batch;
- and, in the same script, the env's own step with random actions.

It prints µs per transition or per update and each as a multiple of one env step. A run's
cost per env step from VIME is the IG per transition plus the BNN's updates per env step
times the cost of one: with TRPO (``polyrl.integrations.sb3_vime``) ``updates_per_batch``
per rollout; in polyrl's plain loop (``polyrl.training.vime_bonus``) the IG of each
``train_every`` block and ``updates_per_batch`` every ``model_every`` env steps.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import describe
from _timing import best_seconds
from polyrl.agents.vime import Pool, make_vime
from polyrl.explore.vime import VimeParams

POOL_ROWS = 10_000  # transitions in the pool the BNN trains on
BATCHES = (50, 2048)


def env_step_seconds(env_id: str, steps: int, repeats: int) -> tuple[float, int, int]:
    """Seconds per ``env.step`` with uniform random actions drawn beforehand (the env's own
    cost: ``experiments.estimate.env_step_seconds`` samples each action in the timed loop,
    which added 30-100% to HalfCheetah's step when measured); the state and action sizes."""
    env = gym.make(env_id)
    env.reset(seed=0)
    obs_dim = int(np.prod(env.observation_space.shape))
    action_dim = int(np.prod(env.action_space.shape))
    actions = np.random.default_rng(0).uniform(
        env.action_space.low, env.action_space.high, size=(steps, action_dim)
    )
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        best = min(best, (time.perf_counter() - t0) / steps)
    env.close()
    return best, obs_dim, action_dim


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--env", default="HalfCheetah-v5", help="the task whose sizes are used")
    p.add_argument("--repeats", type=int, default=3, help="timings; the best is kept")
    args = p.parse_args()
    print(describe(("polyrl", "numpy", "jax", "gymnasium", "mujoco")))

    env_seconds, obs_dim, action_dim = env_step_seconds(args.env, 2000, args.repeats)
    params = VimeParams()
    vime = make_vime(obs_dim, action_dim, params)
    rng = np.random.default_rng(0)

    def rows(n: int, dim: int) -> jax.Array:
        return jnp.asarray(rng.normal(size=(n, dim)), jnp.float32)

    pool = Pool(rows(POOL_ROWS, obs_dim), rows(POOL_ROWS, action_dim), rows(POOL_ROWS, obs_dim))
    key = jax.random.key(0)
    state, _ = vime.train(vime.init(key), pool, POOL_ROWS, key)
    print(
        f"\n{args.env}: states {obs_dim}, actions {action_dim}; env.step "
        f"{env_seconds * 1e6:.0f} µs; BNN {params.hidden_sizes}, minibatch "
        f"{params.minibatch_size}, {params.updates_per_batch} updates per batch\n"
    )
    print("| what | µs | per env step |")
    print("|---|---|---|")

    def timed(fn: Callable[[], object], calls: int) -> float:
        # Compiled and warm first; each call waited for, as the loops wait for theirs.
        jax.block_until_ready(fn())
        return best_seconds(fn, calls, args.repeats, wait_each=True)

    def line(what: str, seconds: float) -> None:
        print(f"| {what} | {seconds * 1e6:.1f} | {seconds / env_seconds:.3f}x |")

    second_order: dict[int, float] = {}  # batch size -> seconds per transition
    for n in BATCHES:
        batch = (rows(n, obs_dim), rows(n, action_dim), rows(n, obs_dim))
        for form, fn in (("second-order", vime.second_order), ("exact", vime.exact)):
            seconds = timed(lambda fn=fn, batch=batch: fn(state, *batch, key), 20)
            line(f"IG, {form}, per transition of a batch of {n}", seconds / n)
            if form == "second-order":
                second_order[n] = seconds / n
    train_seconds = timed(lambda: vime.train(state, pool, POOL_ROWS, key), 5)
    line("one BNN update (of a 500-update call)", train_seconds / params.updates_per_batch)
    queue = vime.normalizer()
    ig = jnp.abs(rows(2048, 1)[:, 0])
    line(
        "the normalizer, per batch",
        timed(lambda: vime.normalize(queue, ig), 200),
    )
    # With TRPO: each rollout of 2,048 transitions, their IG, then one training call.
    line(
        "VIME per env step with TRPO (IG of each 2,048-step rollout, a training call after it)",
        second_order[2048] + train_seconds / 2048,
    )
    # In the plain loop: each block of 50 (the fast preset's train_every), and a training
    # call every model_every env steps.
    line(
        f"VIME per env step in the plain loop (IG of each 50-step block, a training call "
        f"every {params.model_every:,} steps)",
        second_order[50] + train_seconds / params.model_every,
    )


if __name__ == "__main__":
    main()
