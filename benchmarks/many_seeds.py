"""Many seeds in one process: would training S seeds of a run together, their updates and
their actions vmapped over the seeds, beat S runs one after another?

    python benchmarks/many_seeds.py [--env Hopper-v5] [--seeds 5] [--steps 6000] [--repeats 2]

Both sides train DDPG with Gaussian noise on the suites' small-budget settings (the fast
preset, networks (64, 64) and batch 64, or --hidden 32 --batch 32), one thread:

- **one seed at a time**: polyrl's own run (``polyrl.launch.start_run``), S of them in
  this process after a warm-up run, so that none pays compilation; its steady-state env
  steps per second come from each run's ``sps`` column after learning starts;
- **S seeds together**: a prototype loop of this script, built from polyrl's own pieces
  (the learner's ``train`` and ``explore``, ``replay.add``), with the S learner states and
  replay buffers stacked and each call vmapped over the seeds: one policy call per step
  for the S envs, stepped one after another, and every ``train_every`` steps one add and
  one training call for all S. It leaves out what a run does besides (evaluation,
  logging, checkpoints), so its figure is an upper bound of what such a mode could give.

The prototype also runs with one seed, so that what vmapping itself gives (S seeds against
one in the same lean loop) is told apart from what the lean loop gives (one seed in it
against polyrl's whole run). The ratios are env steps per second over all seeds. polyrl
builds such a mode only if it pays at least 1.3x on the suites' settings
(docs/benchmarks.md says what was measured).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import jax
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import describe
from polyrl import replay
from polyrl.agents import AgentSpec, Batch, get_learner
from polyrl.envs.making import make_env
from polyrl.launch import start_run
from polyrl.settings import get_preset, resolve_config
from polyrl.training import RunDirectory


def one_at_a_time_sps(config, seeds: int) -> list[float]:
    """Steady-state env steps/s of each of ``seeds`` runs of ``config`` (seeds 0..)."""
    rates = []
    with tempfile.TemporaryDirectory() as out:
        for seed in range(-1, seeds):  # seed -1: the warm-up run that compiles
            run = config if seed < 0 else _with_seed(config, seed)
            path = Path(out) / f"run{seed + 1}"
            rows = RunDirectory(start_run(run, path, progress=False).path).read_metrics()
            after = [r for r in rows if int(r["env_step"]) > config.loop.learning_starts + 1000]
            if seed >= 0:
                rates.append(statistics.median(float(r["sps"]) for r in after))
    return rates


def _with_seed(config, seed: int):
    from dataclasses import replace

    return replace(config, loop=replace(config.loop, seed=seed))


def together_sps(config, seeds: int) -> float:
    """Env steps/s over all ``seeds`` of the prototype that trains them together, after
    learning starts and compilation."""
    loop, learner = config.loop, get_learner(config.loop.agent)
    envs = [make_env(loop.env) for _ in range(seeds)]
    spec = AgentSpec.from_spaces(envs[0].observation_space, envs[0].action_space)
    states = [learner.init(jax.random.key(s), spec, config.agent) for s in range(seeds)]
    states = jax.tree.map(lambda *x: jax.numpy.stack(x), *states)
    one = replay.init(loop.buffer_size, spec.obs_dim, spec.action_dim)
    buffers = jax.tree.map(lambda x: np.stack([x] * seeds), one)
    act = jax.jit(jax.vmap(lambda s, o: learner.explore(s, o[None], None)[0]))
    add = jax.jit(jax.vmap(replay.add))
    train = jax.jit(jax.vmap(lambda s, b: learner.train(s, b, loop.train_every)))
    rng = np.random.default_rng(0)
    obs = np.stack([env.reset(seed=i)[0] for i, env in enumerate(envs)]).astype(np.float32)
    k, dim = loop.train_every, spec.action_dim
    block = {
        "obs": np.zeros((seeds, k, spec.obs_dim), np.float32),
        "action": np.zeros((seeds, k, dim), np.float32),
        "reward": np.zeros((seeds, k), np.float32),
        "next_obs": np.zeros((seeds, k, spec.obs_dim), np.float32),
        "terminated": np.zeros((seeds, k), np.float32),
    }
    sigma = config.explorer.sigma * (np.asarray(spec.action_high) - spec.action_low) / 2
    timed_from, started, steps = loop.learning_starts + 1000, None, 0
    for step in range(loop.steps):
        actions = np.asarray(act(states, obs), dtype=np.float64)
        actions = np.clip(actions + rng.normal(size=actions.shape) * sigma, -1.0, 1.0)
        for i, env in enumerate(envs):
            next_obs, reward, terminated, truncated, _ = env.step(actions[i])
            t = step % k
            block["obs"][i, t], block["action"][i, t] = obs[i], actions[i]
            block["reward"][i, t], block["next_obs"][i, t] = reward, next_obs
            block["terminated"][i, t] = float(terminated)
            obs[i] = env.reset()[0] if terminated or truncated else next_obs
        if (step + 1) % k == 0:
            buffers = add(buffers, Batch(**block))
            if step + 1 > loop.learning_starts:
                states, _ = train(states, buffers)
        if step + 1 == timed_from:
            jax.block_until_ready(states)
            started = time.perf_counter()
        elif step + 1 > timed_from:
            steps += seeds
    jax.block_until_ready(states)
    for env in envs:
        env.close()
    return steps / (time.perf_counter() - started)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="Hopper-v5")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--hidden", type=int, default=64)
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args(argv)
    loop = {
        "env": args.env, "agent": "ddpg", "explorer": "gaussian", "steps": args.steps,
        "eval_every": 10**9, "eval_episodes": 1, "checkpoint_every": 10**9, "log_every": 500,
    }  # fmt: skip
    agent = {"hidden_sizes": (args.hidden, args.hidden), "batch_size": args.batch}
    config = resolve_config(get_preset("fast"), {"loop": loop, "agent": agent})
    print(describe(("polyrl", "jax", "jaxlib", "mujoco", "gymnasium", "numpy")))
    print(
        f"{args.env}, DDPG + Gaussian noise, networks ({args.hidden}, {args.hidden}), batch "
        f"{args.batch}, train_every {config.loop.train_every}, {args.seeds} seeds, one "
        "thread; env steps per second after learning starts\n",
        flush=True,
    )
    together_sps(config, args.seeds)  # compiles the vmapped calls
    together_sps(config, 1)
    for repeat in range(args.repeats):
        alone = statistics.median(one_at_a_time_sps(config, args.seeds))
        lean = together_sps(config, 1)
        joint = together_sps(config, args.seeds)
        print(
            f"repeat {repeat + 1}: polyrl one seed at a time {alone:.0f} env steps/s; the "
            f"prototype with one seed {lean:.0f}, with {args.seeds} together {joint:.0f} (all "
            f"seeds): {joint / alone:.2f}x polyrl's, {joint / lean:.2f}x one seed in it",
            flush=True,
        )


if __name__ == "__main__":
    main()
