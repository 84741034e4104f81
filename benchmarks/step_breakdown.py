"""Where a training run's time goes, per env step: env, action, strategy, buffer, update,
logging, checkpoints, divergence checks, evaluation and the rest of the loop.

    python benchmarks/step_breakdown.py [--env Hopper-v5] [--steps 10000] [--repeats 2]

Each case (the plain loop with Gaussian noise and Algorithm 1 with PolyRL's chain, DDPG,
at (32, 32) batch 32 and (64, 64) batch 64, the fast preset, evaluation of 5 episodes
every 5,000 steps and a checkpoint every 5,000 as the suites run) trains twice in this
process, one thread, after a warm-up run that compiles everything:

- as it always runs, pipelined (the updates of a block run while the env steps): its
  wall time per env step is the figure a run pays;
- with every part timed, each device call waited for where it is made, so that a part's
  time is its own: the parts add up to more than the pipelined step, by what the
  pipelining hides.

The parts are timed by wrapping the functions the loop calls (the env's ``step`` and
``reset``, the behaviour policy, the strategy's ``act``, ``replay.add``, the learner's
update calls, the session's row, evaluation and checkpoint, the divergence checks);
"loop and bookkeeping" is the rest. Evaluation's env steps are counted apart, so the
table also gives an evaluation's µs per evaluation env step against a training step's.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import jax

sys.path.insert(0, str(Path(__file__).parent))
import polyrl.replay
import polyrl.training.jax_run as jax_run
import polyrl.training.off_policy as off_policy
import polyrl.training.polyrl_ddpg as polyrl_ddpg
import polyrl.training.rollout as rollout
import polyrl.training.session as session_module
from _machine import describe
from polyrl.launch import start_run
from polyrl.settings import get_preset, resolve_config

PARTS = (
    "env (training)", "action (policy)", "strategy", "buffer add", "update", "logging",
    "checkpoint", "divergence checks", "evaluation: env", "evaluation: actor and rest",
)  # fmt: skip
CASES = {
    "plain loop, (32, 32) b32": ("gaussian", (32, 32), 32),
    "plain loop, (64, 64) b64": ("gaussian", (64, 64), 64),
    "Algorithm 1, (32, 32) b32": ("polyrl", (32, 32), 32),
    "Algorithm 1, (64, 64) b64": ("polyrl", (64, 64), 64),
}


class Clock:
    """Seconds spent in each part, and the evaluation env steps taken."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self.eval_steps = 0
        self.in_evaluation = False

    def timed(self, part: str, function: Callable[..., Any], wait: bool = False) -> Callable:
        def call(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            out = function(*args, **kwargs)
            if wait:
                jax.block_until_ready(out)
            self.seconds[part] += time.perf_counter() - start
            return out

        return call


class TimedEnv(gym.Wrapper):
    """An env whose steps and resets are timed as training's, or evaluation's."""

    def __init__(self, env: gym.Env, clock: Clock, evaluation: bool) -> None:
        super().__init__(env)
        self.clock, self.evaluation = clock, evaluation

    def _part(self) -> str:
        return "evaluation: env" if self.evaluation else "env (training)"

    def step(self, action: Any) -> Any:
        start = time.perf_counter()
        out = self.env.step(action)
        self.clock.seconds[self._part()] += time.perf_counter() - start
        self.clock.eval_steps += self.evaluation
        return out

    def reset(self, **kwargs: Any) -> Any:
        start = time.perf_counter()
        out = self.env.reset(**kwargs)
        self.clock.seconds[self._part()] += time.perf_counter() - start
        return out


@contextlib.contextmanager
def every_part_timed(clock: Clock) -> Iterator[None]:
    """The loop's functions wrapped with ``clock`` for the ``with`` block."""
    saved: list[tuple[Any, str, Any]] = []

    def patch(owner: Any, name: str, value: Any) -> None:
        saved.append((owner, name, getattr(owner, name)))
        setattr(owner, name, value)

    build_envs = jax_run._build_envs

    def timed_envs(config: Any) -> Any:
        env, evaluator = build_envs(config)
        evaluator.envs = [TimedEnv(e, clock, True) for e in evaluator.envs]
        return TimedEnv(env, clock, False), evaluator

    get_learner = jax_run.get_learner

    def timed_learner(name: str) -> Any:
        learner = get_learner(name)
        return dataclasses.replace(
            learner,
            train_in_place=clock.timed("update", learner.train_in_place, wait=True),
            train_critic_in_place=clock.timed("update", learner.train_critic_in_place, wait=True),
        )

    behaviour_policy = jax_run.behaviour_policy
    make_strategy = rollout.make_strategy

    def timed_strategy(*args: Any) -> Any:
        strategy = make_strategy(*args)
        kind = type(strategy)  # timed on its class: the instance is checkpointed as it is
        if not any(owner is kind for owner, _, _ in saved):
            patch(kind, "act", clock.timed("strategy", kind.act))
        return strategy

    session = session_module.TrainingSession
    patch(jax_run, "_build_envs", timed_envs)
    patch(jax_run, "get_learner", timed_learner)
    patch(jax_run, "behaviour_policy",
          lambda *a: clock.timed("action (policy)", behaviour_policy(*a), wait=True))  # fmt: skip
    patch(rollout, "make_strategy", timed_strategy)
    for module in (off_policy, polyrl_ddpg):
        patch(module, "make_strategy", timed_strategy)
    patch(polyrl.replay, "add", clock.timed("buffer add", polyrl.replay.add, wait=True))
    patch(rollout, "check_action", clock.timed("divergence checks", rollout.check_action))
    patch(session_module, "check_metrics",
          clock.timed("divergence checks", session_module.check_metrics))  # fmt: skip
    patch(session, "_log_row", clock.timed("logging", session._log_row))
    patch(session, "save_checkpoint", clock.timed("checkpoint", session.save_checkpoint))
    patch(session, "_evaluate", clock.timed("evaluation", session._evaluate))
    try:
        yield
    finally:
        for owner, name, value in reversed(saved):
            setattr(owner, name, value)


def config_of(args: argparse.Namespace, explorer: str, sizes: tuple[int, int], batch: int):
    loop = {
        "env": args.env, "agent": "ddpg", "explorer": explorer, "seed": 0,
        "steps": args.steps, "eval_every": 5000, "eval_episodes": 5,
        "checkpoint_every": 5000, "log_every": 1000,
    }  # fmt: skip
    agent = {"hidden_sizes": sizes, "batch_size": batch}
    return resolve_config(get_preset("fast"), {"loop": loop, "agent": agent})


def train_seconds(config: Any) -> float:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        start_run(config, Path(out) / "run", progress=False)
        return time.perf_counter() - start


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="Hopper-v5")
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args(argv)
    print(describe(("polyrl", "jax", "jaxlib", "mujoco", "gymnasium", "numpy")))
    print(
        f"{args.env}, {args.steps} steps a run, fast preset, one thread, median of "
        f"{args.repeats} repeats; µs per training env step\n",
        flush=True,
    )
    for label, (explorer, sizes, batch) in CASES.items():
        config = config_of(args, explorer, sizes, batch)
        train_seconds(config)  # compiles everything this case uses
        walls, clocks = [], []
        for _ in range(args.repeats):
            walls.append(train_seconds(config))
            clock = Clock()
            with every_part_timed(clock):
                train_seconds(config)
            clocks.append(clock)
        report(label, args.steps, walls, clocks)


def report(label: str, steps: int, walls: list[float], clocks: list[Clock]) -> None:
    """The case's table: each part's median seconds over the repeats, per env step."""
    per_step = {p: statistics.median(c.seconds[p] for c in clocks) for p in PARTS}
    evaluation = statistics.median(c.seconds["evaluation"] for c in clocks)
    per_step["evaluation: actor and rest"] = evaluation - per_step["evaluation: env"]
    total = statistics.median(walls)
    parts = sum(per_step.values())
    print(f"### {label}\n\n| part | µs per env step |\n|---|---|")
    for part in PARTS:
        print(f"| {part} | {per_step[part] / steps * 1e6:.0f} |")
    rest = max(total - parts, 0.0)
    print(f"| loop and bookkeeping (the rest) | {rest / steps * 1e6:.0f} |")
    print(f"| **the whole run, pipelined** | **{total / steps * 1e6:.0f}** |")
    eval_steps = statistics.median(c.eval_steps for c in clocks)
    per_eval_step = evaluation / max(eval_steps, 1) * 1e6
    print(
        f"\nevaluation: {eval_steps:.0f} env steps, {per_eval_step:.0f} µs per evaluation env "
        f"step; the parts timed one by one add to {parts / steps * 1e6:.0f} µs per training "
        "env step\n",
        flush=True,
    )


if __name__ == "__main__":
    main()
