"""How long a set of runs will take here: measured now, not assumed.

Two short timed runs per learner and loop of the set (the first run of each, its budget
cut to ``MEASURE_STEPS``), one after the other in one of the sweep's own worker processes
(``worker_pool.RunProcess``), so that they pay what a sweep's runs pay: the first a
worker's start, JAX's import and compilation; the second what a run pays after another
of its kind in the same worker. From their metrics.csv come

- the training rate (env steps per second, without compilation and evaluation: the
  ``sps`` column), over the second half of the run, when every buffer is learning;
- the cost of one evaluation (its interval's wall time less its training time);
- the fixed cost of a run, its wall time less its training and evaluations: of a worker's
  first run of a learner, loop and task, and of any later one.

Tasks differ from the measured one by their simulator's step: each task's env step is
timed alone (random actions) and the difference added per env step. A run then costs
fixed + steps / rate + evaluations, and the set's wall time is that of a pool of
``workers`` taking runs in order (``polyrl.experiments.backends.LocalBackend``), each
worker paying the first-run cost once per learner, loop and task it meets.
"""

from __future__ import annotations

import csv
import dataclasses
import heapq
import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from polyrl.experiments.backends import COMPILE_CACHE, worker_environment
from polyrl.experiments.grid import RunPoint
from polyrl.experiments.store import SweepStore
from polyrl.experiments.worker_pool import RunProcess

MEASURE_STEPS = 2_000
_LOG_EVERY = 250  # rows of the timed run; evaluations at half and at the end
_ENV_TIMING_STEPS = 300


@dataclass(frozen=True)
class LearnerRate:
    """What one timed run measured.

    Attributes:
        agent, algorithm: the learner and loop it stands for.
        env: the task it ran on.
        sps: training env steps per second (no compilation, no evaluation).
        eval_seconds: seconds one evaluation took (its episodes on ``env``).
        fixed_seconds: seconds a worker's first run of this kind costs besides training
            and evaluation (the worker's start, imports, compilation).
        later_fixed_seconds: the same of a run after another of its kind in the worker.
        explorer: the strategy it stands for where that trains a model of its own
            (``learner_key``); empty where it stands for every strategy of the learner.
    """

    agent: str
    algorithm: str
    env: str
    sps: float
    eval_seconds: float
    fixed_seconds: float
    later_fixed_seconds: float = 0.0
    explorer: str = ""


@dataclass(frozen=True)
class Estimate:
    """A set's estimated wall time and what it was computed from."""

    seconds: float  # the set's wall time on ``workers``
    workers: int
    evaluation_seconds: float  # of all the runs' time, in evaluations (an upper bound)
    run_seconds: float  # all the runs' time, summed
    rates: list[LearnerRate]
    env_step_seconds: dict[str, float]  # env id -> seconds per simulator step
    measured_in: float  # seconds the measuring took


def learner_key(run: RunPoint) -> tuple[str, str, str]:
    """What a timed run stands for: the learner and its loop, and the strategy where it
    trains a model of its own beside the learner (``StrategyParams.trains_a_model``)."""
    loop = run.config.loop
    own_model = getattr(run.config.explorer, "trains_a_model", False)
    return loop.agent, str(loop.algorithm), loop.explorer if own_model else ""


def estimate_wall_time(runs: list[RunPoint], workers: int, threads: int = 1) -> Estimate:
    """Measure here and estimate the wall time of ``runs`` on ``workers`` at a time.

    Raises:
        RuntimeError: when a timed run fails, naming it and its error.
    """
    start = time.perf_counter()
    first: dict[tuple[str, str, str], RunPoint] = {}
    for run in runs:
        first.setdefault(learner_key(run), run)
    with tempfile.TemporaryDirectory(prefix="polyrl-estimate-") as tmp:
        rates = [_timed_runs(run, Path(tmp), threads) for run in first.values()]
    envs = {run.config.loop.env for run in runs}
    costs = {env: env_step_seconds(env) for env in sorted(envs)}
    by_key = dict(zip(first, rates, strict=True))
    jobs = [estimate_job(run, by_key[learner_key(run)], costs) for run in runs]
    return Estimate(
        seconds=makespan(jobs, workers),
        workers=workers,
        evaluation_seconds=sum(j.evaluation for j in jobs),
        run_seconds=sum(j.later for j in jobs),
        rates=rates,
        env_step_seconds=costs,
        measured_in=time.perf_counter() - start,
    )


@dataclass(frozen=True)
class Job:
    """One run's estimated seconds: as its worker's first of its kind, or as a later one;
    ``kind`` is its learner, loop and task, ``evaluation`` its evaluations' share."""

    first: float
    later: float
    kind: tuple[str, ...]
    evaluation: float


def estimate_job(run: RunPoint, rate: LearnerRate, env_costs: dict[str, float]) -> Job:
    """One run's estimated seconds from its learner's rate and the tasks' step costs."""
    loop = run.config.loop
    extra = env_costs[loop.env] - env_costs.get(rate.env, env_costs[loop.env])
    evals = math.ceil(loop.steps / loop.eval_every)
    eval_steps = loop.eval_episodes * loop.eval_max_steps  # at most: episodes may end early
    evaluation = evals * max(rate.eval_seconds + eval_steps * extra, 0.0)
    body = loop.steps * (1.0 / rate.sps + extra) + evaluation
    kind = (*learner_key(run), loop.env)
    return Job(rate.fixed_seconds + body, rate.later_fixed_seconds + body, kind, evaluation)


def makespan(jobs: list[Job], workers: int) -> float:
    """Wall time of a pool of ``workers`` taking ``jobs`` in order, each worker paying a
    job's first-run cost for the first job of each kind it takes."""
    free = [(0.0, w) for w in range(max(1, min(workers, len(jobs))))]
    seen: dict[int, set[tuple[str, str, str]]] = {w: set() for _, w in free}
    for job in jobs:
        at, worker = heapq.heappop(free)
        cost = job.later if job.kind in seen[worker] else job.first
        seen[worker].add(job.kind)
        heapq.heappush(free, (at + cost, worker))
    return max(at for at, _ in free) if jobs else 0.0


def env_step_seconds(env_id: str) -> float:
    """Seconds per step of ``env_id`` under random actions, resets included."""
    env = gymnasium.make(env_id)
    try:
        env.reset(seed=0)
        env.action_space.seed(0)
        # Drawn before the clock starts: a run's actions come from its policy, and
        # sampling each one from the space costs about half a MuJoCo step again.
        actions = [env.action_space.sample() for _ in range(_ENV_TIMING_STEPS)]
        t0 = time.perf_counter()
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return (time.perf_counter() - t0) / _ENV_TIMING_STEPS
    finally:
        env.close()


def _timed_runs(run: RunPoint, root: Path, threads: int) -> LearnerRate:
    """Two timed runs of ``run``'s kind, one after the other in one worker process."""
    points = [_shortened(run, "timed"), _shortened(run, "timed-again")]
    store = SweepStore(root / points[0].name)
    store.record(points, root / "estimate")
    process = RunProcess(str(store.path), worker_environment(threads, store.path / COMPILE_CACHE))
    measured = []
    try:
        for point in points:
            t0 = time.perf_counter()
            code = process.run(point.name)
            wall = time.perf_counter() - t0
            if code != 0:
                error = store.state(point.name).error or f"worker exit code {code}"
                raise RuntimeError(f"the timed run of {point.name} failed: {error}")
            metrics = store.run_path(point.name).joinpath("metrics.csv")
            rows = list(csv.DictReader(metrics.open()))
            measured.append(measured_rate(point.config.loop, rows, wall, MEASURE_STEPS // 2))
    finally:
        process.close()
    first, later = measured
    return dataclasses.replace(
        first, later_fixed_seconds=later.fixed_seconds, explorer=learner_key(run)[2]
    )


def measured_rate(loop: Any, rows: list[dict[str, str]], wall: float, late: int) -> LearnerRate:
    """What a run of ``loop`` (its ``LoopConfig``) that took ``wall`` seconds measured, from
    its metrics rows: its training rate over the env steps after ``late`` (when every buffer
    is learning), the cost of one of its evaluations (its last, compiled already by the
    one before it) and its fixed cost, the wall time less training and evaluations."""
    steps = np.array([int(float(r["env_step"])) for r in rows])
    sps = np.array([float(r["sps"]) for r in rows])
    wall_time = np.array([float(r["wall_time"]) for r in rows])
    interval = np.diff(steps, prepend=0)
    busy = interval / sps
    after = steps > late
    rate = float(interval[after].sum() / busy[after].sum())
    eval_seconds = max(float(np.diff(wall_time)[-1] - busy[-1]), 0.0)
    evals = math.ceil(loop.steps / loop.eval_every)
    return LearnerRate(
        agent=loop.agent,
        algorithm=str(loop.algorithm),
        env=loop.env,
        sps=rate,
        eval_seconds=eval_seconds,
        fixed_seconds=max(wall - float(busy.sum()) - evals * eval_seconds, 0.0),
    )


def _shortened(run: RunPoint, prefix: str) -> RunPoint:
    """``run`` cut to MEASURE_STEPS, learning from the start and cycling twice."""
    loop = run.config.loop
    half = MEASURE_STEPS // 2
    cycle = loop.exploration_steps + loop.policy_steps
    # Algorithm 1's phases scaled to one cycle per half, in the run's own proportion.
    explore = max(1, round(half * loop.exploration_steps / cycle))
    short = dataclasses.replace(
        loop,
        steps=MEASURE_STEPS,
        learning_starts=min(loop.learning_starts, half // 4),
        exploration_steps=explore,
        policy_steps=max(1, half - explore),
        eval_every=half,
        log_every=_LOG_EVERY,
        checkpoint_every=MEASURE_STEPS,
    )
    config = dataclasses.replace(run.config, loop=short)
    return RunPoint(name=f"{prefix}-{run.name}", point=run.point, config=config)
