"""End-to-end learner speed on Hopper-v5: polyrl's JAX learners against Stable-Baselines3
(PyTorch) and SBX (SB3's JAX version, package ``sbx-rl``).

    python benchmarks/learner_speed.py [--cases ddpg-b32 ddpg-b256 td3-b256 sac-b256]
        [--steps 3000] [--learning-starts 1000] [--repeats 3] [--chunk 1]
        [--libraries polyrl sb3 sbx] [--torch-threads N] [--seed 0] [--breakdown]
        [--out results.csv]

Each case is one learner at one batch size, trained by each library through its own
training loop: polyrl's ``polyrl.launch.start_run`` (the plain off-policy loop of ``polyrl
train``), SB3's and SBX's ``learn``. The settings are identical across the three libraries
and printed first: Hopper-v5, the case's networks (actor and critic MLPs), one Adam
learning rate for every optimiser, tau, gamma 0.99, the batch size, a buffer of 10^6,
updates from ``--learning-starts`` on, one update per env step (``train_every`` 1; SB3's
and SBX's ``train_freq`` 1, ``gradient_steps`` 1), device cpu. DDPG and TD3 act with
Gaussian action noise of sigma 0.1 (polyrl's ``gaussian`` explorer, SB3's
``NormalActionNoise``); SAC acts with samples of its own policy and no added noise in all
three. TD3's and SAC's own settings are the defaults, the same in the three libraries
(TD3: policy delay 2, target noise 0.2 clipped at 0.5; SAC: automatic entropy
coefficient from 1.0 towards -action_dim).

The cases: DDPG at batch 32 and 256 with (400, 300) networks, TD3 and SAC at batch 256
with (256, 256). Targets (reported, not asserted): DDPG b32 >= 3x SB3 and >= 2x SBX;
DDPG b256 >= 1.8x SB3 and >= 1.5x SBX; TD3 and SAC b256 >= 1.5x SBX.

Steps per second, the same definition for the three: the env steps after learning
starts (steps ``learning_starts + 1`` to the end) over their wall time, less the time JAX
spent compiling in it (``polyrl.training.compile_clock``, which counts JAX's compile events in
this process; zero for SB3's PyTorch), and with no evaluation in it. polyrl's figure is
its own: the rows of its metrics.csv after learning starts, which leave out compilation
and its one evaluation at the end by that clock. SB3's and SBX's: a callback notes the
clock and the compile count when step ``learning_starts`` is done, and ``learn`` returning
ends the window. SBX compiles its update at its first call and TD3's again for the other
parity of its policy delay, both inside the window, so both are subtracted. For each case
the three run interleaved (SB3, SBX, polyrl, SB3, SBX, polyrl, ...) so that they see the
same machine load; the table gives every repeat, the medians and the ratios.

One difference in order, documented in ``polyrl.training.session``: polyrl dispatches a
step's action, then the updates, and steps the env while they run, so an update draws
from the transitions before its step; SB3's and SBX's may also draw the one just stored.
All act with an actor that has had the same number of updates.

``--chunk k`` makes all collect k env steps and then run k updates (polyrl's
``train_every=k``, SB3's and SBX's ``train_freq=k, gradient_steps=k``); polyrl runs the k
updates as one ``lax.scan`` in one jitted call, SBX as a ``fori_loop`` in one call.

``--breakdown`` shows where polyrl's time goes, measured in this run for each case (it is
shown without the option for the cases that miss a target): the update's device time
(the learner's ``train`` jitted as the loop jits it, on a filled buffer, many calls timed
with ``block_until_ready``) with 16 updates in one call and with 1, whose difference is the
cost of a call of its own; the behaviour action (one jitted call and its transfer to the
host); the env step alone with a fixed action; one evaluation episode (left out of steps
per second); and the ceiling on the update rate: the float32 matmul rate of this machine
(a 1024 x 1024 matmul through XLA) over the FLOPs of one update (XLA's cost analysis).
"""

from __future__ import annotations

import argparse
import csv
import io
import statistics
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
from _peers import LIBRARIES, LIBRARY_LABELS, PACKAGES
from _timing import best_seconds
from polyrl import agents, atomic, replay
from polyrl.agents.base import AgentSpec, Batch
from polyrl.checks import unknown_name_message
from polyrl.launch import start_run
from polyrl.settings.train_config import build_config
from polyrl.training import RunDirectory
from polyrl.training.compile_clock import compile_seconds
from polyrl.training.evaluation import Evaluator


@dataclass(frozen=True)
class Shared:
    """The settings every case and every library shares."""

    env_id: str = "Hopper-v5"
    gamma: float = 0.99
    buffer_size: int = 1_000_000
    learning_starts: int = 1000
    chunk: int = 1  # env steps per block, and updates per block (one update per step)
    seed: int = 0
    device: str = "cpu"


@dataclass(frozen=True)
class Case:
    """One learner at one batch size, with its networks, rates and targets."""

    learner: str  # ddpg, td3 or sac: the class name in SB3 and SBX, upper-cased
    batch_size: int
    hidden_sizes: tuple[int, ...]  # actor and critic
    learning_rate: float  # Adam, every optimiser (actor, critic, SAC's entropy coefficient)
    tau: float
    noise_sigma: float  # Gaussian action noise in action units; 0: the policy's own samples
    target_sb3: float | None  # polyrl / SB3 steps per second to reach, if any
    target_sbx: float | None

    @property
    def name(self) -> str:
        return f"{self.learner}-b{self.batch_size}"


CASES = {
    case.name: case
    for case in (
        Case("ddpg", 32, (400, 300), 1e-3, 0.001, 0.1, 3.0, 2.0),
        Case("ddpg", 256, (400, 300), 1e-3, 0.001, 0.1, 1.8, 1.5),
        Case("td3", 256, (256, 256), 3e-4, 0.005, 0.1, None, 1.5),
        Case("sac", 256, (256, 256), 3e-4, 0.005, 0.0, None, 1.5),
    )
}


def agent_settings(case: Case, shared: Shared) -> dict:
    """polyrl's learner config fields for ``case``."""
    rates = {"actor_lr": case.learning_rate, "critic_lr": case.learning_rate}
    if case.learner == "sac":
        rates["alpha_lr"] = case.learning_rate
    return {
        "hidden_sizes": case.hidden_sizes,
        "tau": case.tau,
        "gamma": shared.gamma,
        "batch_size": case.batch_size,
        **rates,
    }


def polyrl_steps_per_second(case: Case, shared: Shared, steps: int) -> float:
    """Env steps per second of polyrl's own training loop (``polyrl.launch.start_run``) over
    the ``steps`` steps after learning starts, from the run's metrics.csv (compilation and
    the one evaluation at the end left out)."""
    total = shared.learning_starts + steps
    explorer = "gaussian" if case.noise_sigma > 0 else "none"
    config = build_config(
        loop={
            "env": shared.env_id,
            "agent": case.learner,
            "explorer": explorer,
            "seed": shared.seed,
            "steps": total,
            "buffer_size": shared.buffer_size,
            "learning_starts": shared.learning_starts,
            "updates_per_step": 1,
            "train_every": shared.chunk,
            "eval_every": total,
            "eval_episodes": 1,
            "log_every": shared.learning_starts,
            "checkpoint_every": total,
        },
        agent=agent_settings(case, shared),
        explorer={"sigma": case.noise_sigma} if explorer == "gaussian" else {},
    )
    with tempfile.TemporaryDirectory() as out:
        rows = RunDirectory(start_run(config, out, progress=False).path).read_metrics()
    start, seconds = shared.learning_starts, 0.0
    for row in rows:
        step = int(row["env_step"])
        if step > start:
            seconds += (step - start) / float(row["sps"])
            start = step
    return (start - shared.learning_starts) / seconds


def baseline_steps_per_second(library: str, case: Case, shared: Shared, steps: int) -> float:
    """Env steps per second of SB3's (``library`` "sb3") or SBX's ("sbx") ``learn`` over
    the ``steps`` steps after learning starts, less JAX compile time in them."""
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    if library == "sb3":
        import stable_baselines3 as module
    else:
        import sbx as module
    algorithm = getattr(module, case.learner.upper())

    env = gym.make(shared.env_id)
    n_actions = env.action_space.shape[0]
    kwargs = {}
    if library == "sbx":
        # SBX's critic has a rate of its own (DDPG's default is 1e-3); SB3 has one for all.
        kwargs["qf_learning_rate"] = case.learning_rate
    if case.noise_sigma > 0:
        kwargs["action_noise"] = NormalActionNoise(
            np.zeros(n_actions), case.noise_sigma * np.ones(n_actions)
        )

    class StartClock(BaseCallback):
        """Notes the clock and the compile count once step ``learning_starts`` is done."""

        start: tuple[float, float] = (0.0, 0.0)

        def _on_step(self) -> bool:
            if self.num_timesteps == shared.learning_starts:
                self.start = (time.perf_counter(), compile_seconds())
            return True

    model = algorithm(
        "MlpPolicy",
        env,
        learning_rate=case.learning_rate,
        buffer_size=shared.buffer_size,
        learning_starts=shared.learning_starts,
        batch_size=case.batch_size,
        tau=case.tau,
        gamma=shared.gamma,
        train_freq=shared.chunk,
        gradient_steps=shared.chunk,
        policy_kwargs={"net_arch": list(case.hidden_sizes)},
        seed=shared.seed,
        device=shared.device,
        **kwargs,
    )
    clock = StartClock()
    model.learn(total_timesteps=shared.learning_starts + steps, callback=clock)
    busy = (time.perf_counter() - clock.start[0]) - (compile_seconds() - clock.start[1])
    env.close()
    return (model.num_timesteps - shared.learning_starts) / busy


def measure(library: str, case: Case, shared: Shared, steps: int) -> float:
    """Env steps per second of ``library`` on ``case`` (see the module docstring)."""
    if library == "polyrl":
        return polyrl_steps_per_second(case, shared, steps)
    return baseline_steps_per_second(library, case, shared, steps)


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


def polyrl_breakdown(case: Case, shared: Shared, updates: int = 320) -> dict[str, float]:
    """Where polyrl's time per env step goes on ``case``, each part measured alone:
    microseconds per update with 16 and with 1 update per call, per behaviour action, per
    env step; milliseconds and steps of one evaluation episode; MFLOP per update and the
    ceiling in updates per second."""
    env = gym.make(shared.env_id)
    spec = AgentSpec.from_spaces(env.observation_space, env.action_space)
    learner = agents.get_learner(case.learner)
    config = agents.config_for(case.learner, **agent_settings(case, shared))
    state = learner.init(jax.random.key(shared.seed), spec, config)

    # A buffer of the loop's capacity holding 10^4 transitions of the task's shapes.
    rng = np.random.default_rng(shared.seed)
    n, d, a = 10_000, spec.obs_dim, spec.action_dim
    block = Batch(
        rng.normal(size=(n, d)).astype(np.float32),
        rng.uniform(-1, 1, size=(n, a)).astype(np.float32),
        rng.normal(size=n).astype(np.float32),
        rng.normal(size=(n, d)).astype(np.float32),
        np.zeros(n, np.float32),
    )
    buffer = replay.add(replay.init(shared.buffer_size, d, a), block)

    # As the loop calls it (the learner's train_in_place): the state donated, n static.
    train = learner.train_in_place
    per_update = {}
    for k in (16, 1):
        holder = {"state": train(state, buffer, k)[0]}  # compile, and warm up

        def call(k: int = k, holder: dict = holder) -> object:
            holder["state"] = train(holder["state"], buffer, k)[0]
            return holder["state"]

        per_update[k] = best_seconds(call, max(1, updates // k)) / k
        state = holder["state"]

    # The behaviour action: one jitted call on one observation, then on the host.
    explore = jax.jit(learner.explore)
    obs = np.asarray(env.reset(seed=shared.seed)[0], np.float32)
    key = jax.random.key(1)
    np.asarray(explore(state, obs[None], key))
    act_seconds = best_seconds(lambda: np.asarray(explore(state, obs[None], key)), 500)

    # The env step alone, a fixed action, resets at episode ends.
    action = np.zeros(spec.action_dim)

    def env_step() -> None:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    env_seconds = best_seconds(env_step, 2000)
    env.close()

    # One evaluation episode, as the run's final evaluation (eval_episodes 1).
    act = jax.jit(learner.act)
    count = {"steps": 0}

    def counted_act(s: object, o: np.ndarray) -> object:
        count["steps"] += 1
        return act(s, o)

    evaluator = Evaluator(lambda: gym.make(shared.env_id), 1, 1000)
    evaluator.evaluate(counted_act, state, np.random.default_rng(0))  # compiles act
    count["steps"] = 0
    t0 = time.perf_counter()
    evaluator.evaluate(counted_act, state, np.random.default_rng(0))
    eval_seconds = time.perf_counter() - t0
    evaluator.close()

    batch = buffer.sample(jax.random.key(2), case.batch_size)
    cost = jax.jit(learner.update).lower(state, batch).compile().cost_analysis()
    flops = float((cost[0] if isinstance(cost, list) else cost)["flops"])
    return {
        "update_16_us": per_update[16] * 1e6,
        "update_1_us": per_update[1] * 1e6,
        "call_overhead_us": (per_update[1] - per_update[16]) * 1e6,
        "act_us": act_seconds * 1e6,
        "env_step_us": env_seconds * 1e6,
        "eval_ms": eval_seconds * 1e3,
        "eval_steps": float(count["steps"]),
        "update_mflop": flops / 1e6,
        "ceiling_updates_per_s": matmul_gflops() * 1e9 / flops,
    }


def ratio(ours: float | None, theirs: float | None) -> float | None:
    return ours / theirs if ours is not None and theirs else None


def misses_target(case: Case, medians: dict[str, float]) -> bool:
    """Whether polyrl's median is below a target of ``case`` against a library measured."""
    pairs = (("sb3", case.target_sb3), ("sbx", case.target_sbx))
    return any(
        target is not None
        and (r := ratio(medians.get("polyrl"), medians.get(lib))) is not None
        and r < target
        for lib, target in pairs
    )


def fmt_ratio(value: float | None, target: float | None) -> str:
    if value is None:
        return "-"
    if target is None:
        return f"{value:.2f}x"
    return f"{value:.2f}x ({'met' if value >= target else 'MISSED'} {target:g}x)"


def results_table(cases: list[Case], runs: dict, libraries: list[str]) -> str:
    """The markdown table of every repeat, the medians and the ratios to the targets."""
    head = ["case", *[f"{LIBRARY_LABELS[lib]} steps/s" for lib in libraries]]
    head += ["polyrl/SB3 (target)", "polyrl/SBX (target)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for case in cases:
        medians = {lib: statistics.median(runs[case.name][lib]) for lib in libraries}
        cells = [case.name]
        for lib in libraries:
            each = ", ".join(f"{x:.0f}" for x in runs[case.name][lib])
            cells.append(f"{medians[lib]:.0f} ({each})")
        cells.append(fmt_ratio(ratio(medians.get("polyrl"), medians.get("sb3")), case.target_sb3))
        cells.append(fmt_ratio(ratio(medians.get("polyrl"), medians.get("sbx")), case.target_sbx))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def results_csv(cases: list[Case], runs: dict, libraries: list[str]) -> str:
    """One row per case: each library's repeats (';'-separated) and median, the ratios and
    the targets."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    header = ["case", "learner", "batch_size", "hidden_sizes"]
    for lib in libraries:
        header += [f"{lib}_repeats", f"{lib}_median"]
    header += ["polyrl_over_sb3", "target_sb3", "polyrl_over_sbx", "target_sbx"]
    writer.writerow(header)
    for case in cases:
        medians = {lib: statistics.median(runs[case.name][lib]) for lib in libraries}
        hidden = "x".join(map(str, case.hidden_sizes))
        row: list = [case.name, case.learner, case.batch_size, hidden]
        for lib in libraries:
            row += [";".join(f"{x:.1f}" for x in runs[case.name][lib]), f"{medians[lib]:.1f}"]
        for lib, target in (("sb3", case.target_sb3), ("sbx", case.target_sbx)):
            r = ratio(medians.get("polyrl"), medians.get(lib))
            row += ["" if r is None else f"{r:.3f}", "" if target is None else target]
        writer.writerow(row)
    return out.getvalue()


def breakdown_table(rows: list[tuple[Case, float | None, dict[str, float]]]) -> str:
    """The markdown table of ``polyrl_breakdown`` for each case, beside the end-to-end
    microseconds per env step (the median, where polyrl was measured)."""
    head = [
        "case", "end to end µs/step", "update µs (16/call)", "update µs (1/call)",
        "per-call overhead µs", "action µs", "env step µs", "eval episode ms (steps)",
        "MFLOP/update", "ceiling updates/s",
    ]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for case, sps, b in rows:
        cells = [
            case.name,
            "-" if sps is None else f"{1e6 / sps:.0f}",
            f"{b['update_16_us']:.0f}",
            f"{b['update_1_us']:.0f}",
            f"{b['call_overhead_us']:.0f}",
            f"{b['act_us']:.0f}",
            f"{b['env_step_us']:.0f}",
            f"{b['eval_ms']:.1f} ({b['eval_steps']:.0f})",
            f"{b['update_mflop']:.0f}",
            f"{b['ceiling_updates_per_s']:.0f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def settings_text(cases: list[Case], shared: Shared) -> str:
    """Every setting of the measurements, the same for the three libraries."""
    lines = [
        f"shared by every library and case: env {shared.env_id}, gamma {shared.gamma}, "
        f"buffer {shared.buffer_size}, learning_starts {shared.learning_starts}, "
        f"train_freq {shared.chunk}, gradient_steps {shared.chunk} (one update per env step), "
        f"seed {shared.seed}, device {shared.device}",
        "learner defaults, the same in the three: TD3 policy delay 2, target noise 0.2 "
        "clipped at 0.5; SAC entropy coefficient auto from 1.0, target entropy -action_dim",
    ]
    for case in cases:
        noise = (
            f"Gaussian action noise sigma {case.noise_sigma}"
            if case.noise_sigma > 0
            else "its own policy samples, no added noise"
        )
        lines.append(
            f"  {case.name}: {case.learner.upper()}, networks {case.hidden_sizes}, "
            f"Adam lr {case.learning_rate:g} (every optimiser), tau {case.tau}, "
            f"batch {case.batch_size}, {noise}"
        )
    return "\n".join(lines)


def case_name(value: str) -> str:
    if value not in CASES:
        raise argparse.ArgumentTypeError(unknown_name_message("case", value, CASES))
    return value


def positive_int(value: str) -> int:
    try:
        number = int(value)
    except ValueError:
        number = 0
    if number < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {value!r}")
    return number


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=case_name, nargs="+", default=list(CASES))
    parser.add_argument(
        "--libraries", nargs="+", choices=LIBRARIES, default=list(LIBRARIES), help="to measure"
    )
    parser.add_argument("--steps", type=positive_int, default=3000, help="timed env steps per run")
    parser.add_argument("--learning-starts", type=positive_int, default=1000)
    parser.add_argument("--repeats", type=positive_int, default=3, help="interleaved runs of each")
    parser.add_argument(
        "--chunk", type=positive_int, default=1, help="env steps, then as many updates"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--torch-threads",
        type=positive_int,
        default=None,
        help="torch intra-op threads for SB3 (default: torch's own choice, one per core); "
        "on a machine shared with other work, 1 avoids torch's threads waiting on each other",
    )
    parser.add_argument(
        "--breakdown",
        action="store_true",
        help="show where polyrl's time goes for every case (default: the cases missing a target)",
    )
    parser.add_argument("--out", type=Path, default=None, help="also write the results as CSV")
    args = parser.parse_args(argv)
    # Every learner runs on the CPU, whatever accelerator the machine has.
    jax.config.update("jax_platforms", "cpu")
    if args.steps % args.chunk:
        parser.error(f"--steps must be a multiple of --chunk ({args.chunk}), got {args.steps}")
    if args.learning_starts % args.chunk:
        parser.error(
            f"--learning-starts must be a multiple of --chunk ({args.chunk}), "
            f"got {args.learning_starts}"
        )
    shared = Shared(learning_starts=args.learning_starts, chunk=args.chunk, seed=args.seed)
    cases = [CASES[name] for name in dict.fromkeys(args.cases)]
    libraries = [lib for lib in LIBRARIES if lib in args.libraries]  # measured in this order
    order = [lib for lib in ("sb3", "sbx", "polyrl") if lib in libraries]

    import torch

    if args.torch_threads is not None:
        torch.set_num_threads(args.torch_threads)
    compile_seconds()  # start JAX's compile count before anything compiles
    print(describe(PACKAGES))
    print(f"jax backend: {jax.default_backend()}, torch threads: {torch.get_num_threads()}")
    print(settings_text(cases, shared))
    print(f"timed steps per run: {args.steps}, repeats: {args.repeats}\n", flush=True)

    runs: dict[str, dict[str, list[float]]] = {}
    for case in cases:
        runs[case.name] = {lib: [] for lib in libraries}
        for repeat in range(args.repeats):
            for lib in order:
                sps = measure(lib, case, shared, args.steps)
                runs[case.name][lib].append(sps)
                print(f"{case.name} repeat {repeat + 1} {LIBRARY_LABELS[lib]}: {sps:.1f} steps/s")
                sys.stdout.flush()
    print()
    print(results_table(cases, runs, libraries))
    if args.out is not None:
        atomic.write_text(args.out, results_csv(cases, runs, libraries))
        print(f"\nwrote {args.out}")

    medians = {c.name: {k: statistics.median(v) for k, v in runs[c.name].items()} for c in cases}
    explain = [c for c in cases if args.breakdown or misses_target(c, medians[c.name])]
    if explain:
        print("\nwhere polyrl's time goes, each part measured alone in this run:")
        rows = [(c, medians[c.name].get("polyrl"), polyrl_breakdown(c, shared)) for c in explain]
        print(breakdown_table(rows))
        print(
            "polyrl's loop steps the env on the host while the device runs the step's "
            "update (polyrl.training.session); the evaluation is left out of steps/s."
        )


if __name__ == "__main__":
    main()
