"""Reading finished runs back from their run directories, for reports.

A report takes any mix of run directories and sweep directories (whose runs sit under
``runs/``). Runs that failed, are still running, or lack their files are skipped, each
with the reason, so a report never silently mixes unfinished runs into its statistics.
A completed run whose learner never trained or whose strategy never acted
(``polyrl.training.idle``) is read, marked ``idle``, and shown but not compared: ranking
it would rank a method by what it never did. A
directory named more than once (``A A A/``) is read once; copies of one run in different
directories are found by content (``polyrl.reporting.run_identity``).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from polyrl.checks import require_int_at_least
from polyrl.reporting.exploration_runs import is_exploration_run
from polyrl.reporting.run_dirs import find_run_dirs
from polyrl.reporting.run_identity import results_digest, run_id
from polyrl.reporting.task_labels import config_task
from polyrl.training.idle import idle_facts
from polyrl.training.run_dir import ACCOUNTING_COLUMNS, RunDirectory
from polyrl.training.run_lock import is_locked


@dataclass
class RunRecord:
    """One completed run: what it was and what it measured."""

    path: Path
    env: str  # the env id
    explorer: str
    agent: str
    seed: int
    config: dict[str, Any]
    eval_steps: np.ndarray  # (K,) env steps of the evaluations
    eval_returns: np.ndarray  # (K,) mean evaluation return at each
    results: str  # digest of metrics.csv without its timing columns (run_identity)
    # Mean return of the training episodes over the whole run (nan if none ended): in a
    # sparse task, how much reward exploration found.
    training_return: float = math.nan
    training_episodes: int = 0  # the training episodes that ended, over the whole run
    # The highest of metrics.csv's train_return cells (nan if no episode ended): each is
    # the mean return of the episodes ended in one logging interval, so on a task whose
    # returns are never below 0, above 0 means some training episode was rewarded.
    training_best: float = math.nan
    # The last metrics row's accounting columns (polyrl.training.run_dir.ACCOUNTING_COLUMNS):
    # None where a run's metrics.csv predates them or leaves one blank.
    accounting: dict[str, float | None] = field(default_factory=dict)
    # What the accounting says the run never did (``polyrl.training.idle.idle_facts``):
    # such a run is shown, but ranks nothing against the others.
    idle: tuple[str, ...] = ()
    # A reward bonus's (VIME's) mean per env step over the run and its share of the reward
    # the learner learned from, bonus / (bonus + the env's reward) over the same
    # transitions (``bonus_figures``); None for a run without one.
    bonus_mean: float | None = None
    bonus_share: float | None = None
    # The task as the report groups and names it: the env id, with its env kwargs and
    # wrappers where the run gives any (``reporting.task_labels``); the id where not given.
    task: str = ""
    # How many of its last evaluations the run's final score averages (a report's
    # ``final_evaluations``): a run with fewer averages every one it has.
    final_evaluations: int = 1
    _exploration: dict[str, np.ndarray] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if not self.task:
            self.task = self.env

    @property
    def label(self) -> str:
        """The method: strategy and learner, e.g. ``polyrl + ddpg``."""
        return f"{self.explorer} + {self.agent}"

    @property
    def run_id(self) -> str:
        """What the run is: a hash of its resolved config, seed included."""
        return run_id(self.config)

    @property
    def final_return(self) -> float:
        """The run's final score: the mean of its last ``final_evaluations`` evaluation
        returns, of every one where it has fewer (``averaged_evaluations`` says how many).
        With 1, the last evaluation's return, bit for bit."""
        return float(np.mean(self.eval_returns[-self.averaged_evaluations :]))

    @property
    def averaged_evaluations(self) -> int:
        """How many evaluations ``final_return`` averages: ``final_evaluations``, or all
        of the run's where it has fewer."""
        return min(self.final_evaluations, len(self.eval_returns))

    @property
    def last_evaluation(self) -> float:
        """The last evaluation's mean return, whatever the final score averages."""
        return float(self.eval_returns[-1])

    @property
    def max_return(self) -> float:
        return float(self.eval_returns.max())

    @property
    def budget(self) -> int:
        return int(self.eval_steps[-1])

    def exploration(self) -> dict[str, np.ndarray]:
        """The run's exploration arrays (empty where the run recorded none)."""
        if self._exploration is None:
            self._exploration = RunDirectory(self.path).read_exploration()
        return self._exploration


def final_score_text(final_evaluations: int) -> str:
    """What a report calls the final score of runs whose ``final_evaluations`` is this:
    "the last evaluation", "the mean of the last 3 evaluations"."""
    if final_evaluations == 1:
        return "the last evaluation"
    return f"the mean of the last {final_evaluations} evaluations"


def load_runs(
    paths: list[Path], final_evaluations: int = 1
) -> tuple[list[RunRecord], list[tuple[Path, str]]]:
    """Completed training runs under ``paths``, and (path, reason) for each one skipped;
    pure-exploration runs are not training runs (``exploration_runs`` reads them). Each
    run's final score is the mean of its last ``final_evaluations`` evaluations.

    Raises:
        ValueError: when no path exists, nothing readable was found, or
            ``final_evaluations`` is not an integer >= 1.
    """
    require_int_at_least("final_evaluations", final_evaluations, 1)
    missing = [str(p) for p in paths if not Path(p).exists()]
    if missing:
        raise ValueError(f"no such run or sweep directory: {', '.join(missing)}")
    runs, skipped, explorations = [], [], []
    for d in find_run_dirs(paths):
        if is_exploration_run(d):  # a strategy alone, read by the coverage sections
            explorations.append(d)
            continue
        record, reason = _read_run(d)
        if record is None:
            skipped.append((d, reason))
        else:
            record.final_evaluations = final_evaluations
            runs.append(record)
    if not runs:
        detail = "; ".join(f"{p}: {r}" for p, r in skipped) or "no run directories found"
        if explorations and not skipped:
            detail = (
                f"{len(explorations)} pure-exploration run(s) of polyrl explore and no "
                "training run; a report compares training runs, and reads exploration "
                "runs beside them for its coverage sections"
            )
        raise ValueError(f"nothing to report in {', '.join(map(str, paths))}: {detail}")
    return runs, skipped


def _read_run(d: Path) -> tuple[RunRecord | None, str]:
    """The run in ``d`` and "", or None and why it is skipped: a run's files may come from
    anyone, so whatever is wrong with one of them sets that run aside, naming the file."""
    run = RunDirectory(d)
    try:
        status = run.status()
    except ValueError as err:
        return None, str(err)
    if status is None:
        return None, "no status.json"
    if status.get("state") != "completed":
        return None, f"run {_unfinished(d, status.get('state'))}"
    if status.get("stopped"):  # its returns are of a shorter budget than its config's
        return None, f"stopped before its budget ({status['stopped']})"
    try:
        config = run.read_config()
        loop = config["loop"]
        identity = (str(loop["env"]), str(loop["explorer"]), str(loop["agent"]), int(loop["seed"]))
    except (ValueError, KeyError, TypeError) as err:
        return None, f"{d / 'config.json'} is corrupt ({type(err).__name__}: {err})"
    try:
        rows = list(csv.DictReader((d / "metrics.csv").read_text(encoding="utf-8").splitlines()))
        steps, returns, episodes, episode_return, best = _evaluations(rows)
    except (OSError, ValueError, KeyError, TypeError) as err:
        return None, f"{d / 'metrics.csv'} is unreadable ({type(err).__name__}: {err})"
    if not steps:
        return None, "no evaluation in metrics.csv"
    try:
        run.check_exploration()
    except (OSError, ValueError) as err:
        return None, f"exploration record unreadable ({err})"
    accounting = {c: _number(rows[-1].get(c)) for c in ACCOUNTING_COLUMNS}
    bonus_mean, bonus_share = bonus_figures(rows)
    env, explorer, agent, seed = identity
    return RunRecord(
        path=d,
        env=env,
        explorer=explorer,
        agent=agent,
        seed=seed,
        config=config,
        eval_steps=np.asarray(steps),
        eval_returns=np.asarray(returns),
        results=results_digest(rows),
        training_return=episode_return / episodes if episodes else math.nan,
        training_episodes=episodes,
        training_best=best,
        accounting=accounting,
        idle=tuple(idle_facts(accounting)),
        bonus_mean=bonus_mean,
        bonus_share=bonus_share,
        task=config_task(loop),
    ), ""


def bonus_figures(rows: list[dict[str, str]]) -> tuple[float | None, float | None]:
    """A reward bonus's mean per env step over ``rows`` (metrics.csv's) and its share of
    the reward learned from: sum of bonus / sum of (bonus + env reward), both per-step
    means summed over the rows that have them. Each row's means cover one block of equal
    size (a logging interval, a rollout), so summing them weighs every step alike.
    (None, None) where no row has a bonus; the share is None where that sum is not
    positive (an env whose rewards are negative: the share of a total below zero says
    nothing)."""
    means = ((_number(row.get("bonus_mean")), _number(row.get("reward_mean"))) for row in rows)
    pairs = [(b, r) for b, r in means if b is not None]
    if not pairs:
        return None, None
    bonus = float(np.mean([b for b, _ in pairs]))
    with_reward = [(b, r) for b, r in pairs if r is not None]
    total = sum(b + r for b, r in with_reward)
    share = sum(b for b, _ in with_reward) / total if with_reward and total > 0 else None
    return bonus, share


def _unfinished(d: Path, state: Any) -> str:
    """What an unfinished run's state means: one that says running with no live process
    holding its lock was killed (SIGKILL, a crash) and resumes from its checkpoint."""
    if state == "running" and not is_locked(d):
        return "interrupted (its process died while running; --resume continues it)"
    return str(state) if state is not None else "in an unknown state"


def _evaluations(
    rows: list[dict[str, str]],
) -> tuple[list[int], list[float], int, float, float]:
    """(evaluation steps, their returns, training episodes ended, their summed return, the
    highest of the rows' mean training returns, nan if none) from metrics.csv's rows;
    raises ValueError, naming the row, for a cell that is not a number and a row shorter
    than the header."""
    steps, returns = [], []
    episodes, episode_return, previous, best = 0, 0.0, 0, math.nan
    for line, row in enumerate(rows, start=2):
        if None in row.values():
            raise ValueError(f"row {line} has fewer cells than the header")
        try:
            value = row.get("eval_return", "")
            if value not in ("", "nan") and math.isfinite(float(value)):
                steps.append(int(float(row["env_step"])))
                returns.append(float(value))
            # A row's train_return is the mean over the episodes ended in its interval.
            count = int(float(row.get("episode") or previous))
            ended, previous = count - previous, count
            mean = row.get("train_return", "")
            if ended > 0 and mean not in ("", "nan"):
                episodes, episode_return = episodes + ended, episode_return + float(mean) * ended
                if math.isfinite(float(mean)) and (math.isnan(best) or float(mean) > best):
                    best = float(mean)
        except ValueError as err:
            raise ValueError(f"row {line}: {err}") from None
    return steps, returns, episodes, episode_return, best


def _number(cell: str | None) -> float | None:
    try:
        return float(cell) if cell not in (None, "") else None
    except ValueError:
        return None
