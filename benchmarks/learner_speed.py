"""End-to-end DDPG speed on Hopper-v5: polyrl's JAX DDPG against Stable-Baselines3's.

    python benchmarks/learner_speed.py [--steps 3000] [--learning-starts 1000]
        [--batch-sizes 32 256] [--repeats 1] [--chunk 1] [--torch-threads N] [--seed 0]

Both learners run the same off-policy loop with one gradient update per env step: act
with the actor plus Gaussian noise (sigma 0.1), step Hopper-v5, store the transition,
update on a minibatch, after ``--learning-starts`` uniformly random steps. Settings are
identical: actor and critic MLPs (400, 300), Adam 1e-3 for both, tau 0.001, gamma 0.99,
a buffer of 10^6, the batch size given. Only the steps after learning starts are timed,
and for polyrl after its one-off jit compilation. polyrl makes two jitted calls per env
step: ``replay.add``, then ``train`` and ``act`` fused into one, whose action is the one
device-to-host transfer; minibatches are drawn inside jit. The two run interleaved (SB3, polyrl,
SB3, polyrl, ...) so that both see the same machine load, and the ratio is printed per
batch size.

``--chunk k`` makes both loops collect k env steps with the current actor and then run k
updates (SB3: ``train_freq=k, gradient_steps=k``); polyrl then runs the k updates as one
``lax.scan`` in one jitted call. With the default k = 1 every action comes from the actor
updated on the step before, in both.

It also prints the ceiling on polyrl's update rate: the float32 matmul rate of this
machine (a 1024 x 1024 matmul, measured in the same run) divided by the FLOPs of one
update (from XLA's cost analysis of the compiled update), and polyrl's update rate alone
(updates in a jitted ``lax.scan``, no env) as a fraction of it.
"""

from __future__ import annotations

import argparse
import sys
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
    """Env steps per second of polyrl's DDPG loop, over ``steps`` steps after learning starts."""
    env = gym.make(settings.env_id)
    spec = AgentSpec.from_spaces(env.observation_space, env.action_space)
    learner = agents.get_learner("ddpg")
    config = ddpg_config(settings, batch_size)
    state = learner.init(jax.random.key(settings.seed), spec, config)
    buffer = replay.init(settings.buffer_size, spec.obs_dim, spec.action_dim)
    k = settings.chunk

    # The pipelined schedule: each chunk's k updates are dispatched before its k env
    # steps and run on the device while the host steps the env. The updates of chunk c
    # therefore draw from the transitions of the chunks before c, the one difference
    # from SB3, whose updates may also draw the k transitions just collected; the
    # actions of chunk c come from the actor after all earlier chunks' updates, as in
    # SB3. With k = 1 the action is dispatched before the update that takes over the
    # state's buffers; with k > 1 the chunk keeps acting with that state, so it is not
    # donated.
    act = jax.jit(lambda state, obs: learner.act(state, obs[None])[0])
    train = jax.jit(learner.train, static_argnums=2, donate_argnums=(0,) if k == 1 else ())
    rng = np.random.default_rng(settings.seed)
    low, high = env.action_space.low, env.action_space.high
    obs, _ = env.reset(seed=settings.seed)
    obs = obs.astype(np.float32)
    block = _HostBlock(k, spec.obs_dim, spec.action_dim)

    def env_step(action: np.ndarray) -> None:
        nonlocal obs
        next_obs, reward, terminated, truncated, _ = env.step(action)
        block.put(obs, action, reward, next_obs, terminated)
        obs = next_obs.astype(np.float32)
        if terminated or truncated:
            obs, _ = env.reset()
            obs = obs.astype(np.float32)

    random_block = _HostBlock(settings.learning_starts, spec.obs_dim, spec.action_dim)
    block, random_block = random_block, block
    for _ in range(settings.learning_starts):
        env_step(rng.uniform(low, high).astype(np.float32))
    block, random_block = random_block, block
    buffer = replay.add(buffer, random_block.batch())

    # The first chunk compiles act, train and add; it is not timed.
    timed_chunks = max(1, steps // k)
    pending = None
    t0 = 0.0
    for chunk in range(timed_chunks + 1):
        if chunk == 1:
            t0 = time.perf_counter()
        actor = state
        action = act(actor, obs)
        if pending is not None:
            buffer = replay.add(buffer, pending)
        state, metrics = train(state, buffer, k)
        for i in range(k):
            if i:
                action = act(actor, obs)
            noisy = np.clip(
                np.asarray(action) + settings.noise_sigma * rng.standard_normal(len(low)),
                low,
                high,
            )
            env_step(noisy.astype(np.float32))
        pending = block.batch()
    jax.block_until_ready(state)
    elapsed = time.perf_counter() - t0
    assert np.isfinite(float(metrics["critic_loss"])), "polyrl DDPG diverged"
    return timed_chunks * k / elapsed


class _HostBlock:
    """A host-side block of transitions, filled one env step at a time."""

    def __init__(self, n: int, obs_dim: int, action_dim: int) -> None:
        self.n, self.i = n, 0
        self.obs = np.zeros((n, obs_dim), np.float32)
        self.action = np.zeros((n, action_dim), np.float32)
        self.reward = np.zeros(n, np.float32)
        self.next_obs = np.zeros((n, obs_dim), np.float32)
        self.terminated = np.zeros(n, np.float32)

    def put(self, obs, action, reward, next_obs, terminated) -> None:
        i = self.i % self.n
        self.obs[i], self.action[i], self.reward[i] = obs, action, reward
        self.next_obs[i], self.terminated[i] = next_obs, float(terminated)
        self.i += 1

    def batch(self) -> Batch:
        """The block's transitions as a Batch of copies (the arrays are refilled)."""
        arrays = (self.obs, self.action, self.reward, self.next_obs, self.terminated)
        return Batch(*(x.copy() for x in arrays))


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
