"""Weights & Biases tracking of a run: what TensorBoard gets, W&B gets.

``polyrl train --track`` (``polyrl.train(..., track=Tracking(...))``) opens a W&B run
around the training run with wandb's own ``sync_tensorboard``: every event the run writes
to its TensorBoard folder (each metrics row, training episode, evaluation and its spread,
the settings text and hparams) reaches W&B's history as it is written, so the two never
disagree and polyrl logs each number once. The W&B run's config is the run's resolved
config; its id is derived from the run directory's absolute path, so ``--resume`` of a
tracked run continues the same W&B run.

A config file's ``[track]`` table (project, entity, group, tags) tracks its run as
``--track`` does, and a sweep file's tracks every run of the sweep, grouped under the
sweep file's name unless it names a group.

wandb's own environment variables apply: ``WANDB_MODE=offline`` writes the run under
``WANDB_DIR`` (default ``./wandb``) for a later ``wandb sync``, with no account or
network. wandb is an optional dependency (``pip install "polyrl[track]"``), imported only
for tracked runs.
"""

from __future__ import annotations

import contextlib
import hashlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from polyrl.checks import unknown_name_message

# The keys of a [track] table: Tracking's fields.
TRACK_KEYS = ("project", "entity", "group", "tags")


@dataclass(frozen=True)
class Tracking:
    """Where a tracked run goes in W&B.

    Attributes:
        project: the W&B project (W&B's default where None: ``WANDB_PROJECT`` or
            "uncategorized").
        entity: the user or team (the account's default where None).
        group: a group to gather runs under, such as a sweep's or a study's name.
        tags: tags of the run.
    """

    project: str | None = None
    entity: str | None = None
    group: str | None = None
    tags: tuple[str, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        for name in ("project", "entity", "group"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or not value.strip()):
                raise ValueError(f"track {name} must be a non-empty string, got {value!r}")
        tags = self.tags
        if isinstance(tags, str) or not all(isinstance(t, str) and t.strip() for t in tags):
            raise ValueError(f"track tags must be a list of non-empty strings, got {tags!r}")
        object.__setattr__(self, "tags", tuple(tags))

    @classmethod
    def from_table(cls, table: Any, where: str) -> Tracking:
        """The ``[track]`` table of a config or sweep file (project, entity, group, tags),
        each key checked; ``where`` names the file in errors (ValueError)."""
        if not isinstance(table, dict):
            raise ValueError(f"{where}: [track] must be a table, got {table!r}")
        for key in table:
            if key not in TRACK_KEYS:
                raise ValueError(
                    f"{where}: " + unknown_name_message("[track] key", key, TRACK_KEYS)
                )
        values = dict(table)
        tags = values.pop("tags", ())
        if not isinstance(tags, list | tuple):
            raise ValueError(f"{where}: [track] tags must be a list of strings, got {tags!r}")
        try:
            return cls(**values, tags=tuple(tags))
        except ValueError as err:
            raise ValueError(f"{where}: {err}") from None


def run_id(run_dir: str | Path) -> str:
    """The W&B run id of the run directory ``run_dir``: the same directory, the same id."""
    return hashlib.sha256(str(Path(run_dir).resolve()).encode()).hexdigest()[:16]


@contextlib.contextmanager
def tracked(
    tracking: Tracking | None, run_dir: str | Path, config: dict[str, Any]
) -> Iterator[None]:
    """A W&B run open around the block where ``tracking`` is given, else nothing.

    Raises ValueError, before the block, where wandb is not installed.
    """
    if tracking is None:
        yield
        return
    try:
        import wandb
    except ImportError:
        raise ValueError(
            'tracking needs wandb: pip install "polyrl[track]" (or pip install wandb)'
        ) from None
    run = wandb.init(
        project=tracking.project,
        entity=tracking.entity,
        group=tracking.group,
        tags=list(tracking.tags),
        name=Path(run_dir).name,
        id=run_id(run_dir),
        resume="allow",
        config=config,
        sync_tensorboard=True,  # the run's TensorBoard events, as written
    )
    try:
        yield
    except BaseException:
        run.finish(exit_code=1)
        raise
    run.finish()
