"""Which runs reached their task's goal, and what a tie is, for a report's comparisons.

A task's success threshold (``polyrl.envs.SuccessThreshold``) comes from polyrl's
catalogue (``polyrl.envs.success_threshold``: the sparse tasks, the maze and the room,
gymnasium-robotics' mazes) or is given to the report (``polyrl report
--success-threshold TASK=VALUE``, ``polyrl.report(..., success_thresholds=...)``), which
takes the catalogue's place. A threshold judges runs; it changes nothing a run does, so it
enters where the report does, not a run's settings (whose hash names the run).

A run reached the threshold at its final evaluation when its final evaluation return (the
mean over the evaluation's episodes) reached it, and in training when one of its
metrics.csv rows' training return (the mean over the episodes ended in that logging
interval) did. On a task that pays only on success (rewards 0 or 1, the catalogue's
"return > 0"), a mean above 0 is an episode rewarded, so both counts are exact there; with
a given "return ≥ VALUE" threshold, an interval's mean can miss an episode that reached it,
so the training count is a lower bound.

A pair of runs whose final returns differ by at most the task's tolerance,
``RELATIVE_TOLERANCE`` times the range of final returns over every compared run on the task
(what min-max normalization divides by, so that the tolerance is the same 1e-6 on a
suite's normalized scores), is a tie: a difference of one part in a million of the spread
is rounding, not a better policy, and on a dense task it leaves rliable's estimate as it
is.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from polyrl.envs.catalog import SuccessThreshold, success_threshold
from polyrl.reporting.run_records import RunRecord

RELATIVE_TOLERANCE = 1e-6


def parse_success_thresholds(items: list[str] | None) -> dict[str, float]:
    """``["TASK=VALUE", ...]`` as {task: value}; raises ValueError naming a malformed one."""
    given: dict[str, float] = {}
    for item in items or []:
        task, sep, value = item.rpartition("=")
        try:
            number = float(value)
        except ValueError:
            number = float("nan")
        if not sep or not task or not np.isfinite(number):
            raise ValueError(
                f"--success-threshold takes TASK=VALUE with a finite number (e.g. "
                f"Hopper-v5=1000), got {item!r}"
            )
        if task in given and given[task] != number:
            raise ValueError(f"--success-threshold gives {task} twice: {given[task]:g}, {number:g}")
        given[task] = number
    return given


def task_thresholds(
    by_task: Mapping[str, list[RunRecord]], given: Mapping[str, float] | None = None
) -> dict[str, SuccessThreshold | None]:
    """Each task's success threshold: the one given, else the catalogue's where every run
    of the task has it (a run with wrappers or a dense reward_type has none), else None.

    ``by_task`` is keyed by the report's task labels (``reporting.task_labels``: the env
    id, with its env kwargs and wrappers where runs give any). A threshold is given for a
    label, or for an env id, which gives it to every task on that env; a label's own
    wins over its env id's.

    Raises:
        ValueError: for a threshold given for a task with no run in the report.
    """
    given = dict(given or {})
    envs = {runs[0].env for runs in by_task.values() if runs}
    unknown = sorted(set(given) - set(by_task) - envs)
    if unknown:
        raise ValueError(
            f"a success threshold is given for {', '.join(unknown)}, which no run of the "
            f"report is on; its tasks: {', '.join(sorted(set(by_task) | envs))}"
        )
    out: dict[str, SuccessThreshold | None] = {}
    for task, runs in by_task.items():
        value = given.get(task, given.get(runs[0].env) if runs else None)
        if value is not None:
            out[task] = SuccessThreshold(value, strict=False, why="given to the report")
            continue
        found = {_catalogue_threshold(r) for r in runs}
        out[task] = found.pop() if len(found) == 1 else None
    return out


def _catalogue_threshold(run: RunRecord) -> SuccessThreshold | None:
    loop = run.config.get("loop", {}) if isinstance(run.config, dict) else {}
    return success_threshold(run.env, loop.get("env_kwargs") or {}, loop.get("wrappers") or ())


def failed(runs: list[RunRecord], threshold: SuccessThreshold | None) -> np.ndarray | None:
    """Whether each of ``runs`` ended short of ``threshold`` at its final evaluation; None
    where there is no threshold."""
    if threshold is None:
        return None
    return ~threshold.reached([r.final_return for r in runs])


def reached_counts(
    runs: list[RunRecord], threshold: SuccessThreshold | None
) -> tuple[int, int] | None:
    """(runs that reached ``threshold`` at the final evaluation, runs that reached it in
    training), None where there is no threshold."""
    if threshold is None:
        return None
    final = threshold.reached([r.final_return for r in runs])
    training = threshold.reached([r.training_best for r in runs])
    return int(np.count_nonzero(final)), int(np.count_nonzero(training))


def tolerance(runs: list[RunRecord]) -> float:
    """A task's tie tolerance: ``RELATIVE_TOLERANCE`` times the range of ``runs``' final
    returns (0 where there are none, or all are equal)."""
    finals = [r.final_return for r in runs]
    return RELATIVE_TOLERANCE * (max(finals) - min(finals)) if finals else 0.0


BOTH_FAIL = "both fail on every seed"


def marked_p(estimate: float, pairs: int, both: int) -> str:
    """P(X > Y) as a report's table shows it, marked where every pair of runs both failed
    (it is then 0.5 exactly: no method did anything the other did not)."""
    return f"{estimate:.2f}" + (f" ({BOTH_FAIL})" if pairs and both == pairs else "")
