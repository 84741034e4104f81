"""The run directory: the unit of results, every file in it written atomically.

    config.json       the resolved configuration and the versions of the software
    metrics.csv       one row per logging interval (``METRICS_COLUMNS``)
    exploration.npz   actions and observations of exploration phases, for plots
    checkpoint.npz    what resuming needs (``polyrl.training.checkpoint``), without pickle
    status.json       running, completed, interrupted (by SIGINT or SIGTERM) or failed
                      (with the error and traceback)
    .lock             held by the process training the run (``polyrl.training.run_lock``)
    policy-final.*    the trained actor alone, .json + .msgpack (``polyrl.agents.policy_file``)
    policy-best.*     the same, at the best evaluation
    model.zip         an SB3 run's trained model
    evaluation.json   the last ``polyrl evaluate`` of the run
    stop-request.txt  a stop asked from outside (a tuner pruning the run), with its reason
    tensorboard/      TensorBoard events (``polyrl.training.tensorboard_events``)
    videos/           with capture_video: eval-step-N-episode-0.mp4, the first episode of
                      the evaluation at env step N (``polyrl.training.evaluation.films``)

Anything that trains, here or in a grid of runs, writes this format through
``RunDirectory``; reports read it back the same way.
"""

from __future__ import annotations

import csv
import io
import json
import math
import platform
import re
import shutil
import traceback
from collections.abc import Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from polyrl import atomic
from polyrl.bounded_read import npz_headers, read_npz
from polyrl.training.tensorboard_events import TensorBoardEvents
from polyrl.version import __version__

CONFIG, METRICS, EXPLORATION, CHECKPOINT, STATUS = (
    "config.json",
    "metrics.csv",
    "exploration.npz",
    "checkpoint.npz",
    "status.json",
)
# The pickled checkpoint of polyrl before checkpoint format 2: never read (resuming a run
# that has one is refused), but removed with the other run files.
LEGACY_CHECKPOINT = "checkpoint.pkl"
# A stop asked of the run from outside its process (``RunDirectory.request_stop``). Not a
# run file that clear() removes: a stop asked of a run not yet started holds at its start.
STOP_REQUEST = "stop-request.txt"
RUN_FILES = (
    CONFIG,
    METRICS,
    EXPLORATION,
    CHECKPOINT,
    LEGACY_CHECKPOINT,
    STATUS,
    # Written by other layers (polyrl.agents.policy_file.RUN_POLICIES,
    # polyrl.integrations.SB3_MODEL and EVALUATION_FILE); named here so that clear()
    # removes them too. tests/test_policy_file.py checks the names agree.
    "policy-final.json",
    "policy-final.msgpack",
    "policy-best.json",
    "policy-best.msgpack",
    "model.zip",
    "evaluation.json",
)
TENSORBOARD = "tensorboard"
# A temporary file of an atomic write (polyrl.atomic) or of an SB3 model's save.
_TEMPORARY = re.compile(r"\.[^/]+\.[0-9a-f]{16}\.tmp|\.model\.zip\.[^/]+\.zip")
EXPLORATION_PARTS = "exploration"  # a training run's exploration, in parts
VIDEOS = "videos"  # a run's filmed evaluation episodes
# The folders of a run, removed with its files.
_RUN_FOLDERS = (TENSORBOARD, EXPLORATION_PARTS, VIDEOS)
# An exploration row is one env step: its observation, action, 2-D position and counters,
# 1.5 kB for Humanoid's 348 observations; 8 KiB holds observations of about 2,000 floats.
EXPLORATION_ROW_CAP = 8 * 1024

METRICS_COLUMNS = (
    "env_step",  # env steps so far, every phase included
    "phase",  # explore, policy (Algorithm 1's phases), random or train (the plain loop's)
    "cycle",  # Algorithm 1's episodes (exploration + DDPG phase) completed; 0 otherwise
    "episode",  # training env episodes ended (terminated or truncated)
    "eval_return",  # mean return of the evaluation episodes at this step, if one ran
    "train_return",  # mean return of the training episodes ended in this interval
    "critic_loss",  # mean over the last block's updates
    "actor_loss",  # nan where only the critic was trained
    "sps",  # env steps per second over the interval, jit compilation and evaluation excluded
    "wall_time",  # seconds since the run first started, across resumes
    # A reward bonus's (VIME's, ``polyrl.integrations.sb3_vime``), its last rollout's; blank
    # where the run has none:
    "bonus_mean",  # mean η·(normalized IG) added to the rollout's rewards, reward units
    "reward_mean",  # the env's mean reward per step of those same transitions, reward units
    "bonus_normalizer",  # the mean of the queued IG medians the IG was divided by, nats
    "model_loss",  # the dynamics model's minibatch loss (negative ELBO) after training, nats
    "bonus_seconds",  # seconds the bonus cost per env step (collection, IG, training)
    # The accounting (``ACCOUNTING_COLUMNS``), cumulative since the run started:
    "actor_updates",  # actor gradient steps
    "critic_updates",  # critic gradient steps (Algorithm 1's exploration phase included)
    "first_actor_update",  # env steps taken when the first actor update ran; blank before
    "steps_explore",  # env steps in Algorithm 1's exploration phases
    "steps_policy",  # env steps in Algorithm 1's policy phases
    "steps_random",  # env steps of uniform random actions (the plain loop's random_steps)
    "steps_train",  # env steps of the plain loop's strategy
    "invalid_actions",  # episodes ended at an invalid action (a chain out of the box)
    "model_updates",  # Adam steps of a bonus's dynamics model (VIME's BNN); 0 without one
    # A strategy that hands over between its chain and the policy (the 2021 form): blank
    # for every other strategy.
    "steps_chain",  # env steps its chain acted (the rest of steps_train: the policy)
    "chain_exits",  # times its exit rule stopped a chain and handed over to the policy
)
ACCOUNTING_COLUMNS = METRICS_COLUMNS[METRICS_COLUMNS.index("actor_updates") :]
# The env-step phases, as the ``phase`` column and the steps_* columns name them.
PHASES = ("explore", "policy", "random", "train")
# Columns that measure the machine rather than the run: they differ between two runs of
# the same seed, everything else matches exactly.
TIMING_COLUMNS = ("sps", "wall_time", "bonus_seconds")
# Columns added after runs were first recorded, with the value a run writes that has
# nothing of theirs (no reward bonus, no dynamics model). A run's results leave such a
# cell out (``result_cells``), so that one run trained before the column existed and
# again after it is one result, as the digests and fingerprints of its rows say.
ABSENT_VALUES = {
    "bonus_mean": "", "reward_mean": "", "bonus_normalizer": "", "model_loss": "",
    "model_updates": "0", "steps_chain": "", "chain_exits": "",
}  # fmt: skip


def result_cells(row: Mapping[str, str]) -> dict[str, str]:
    """A metrics.csv row as its results: without the timing columns, and without the
    later columns at their absent values (``ABSENT_VALUES``)."""
    return {
        k: v
        for k, v in row.items()
        if k not in TIMING_COLUMNS and not (k in ABSENT_VALUES and v == ABSENT_VALUES[k])
    }


STATES = ("running", "completed", "interrupted", "failed")


def software_versions() -> dict[str, str]:
    """Versions of polyrl and what its results depend on."""
    versions = {"polyrl": __version__, "python": platform.python_version()}
    for package in ("jax", "jaxlib", "flax", "optax", "mujoco", "gymnasium", "numpy"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return versions


def format_value(value: Any) -> str:
    """A metrics cell: full precision for floats, empty for a missing value."""
    if value is None:
        return ""
    if isinstance(value, float | np.floating):
        return "nan" if math.isnan(value) else repr(float(value))
    return str(value)


class RunDirectory:
    """Reads and writes the files of one run directory at ``path``."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.rows: list[dict[str, str]] = []
        self._events: TensorBoardEvents | None = None  # opened with the first event
        self._purge_step: int | None = None  # set on resume (keep_metrics)

    @property
    def tensorboard(self) -> TensorBoardEvents:
        """The run's TensorBoard events, opened when first used."""
        if self._events is None:
            self._events = TensorBoardEvents(self.path / TENSORBOARD, self._purge_step)
            self._purge_step = None  # purged once, by the first writer after a resume
        return self._events

    def flush(self) -> None:
        """Push buffered TensorBoard events to disk (the other files are always on disk)."""
        if self._events is not None:
            self._events.flush()

    def close(self) -> None:
        if self._events is not None:
            self._events.close()
            self._events = None

    def file(self, name: str) -> Path:
        return self.path / name

    # --- status ---------------------------------------------------------------------------

    def request_stop(self, reason: str) -> None:
        """Ask the process training this run to stop it at its next evaluation or
        checkpoint (``stop_requested``): a sweep's worker then ends it as completed, with
        ``stopped`` saying ``reason`` (a tuner prunes a trial this way)."""
        atomic.write_text(self.file(STOP_REQUEST), reason)

    def stop_requested(self) -> str | None:
        """The reason of a stop asked for by ``request_stop``, or None where none was."""
        try:
            return self.file(STOP_REQUEST).read_text(encoding="utf-8").strip() or "stop requested"
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError):
            return "stop requested"  # a stop file that cannot be read still asks to stop

    def status(self) -> dict[str, Any] | None:
        """The contents of status.json, or None where there is none; raises ValueError,
        naming the file, where it is not a readable JSON object."""
        try:
            status = json.loads(self.file(STATUS).read_text(encoding="utf-8"))
        except FileNotFoundError:
            return None
        except (OSError, ValueError) as err:
            raise ValueError(f"{self.file(STATUS)} cannot be read: {err}") from None
        if not isinstance(status, dict):
            raise ValueError(f"{self.file(STATUS)} is not a JSON object: {type(status).__name__}")
        return status

    def write_status(self, state: str, **details: Any) -> None:
        """``state`` is one of ``STATES``; ``details`` such as env_step, error."""
        if state not in STATES:
            raise ValueError(f"status must be one of {', '.join(STATES)}, got {state!r}")
        atomic.write_json(self.file(STATUS), {"state": state, **details})

    def write_failure(self, err: BaseException, **details: Any) -> None:
        """Status ``failed``, with ``err`` as one line and its full traceback."""
        self.write_status(
            "failed",
            **details,
            error=f"{type(err).__name__}: {err}",
            traceback="".join(traceback.format_exception(err)),
        )

    def holds_run_files(self) -> bool:
        return any(self.file(name).exists() for name in (*RUN_FILES, *_RUN_FOLDERS))

    def clear(self) -> None:
        """Remove this directory's run files (and only those), and the temporary files a
        killed writer left of them."""
        self.remove_temporaries()
        for name in RUN_FILES:
            self.file(name).unlink(missing_ok=True)
        for name in _RUN_FOLDERS:
            shutil.rmtree(self.file(name), ignore_errors=True)

    def remove_temporaries(self) -> None:
        """Remove what writers killed mid-write left beside the run's files and parts: the
        temporary files of ``polyrl.atomic`` (``.NAME.<16 hex>.tmp``) and of an SB3 model's
        save (``.model.zip.*.zip``). Only the process holding the run's lock writes here,
        so none of them is being written."""
        for folder in (self.path, *(self.file(name) for name in (EXPLORATION_PARTS, VIDEOS))):
            if folder.is_dir():
                for path in folder.iterdir():
                    if _TEMPORARY.fullmatch(path.name) and path.is_file():
                        path.unlink(missing_ok=True)

    def video(self, env_step: int) -> Path:
        """Where the first episode of the evaluation at ``env_step`` is filmed."""
        return self.file(VIDEOS) / f"eval-step-{env_step}-episode-0.mp4"

    # --- config ---------------------------------------------------------------------------

    def write_config(
        self, config: dict[str, Any], observation: Sequence[Sequence[Any]] | None = None
    ) -> None:
        """config.json: the resolved ``config``, the software's versions and, for a task
        observed as a Dict, ``observation``: how its parts were laid flat, (key, size) in
        order (``polyrl.envs.flat_observation``)."""
        data: dict[str, Any] = {"config": config, "versions": software_versions()}
        if observation is not None:
            data["observation"] = {"flattened_dict": [[k, n] for k, n in observation]}
        atomic.write_json(self.file(CONFIG), data)

    def observation_layout(self) -> tuple[tuple[str, int], ...] | None:
        """How the run's task's Dict observations were laid flat (``write_config``'s
        ``observation``), None for a Box task; a malformed entry is a ValueError."""
        try:
            data = json.loads(self.file(CONFIG).read_text(encoding="utf-8"))
            entry = data.get("observation")
            if entry is None:
                return None
            return tuple((str(k), int(n)) for k, n in entry["flattened_dict"])
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
            raise ValueError(
                f"{self.file(CONFIG)} has a corrupt observation entry: {err}"
            ) from None

    def read_config(self) -> dict[str, Any]:
        """The resolved config a run was started with."""
        try:
            data = json.loads(self.file(CONFIG).read_text(encoding="utf-8"))
            return data["config"]
        except FileNotFoundError:
            raise ValueError(f"{self.path} is not a run directory: it has no {CONFIG}") from None
        except (OSError, ValueError, KeyError, TypeError) as err:
            raise ValueError(f"{self.file(CONFIG)} is corrupt: {err}") from None

    # --- metrics --------------------------------------------------------------------------

    def append_metrics(self, row: dict[str, Any]) -> None:
        """Add one row (keys from ``METRICS_COLUMNS``) and rewrite metrics.csv atomically."""
        self.rows.append({c: format_value(row.get(c)) for c in METRICS_COLUMNS})
        self._write_metrics()
        self.tensorboard.write(self.rows[-1])

    def _write_metrics(self) -> None:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=METRICS_COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(self.rows)
        atomic.write_text(self.file(METRICS), buf.getvalue())

    def read_metrics(self) -> list[dict[str, str]]:
        """The rows of metrics.csv as strings (an empty list where there is none)."""
        try:
            text = self.file(METRICS).read_text(encoding="utf-8")
        except FileNotFoundError:
            return []
        except (OSError, UnicodeDecodeError) as err:
            raise ValueError(f"{self.file(METRICS)} cannot be read as UTF-8 text: {err}") from None
        try:
            return list(csv.DictReader(io.StringIO(text)))
        except csv.Error as err:  # a NUL byte, a field over csv's size limit
            raise ValueError(f"{self.file(METRICS)} is not a CSV file: {err}") from None

    def logged_step(self) -> int | None:
        """The env step of metrics.csv's last row, read from the file's end alone (a
        sweep's progress polls it), or None where there is no row or it cannot be read."""
        try:
            with open(self.file(METRICS), "rb") as f:
                size = f.seek(0, io.SEEK_END)
                f.seek(max(0, size - 4096))
                last = f.read().rstrip(b"\n").rsplit(b"\n", 1)[-1]
            step = last.split(b",", 1)[0]
            return int(step) if step.isdigit() else None
        except (OSError, ValueError):
            return None

    def keep_metrics(self, n_rows: int) -> None:
        """Resume: keep the first ``n_rows`` rows (those a checkpoint accounts for)."""
        rows = self.read_metrics()
        if len(rows) < n_rows:
            raise ValueError(
                f"{self.file(METRICS)} has {len(rows)} rows but the checkpoint expects "
                f"at least {n_rows}: the run directory does not match its checkpoint"
            )
        # Rows past the checkpoint (a killed run's, or a cut-off last line) are dropped; a
        # damaged row the checkpoint accounts for cannot be written again, so it is refused.
        for i, row in enumerate(rows[:n_rows]):
            if None in row or None in row.values() or not row["env_step"].isdigit():
                raise ValueError(
                    f"{self.file(METRICS)} is damaged at row {i + 1}, one of the {n_rows} "
                    f"its checkpoint accounts for; restore it from a copy, or delete "
                    f"{self.file(CHECKPOINT)} and resume to restart the run from the beginning"
                )
        self.rows = [{c: row.get(c, "") for c in METRICS_COLUMNS} for row in rows[:n_rows]]
        if n_rows:
            self._write_metrics()
        else:
            self.file(METRICS).unlink(missing_ok=True)
        # Events the killed process wrote after the kept rows are hidden from TensorBoard.
        self._purge_step = int(self.rows[-1]["env_step"]) + 1 if self.rows else 0

    # --- exploration data -----------------------------------------------------------------

    def write_exploration(self, **arrays: np.ndarray) -> None:
        """exploration.npz, all at once (``polyrl explore``)."""
        atomic.save_npz(self.file(EXPLORATION), **arrays)

    def append_exploration(self, part: int, **arrays: np.ndarray) -> None:
        """Exploration recorded since the last part, as part ``part`` of exploration/: a
        training run writes only what is new at each checkpoint, never the whole record."""
        atomic.save_npz(self.file(EXPLORATION_PARTS) / f"part-{part:05d}.npz", **arrays)

    def keep_exploration(self, parts: int) -> None:
        """Resume: keep the first ``parts`` parts (those a checkpoint accounts for)."""
        for path in self._exploration_parts()[parts:]:
            path.unlink()

    def read_exploration(self) -> dict[str, np.ndarray]:
        """The run's exploration arrays: exploration.npz, or the parts joined in order
        (empty where the run recorded none), once ``check_exploration`` has passed."""
        budget = self.check_exploration()
        chunks = [read_npz(path, budget) for path in self._exploration_files()]
        if not chunks:
            return {}
        return {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}

    def check_exploration(self) -> int:
        """Check the exploration record from its archives' headers alone: every part holds
        the same arrays (names, dtypes, sizes past the first axis, rows alike within a
        part) and all together fit the run's budget (``EXPLORATION_ROW_CAP`` a step).
        Returns the budget, in bytes.

        Raises:
            ValueError: one line naming the file and the array, for anything else.
        """
        total = budget = self._exploration_budget()
        first: dict[str, tuple[tuple[int, ...], np.dtype]] | None = None
        for path in self._exploration_files():
            headers = npz_headers(path, budget)
            rows = {shape[0] if shape else None for shape, _ in headers.values()}
            kinds = {k: (shape[1:], dtype) for k, (shape, dtype) in headers.items()}
            if len(rows) > 1 or None in rows:
                raise ValueError(f"{path}: its arrays do not have one row per step each")
            if first is not None and kinds != first:
                raise ValueError(f"{path} holds other arrays than the record's first part")
            first = kinds
            budget -= sum(int(np.prod(s)) * d.itemsize for s, d in headers.values())
        return total

    def _exploration_files(self) -> list[Path]:
        if self.file(EXPLORATION).exists():
            return [self.file(EXPLORATION)]
        return self._exploration_parts()

    def _exploration_budget(self) -> int:
        """The most bytes a run's exploration record may hold: one row of at most
        ``EXPLORATION_ROW_CAP`` per env step of the run's config."""
        config = self.read_config()
        steps = config.get("loop", config).get("steps") if isinstance(config, dict) else None
        if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
            raise ValueError(f"{self.file(CONFIG)} gives no number of steps: {steps!r}")
        return steps * EXPLORATION_ROW_CAP

    def _exploration_parts(self) -> list[Path]:
        return sorted(self.file(EXPLORATION_PARTS).glob("part-*.npz"))
