"""Study throughput: total env steps per second of a small grid of runs, 2 at a time,
polyrl's ``polyrl sweep`` against SB3 and SBX processes side by side.

    python benchmarks/study_throughput.py [--env Hopper-v5] [--agent ddpg]
        [--explorers gaussian ou] [--seeds 2] [--steps 5000] [--workers 2] [--repeats 3]
        [--libraries polyrl sb3 sbx]

The grid is explorers x seeds (4 runs by default), every run ``--steps`` env steps of
the ``fast`` preset (``polyrl.settings.presets.FAST``) with the suites' small-budget
networks and batch ((64, 64), 64; ``--hidden 256 --batch 128`` is the fast preset's
own). polyrl runs it as one ``polyrl sweep`` on the local backend with ``--workers``
runs at a time and ``--threads 1``. SB3 and SBX run the same grid as one process per
run, ``--workers`` at a time, each started by this script (``_baseline_run.py``, which
imports neither polyrl nor, for SB3, JAX) with the sweep backend's environment for one
thread (``polyrl.experiments.backends.worker_environment``: OpenMP, BLAS and XLA limited
to one thread) and ``torch.set_num_threads(1)``. Every process runs on the CPU.

The SB3 and SBX runs take the fast preset's values where the two share a name, read
from the config that polyrl resolves for the same run: DDPG (or TD3) with the grid's
batch and networks, Adam 1e-3 for both, tau 0.005, gamma 0.99, a buffer of
10^5, updates from step 1000 on, and polyrl's ``train_every=50`` (50 env steps, then 50
updates in one call) as ``train_freq=50, gradient_steps=50``. The explorers map to SB3's
action noise: ``gaussian`` (sigma 0.1) to ``NormalActionNoise``, ``ou`` (theta 0.15, sigma
0.3, dt 0.01, reset at each episode) to ``OrnsteinUhlenbeckActionNoise``, ``none`` to
none. A polyrl run evaluates once at its end (1 episode) and writes its checkpoint,
metrics and TensorBoard events; an SB3 or SBX run likewise evaluates 1 episode with its
deterministic policy (``evaluate_policy``) and saves its model.

The figure is the study's: runs x steps over the wall time from the first process's
start to the last one's end, process start, imports and JIT compilation included, as a
person running the study waits for them. The three run interleaved (polyrl, SB3, SBX,
polyrl, ...) ``--repeats`` times; the table gives every repeat, the medians and the
ratios.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import gymnasium as gym

sys.path.insert(0, str(Path(__file__).parent))
from _machine import describe
from _peers import LIBRARIES, LIBRARY_LABELS, PACKAGES
from polyrl.checks import unknown_name_message
from polyrl.experiments.backends import worker_environment
from polyrl.settings import TrainConfig, get_preset, resolve_config

AGENTS = ("ddpg", "td3")  # one Adam rate per network, as SB3 and SBX have
EXPLORERS = ("gaussian", "ou", "none")  # those with an SB3 action noise

SWEEP = """\
preset = "fast"
[base]
env = "{env}"
steps = {steps}
eval_every = {steps}
eval_episodes = 1
checkpoint_every = {steps}
[base.agent]
name = "{agent}"
hidden_sizes = {hidden}
batch_size = {batch}
[grid]
explorer = {explorers}
seed = {{ start = 0, stop = {seeds} }}
"""


def run_config(
    env: str, agent: str, explorer: str, seed: int, steps: int, hidden: int = 0, batch: int = 0
) -> TrainConfig:
    """The config polyrl's sweep resolves for one run of the grid (fast preset; networks
    (hidden, hidden) and ``batch`` in place of the preset's where given)."""
    loop = {"env": env, "agent": agent, "explorer": explorer, "seed": seed, "steps": steps}
    loop.update(eval_every=steps, eval_episodes=1, checkpoint_every=steps)
    sizes = {"hidden_sizes": (hidden, hidden)} if hidden else {}
    sizes |= {"batch_size": batch} if batch else {}
    return resolve_config(get_preset("fast"), {"loop": loop, "agent": sizes})


def baseline_job(config: TrainConfig, library: str, out: Path) -> dict:
    """The settings of an SB3 or SBX run of ``config`` (see ``_baseline_run.py``): the fast
    preset's values where SB3 has the name, polyrl's ``train_every`` as ``train_freq``."""
    loop, agent = config.loop, config.agent
    if agent.actor_lr != agent.critic_lr:
        raise ValueError(f"SB3 has one learning rate, got {agent.actor_lr} and {agent.critic_lr}")
    return {
        "library": library,
        "env": loop.env,
        "agent": loop.agent,
        "explorer": loop.explorer,
        "explorer_params": dataclasses.asdict(config.explorer),
        "seed": loop.seed,
        "steps": loop.steps,
        "buffer_size": loop.buffer_size,
        "learning_starts": loop.learning_starts,
        "train_freq": loop.train_every,
        "gradient_steps": loop.train_every * loop.updates_per_step,
        "batch_size": agent.batch_size,
        "hidden_sizes": list(agent.hidden_sizes),
        "learning_rate": agent.actor_lr,
        "tau": agent.tau,
        "gamma": agent.gamma,
        "eval_episodes": loop.eval_episodes,
        "threads": 1,
        "out": str(out),
    }


def config_sizes(args: argparse.Namespace) -> tuple[tuple[int, ...], int]:
    """The grid's networks and batch, as polyrl resolves them."""
    config = run_config(args.env, args.agent, "gaussian", 0, 1, args.hidden, args.batch)
    return config.agent.hidden_sizes, config.agent.batch_size


def one_thread_environment() -> dict[str, str]:
    """The sweep backend's environment of a one-thread run, on the CPU."""
    return {**worker_environment(1), "JAX_PLATFORMS": "cpu"}


def polyrl_wall_seconds(args: argparse.Namespace, work: Path) -> float:
    """Wall seconds of ``polyrl sweep`` over the grid, ``args.workers`` runs at a time."""
    sweep = work / "sweep.toml"
    explorers = json.dumps(list(args.explorers))
    hidden, batch = config_sizes(args)
    text = SWEEP.format(
        env=args.env, agent=args.agent, steps=args.steps, explorers=explorers,
        seeds=args.seeds, hidden=list(hidden), batch=batch,
    )  # fmt: skip
    sweep.write_text(text)
    command = [sys.executable, "-m", "polyrl.cli.main", "sweep", str(sweep)]
    command += ["--out", str(work / "polyrl"), "--workers", str(args.workers)]
    command += ["--threads", "1", "--no-progress"]
    t0 = time.perf_counter()
    done = subprocess.run(command, env=one_thread_environment(), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        sys.exit(f"polyrl sweep failed (exit {done.returncode}):\n{done.stdout}{done.stderr}")
    return wall


def baseline_wall_seconds(library: str, args: argparse.Namespace, work: Path) -> float:
    """Wall seconds of the grid as one ``library`` process per run, ``args.workers`` at a
    time, from the first start to the last end."""
    grid = [(e, s) for e in args.explorers for s in range(args.seeds)]
    env = one_thread_environment()
    running: list[tuple[subprocess.Popen, Path]] = []
    t0 = time.perf_counter()
    while grid or running:
        while grid and len(running) < args.workers:
            explorer, seed = grid.pop(0)
            out = work / library / f"{explorer}-seed{seed}"
            out.mkdir(parents=True)
            config = run_config(
                args.env, args.agent, explorer, seed, args.steps, args.hidden, args.batch
            )
            job = json.dumps(baseline_job(config, library, out))
            command = [sys.executable, str(Path(__file__).parent / "_baseline_run.py"), job]
            with open(out / "worker.log", "w") as log:  # the child keeps its own copy
                proc = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT)
            running.append((proc, out))
        time.sleep(0.05)
        for proc, out in list(running):
            if proc.poll() is None:
                continue
            running.remove((proc, out))
            if proc.returncode != 0:
                for other, _ in running:
                    other.kill()
                text = (out / "worker.log").read_text()
                sys.exit(f"{library} run {out.name} failed (exit {proc.returncode}):\n{text}")
    return time.perf_counter() - t0


def wall_seconds(library: str, args: argparse.Namespace) -> float:
    work = Path(tempfile.mkdtemp(prefix=f"study-{library}-"))
    try:
        if library == "polyrl":
            return polyrl_wall_seconds(args, work)
        return baseline_wall_seconds(library, args, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def choice(kind: str, options: tuple[str, ...]):
    def check(value: str) -> str:
        if value not in options:
            raise argparse.ArgumentTypeError(unknown_name_message(kind, value, options))
        return value

    return check


def at_least(minimum: int):
    def check(value: str) -> int:
        try:
            number = int(value)
        except ValueError:
            number = minimum - 1
        if number < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {value!r}")
        return number

    return check


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="Hopper-v5", help="gymnasium id of the task")
    parser.add_argument("--agent", type=choice("agent", AGENTS), default="ddpg")
    parser.add_argument(
        "--explorers", type=choice("explorer", EXPLORERS), nargs="+", default=["gaussian", "ou"]
    )
    parser.add_argument("--seeds", type=at_least(1), default=2, help="seeds per explorer")
    parser.add_argument("--steps", type=at_least(1), default=5000, help="env steps per run")
    parser.add_argument("--workers", type=at_least(1), default=2, help="runs at a time")
    parser.add_argument(
        "--hidden", type=at_least(1), default=64,
        help="width of the two hidden layers (the suites' small budgets: 64; fast: 256)",
    )  # fmt: skip
    parser.add_argument(
        "--batch", type=at_least(1), default=64,
        help="minibatch size (the suites' small budgets: 64; fast: 128)",
    )  # fmt: skip
    parser.add_argument("--repeats", type=at_least(1), default=3, help="interleaved studies")
    parser.add_argument(
        "--libraries",
        type=choice("library", LIBRARIES),
        nargs="+",
        default=list(LIBRARIES),
        help="to measure",
    )
    args = parser.parse_args(argv)
    args.explorers = list(dict.fromkeys(args.explorers))
    libraries = [lib for lib in LIBRARIES if lib in args.libraries]
    try:  # an unknown task is refused before any process starts
        gym.spec(args.env)
    except gym.error.Error as error:
        parser.error(f"--env: {error}")
    config = run_config(
        args.env, args.agent, args.explorers[0], 0, args.steps, args.hidden, args.batch
    )
    runs = len(args.explorers) * args.seeds
    total_steps = runs * args.steps

    print(describe(PACKAGES))
    print(f"cores: {os.cpu_count()}, {args.workers} runs at a time, one thread each, cpu")
    agent = config.agent
    print(
        f"grid: {args.env}, {args.agent}, explorers {', '.join(args.explorers)} x "
        f"{args.seeds} seeds = {runs} runs of {args.steps} steps; fast preset: batch "
        f"{agent.batch_size}, networks {agent.hidden_sizes}, lr {agent.actor_lr:g}, tau "
        f"{agent.tau}, gamma {agent.gamma}, buffer {config.loop.buffer_size}, learning_starts "
        f"{config.loop.learning_starts}, train_freq = gradient_steps = "
        f"{config.loop.train_every}; one 1-episode evaluation and a save at the end\n",
        flush=True,
    )
    walls: dict[str, list[float]] = {lib: [] for lib in libraries}
    for repeat in range(args.repeats):
        for lib in libraries:
            wall = wall_seconds(lib, args)
            walls[lib].append(wall)
            print(
                f"repeat {repeat + 1} {LIBRARY_LABELS[lib]}: {wall:.1f} s, "
                f"{total_steps / wall:.0f} env steps/s",
                flush=True,
            )

    rates = {lib: [total_steps / w for w in walls[lib]] for lib in libraries}
    medians = {lib: statistics.median(rates[lib]) for lib in libraries}
    print("\n| library | wall s (each repeat) | total env steps/s (each repeat) | polyrl / this |")
    print("|---|---|---|---|")
    for lib in libraries:
        each_wall = ", ".join(f"{w:.1f}" for w in walls[lib])
        each_rate = ", ".join(f"{r:.0f}" for r in rates[lib])
        ratio = f"{medians['polyrl'] / medians[lib]:.2f}x" if "polyrl" in medians else "-"
        print(
            f"| {LIBRARY_LABELS[lib]} | {statistics.median(walls[lib]):.1f} ({each_wall}) | "
            f"{medians[lib]:.0f} ({each_rate}) | {ratio} |"
        )


if __name__ == "__main__":
    main()
