"""Reading pure-exploration runs back (``polyrl explore``; a study's coverage runs): one
strategy alone on one task, for the report's state-coverage sections."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from polyrl.explore.trace import ExplorationTrace
from polyrl.reporting.run_dirs import find_run_dirs
from polyrl.reporting.task_labels import config_task
from polyrl.settings.explore_config import EXPLORE_COMMAND
from polyrl.training.run_dir import RunDirectory


@dataclass(frozen=True)
class ExplorationRecord:
    """One completed pure-exploration run.

    Attributes:
        path: its run directory.
        env, explorer: the task and the strategy.
        params: the strategy's parameters, as its config.json holds them.
        steps, seed: how many env steps it took, on which run seed's streams.
        trace: what the env saw.
        task: the task as the report groups and names it (``reporting.task_labels``):
            ``env`` with the run's env kwargs and wrappers, where it gives any.
    """

    path: Path
    env: str
    explorer: str
    params: dict[str, Any]
    steps: int
    seed: int
    trace: ExplorationTrace
    task: str = ""

    def __post_init__(self) -> None:
        if not self.task:
            object.__setattr__(self, "task", self.env)

    @property
    def setting(self) -> tuple[str, str, str]:
        """(task, strategy, its parameters as canonical JSON): what it measured, so that
        the seeds of one setting are found together and matched to training runs."""
        return self.task, self.explorer, params_key(self.params)


def params_key(params: dict[str, Any]) -> str:
    """A strategy's parameters as canonical JSON, to match settings by."""
    return json.dumps(params, sort_keys=True)


def is_exploration_run(path: Path) -> bool:
    """Whether ``path`` holds a pure-exploration run (not a training run)."""
    try:
        config = json.loads((path / "config.json").read_text(encoding="utf-8"))["config"]
    except (OSError, ValueError, KeyError, TypeError):
        return False
    return isinstance(config, dict) and config.get("command") == EXPLORE_COMMAND


def read_exploration_run(path: Path) -> ExplorationRecord | None:
    """The completed exploration run in ``path``; None where it has not completed.

    Raises:
        ValueError: naming the file, where one of its files cannot be read.
    """
    run_dir = RunDirectory(path)
    status = run_dir.status() or {}
    if status.get("state") != "completed":
        return None
    config = run_dir.read_config()
    data = run_dir.read_exploration()
    try:
        trace = ExplorationTrace(
            data["actions"], data["states"], data["positions"], data["episode_start"]
        )
        return ExplorationRecord(
            path, config["env"], config["explorer"], dict(config.get("explorer_params", {})),
            int(config["steps"]), int(config.get("seed", 0)), trace, config_task(config),
        )  # fmt: skip
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{path}: its config.json or exploration.npz is corrupt ({err})") from None


def load_exploration_runs(
    paths: list[Path], skipped: list[tuple[Path, str]] | None = None
) -> list[ExplorationRecord]:
    """The completed pure-exploration runs under ``paths`` (run or sweep directories), in
    the order ``find_run_dirs`` finds them; one whose files cannot be read is left out, and
    added to ``skipped`` as (path, reason) where that is given."""
    records = []
    for d in find_run_dirs(paths):
        if not is_exploration_run(d):
            continue
        try:
            record = read_exploration_run(d)
        except ValueError as err:
            if skipped is not None:
                skipped.append((d, str(err)))
            continue
        if record is not None:
            records.append(record)
    return records
