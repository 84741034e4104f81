"""End-to-end DDPG speed on Hopper-v5: polyrl's JAX DDPG against Stable-Baselines3's.

    python benchmarks/learner_speed.py [--steps 3000] [--learning-starts 1000]
        [--batch-sizes 32 256] [--repeats 1] [--chunk 1] [--torch-threads N] [--seed 0]

Both learners train DDPG with Gaussian action noise (sigma 0.1) on Hopper-v5 through
their own training loops, with one gradient update per env step: polyrl's is
``polyrl.train.start_run`` (the plain off-policy loop of ``polyrl train``), SB3's is
``DDPG.learn``. Settings are identical: actor and critic MLPs (400, 300), Adam 1e-3 for
both, tau 0.001, gamma 0.99, a buffer of 10^6, the batch size given, updates from
``--learning-starts`` on. Only the steps after learning starts are timed (before them SB3
acts uniformly at random and polyrl with its untrained actor), polyrl's without its
one-off jit compilation and its one evaluation at the end, as its metrics.csv counts
them. The two run interleaved (SB3, polyrl, SB3, polyrl, ...) so that both see the same
machine load, and the ratio is printed per batch size.

One difference in order, documented in ``polyrl.train.behaviour``: polyrl dispatches a
step's action, then the updates, and steps the env while they run, so an update draws
from the transitions before its step; SB3's may also draw the one just stored. Both act
with an actor that has had the same number of updates.

``--chunk k`` makes both collect k env steps and then run k updates (polyrl's
``train_every=k``, SB3's ``train_freq=k, gradient_steps=k``); polyrl runs the k updates
as one ``lax.scan`` in one jitted call.

It also prints the ceiling on polyrl's update rate: the float32 matmul rate of this
machine (a 1024 x 1024 matmul, measured in the same run) divided by the FLOPs of one
update (from XLA's cost analysis of the compiled update), and polyrl's update rate alone
(updates in a jitted ``lax.scan``, no env) as a fraction of it.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import describe
from polyrl import agents, replay
from polyrl.agents.base import AgentSpec, Batch
from polyrl.train import RunDirectory, start_run
from polyrl.train.config import build_config

PACKAGES = (
    "polyrl", "numpy", "jax", "jaxlib", "flax", "optax", "torch", "stable-baselines3",
    "mujoco", "gymnasium",
)  # fmt: skip


@dataclass(frozen=True)
class Settings:
    """What both DDPGs share; the batch size varies per measurement."""

    env_id: str = "Hopper-v5"
    hidden_sizes: tuple[int, ...] = (400, 300)
    learning_rate: float = 1e-3
    tau: float = 0.001
    gamma: float = 0.99
    buffer_size: int = 1_000_000
    learning_starts: int = 1000
    noise_sigma: float = 0.1
    chunk: int = 1
    seed: int = 0


def ddpg_config(settings: Settings, batch_size: int) -> agents.DDPGConfig:
    """polyrl's DDPG config with the settings both learners share."""
    return agents.config_for(
        "ddpg",
        hidden_sizes=settings.hidden_sizes,
        actor_lr=settings.learning_rate,
        critic_lr=settings.learning_rate,
        tau=settings.tau,
        gamma=settings.gamma,
        batch_size=batch_size,
    )


def polyrl_steps_per_second(settings: Settings, batch_size: int, steps: int) -> float:
    """Env steps per second of polyrl's own training loop (``polyrl.train.start_run``,
    DDPG with Gaussian noise), over the ``steps`` steps after learning starts.

    The figure is the run's own: the env steps of the metrics rows after learning starts
    over their seconds, which leave out jit compilation and the one evaluation at the end.
    """
    config = build_config(
        loop={
            "env": settings.env_id,
            "agent": "ddpg",
            "explorer": "gaussian",
            "seed": settings.seed,
            "steps": settings.learning_starts + steps,
            "buffer_size": settings.buffer_size,
            "learning_starts": settings.learning_starts,
            "updates_per_step": 1,
            "train_every": settings.chunk,
            "eval_every": settings.learning_starts + steps,
            "eval_episodes": 1,
            "log_every": settings.learning_starts,
            "checkpoint_every": settings.learning_starts + steps,
        },
        agent={
            "hidden_sizes": settings.hidden_sizes,
            "actor_lr": settings.learning_rate,
            "critic_lr": settings.learning_rate,
            "tau": settings.tau,
            "gamma": settings.gamma,
            "batch_size": batch_size,
        },
        explorer={"sigma": settings.noise_sigma},
    )
    with tempfile.TemporaryDirectory() as out:
        rows = RunDirectory(start_run(config, out, progress=False).path).read_metrics()
    start, seconds = settings.learning_starts, 0.0
    for row in rows:
        step = int(row["env_step"])
        if step > start:
            seconds += (step - start) / float(row["sps"])
            start = step
    return (start - settings.learning_starts) / seconds


def sb3_steps_per_second(settings: Settings, batch_size: int, steps: int) -> float:
    """Env steps per second of SB3's DDPG over ``steps`` steps after learning starts."""
    from stable_baselines3 import DDPG
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    env = gym.make(settings.env_id)
    n_actions = env.action_space.shape[0]

    class StartClock(BaseCallback):
        """Notes the time when the first post-learning-starts step is taken."""

        start: float = 0.0

        def _on_step(self) -> bool:
            if self.num_timesteps == settings.learning_starts + settings.chunk:
                self.start = time.perf_counter()
            return True

    model = DDPG(
        "MlpPolicy",
        env,
        learning_rate=settings.learning_rate,
        buffer_size=settings.buffer_size,
        learning_starts=settings.learning_starts,
        batch_size=batch_size,
        tau=settings.tau,
        gamma=settings.gamma,
        train_freq=settings.chunk,
        gradient_steps=settings.chunk,
        action_noise=NormalActionNoise(
            np.zeros(n_actions), settings.noise_sigma * np.ones(n_actions)
        ),
        policy_kwargs={"net_arch": list(settings.hidden_sizes)},
        seed=settings.seed,
        device="cpu",
    )
    clock = StartClock()
    timed = max(1, steps // settings.chunk) * settings.chunk
    model.learn(total_timesteps=settings.learning_starts + settings.chunk + timed, callback=clock)
    return timed / (time.perf_counter() - clock.start)


def matmul_gflops(n: int = 1024, repeats: int = 20) -> float:
    """The float32 matmul rate of this machine through XLA, in GFLOP/s (best of a few)."""
    a = jax.random.normal(jax.random.key(0), (n, n), jnp.float32)
    matmul = jax.jit(lambda x: x @ x)
    matmul(a).block_until_ready()
    best = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(repeats):
            out = matmul(a)
        out.block_until_ready()
        best = max(best, 2 * n**3 * repeats / (time.perf_counter() - t0) / 1e9)
    return best


def update_flops_and_rate(settings: Settings, batch_size: int, n_updates: int = 200) -> tuple:
    """(FLOPs of one DDPG update, polyrl updates per second in a jitted scan with no env)."""
    spec = AgentSpec(obs_dim=11, action_dim=3, action_low=(-1.0,) * 3, action_high=(1.0,) * 3)
    learner = agents.get_learner("ddpg")
    config = ddpg_config(settings, batch_size)
    state = learner.init(jax.random.key(0), spec, config)
    rng = np.random.default_rng(0)
    n = 10_000
    block = Batch(
        rng.normal(size=(n, 11)).astype(np.float32),
        rng.uniform(-1, 1, size=(n, 3)).astype(np.float32),
        rng.normal(size=n).astype(np.float32),
        rng.normal(size=(n, 11)).astype(np.float32),
        np.zeros(n, np.float32),
    )
    buffer = replay.add(replay.init(n, 11, 3), block)
    batch = buffer.sample(jax.random.key(1), batch_size)
    cost = jax.jit(learner.update).lower(state, batch).compile().cost_analysis()
    flops = float((cost[0] if isinstance(cost, list) else cost)["flops"])
    state, _ = learner.train(state, buffer, n_updates)
    jax.block_until_ready(state)
    best = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        state, _ = learner.train(state, buffer, n_updates)
        jax.block_until_ready(state)
        best = max(best, n_updates / (time.perf_counter() - t0))
    return flops, best


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="timed env steps per run")
    parser.add_argument("--learning-starts", type=int, default=1000)
    parser.add_argument("--batch-sizes", type=int, nargs="+", default=[32, 256])
    parser.add_argument("--repeats", type=int, default=1, help="interleaved runs of each")
    parser.add_argument("--chunk", type=int, default=1, help="env steps, then as many updates")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--torch-threads",
        type=int,
        default=None,
        help="torch intra-op threads for SB3 (default: torch's own choice, one per core); "
        "on a machine shared with other work, 1 avoids torch's threads waiting on each other",
    )
    args = parser.parse_args(argv)
    settings = Settings(learning_starts=args.learning_starts, chunk=args.chunk, seed=args.seed)

    import torch

    if args.torch_threads is not None:
        torch.set_num_threads(args.torch_threads)
    print(describe(PACKAGES))
    print(f"jax backend: {jax.default_backend()}, torch threads: {torch.get_num_threads()}")
    print(f"settings: {settings}, timed steps: {args.steps}, repeats: {args.repeats}")
    # The machine's rate is the best seen over the run, measured again for each batch
    # size, so that a moment of load from elsewhere does not lower the ceiling.
    gflops = matmul_gflops()
    for batch_size in args.batch_sizes:
        ours, theirs = [], []
        for _ in range(args.repeats):
            theirs.append(sb3_steps_per_second(settings, batch_size, args.steps))
            ours.append(polyrl_steps_per_second(settings, batch_size, args.steps))
        ours_sps, theirs_sps = float(np.median(ours)), float(np.median(theirs))
        flops, update_rate = update_flops_and_rate(settings, batch_size)
        gflops = max(gflops, matmul_gflops())
        ceiling = gflops * 1e9 / flops
        print(
            f"batch {batch_size:>3}: polyrl {ours_sps:7.1f} env steps/s, SB3 {theirs_sps:7.1f}"
            f" -> ratio {ours_sps / theirs_sps:.2f}x  (runs: polyrl "
            f"{', '.join(f'{x:.0f}' for x in ours)}; SB3 {', '.join(f'{x:.0f}' for x in theirs)})"
        )
        print(
            f"           one update {flops / 1e6:.0f} MFLOP; float32 matmul {gflops:.0f} GFLOP/s "
            f"(1024^3, XLA); ceiling {ceiling:.0f} updates/s; "
            f"polyrl updates alone {update_rate:.0f}/s = {update_rate / ceiling:.0%} of ceiling; "
            f"end to end {ours_sps / ceiling:.0%} of ceiling"
        )


if __name__ == "__main__":
    main()
