"""The sweep directory: the manifest of runs and each run's state on disk.

    SWEEP_DIR/manifest.json          run name -> grid point and resolved config
    SWEEP_DIR/runs/NAME/             one run directory per point (polyrl.training.run_dir)
    SWEEP_DIR/runs/NAME/.lock        held (flock) by the process running that run

The state of a run is read from its files, never kept in memory only, so a sweep killed
at any moment is picked up where it stood:

- ``pending``: no status yet;
- ``running``: its lock is held by a live process;
- ``interrupted``: stopped by SIGINT or SIGTERM (its status says so), or says running
  but nobody holds its lock (the process died); a rerun resumes it;
- ``completed`` / ``failed``: as its status.json says.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from polyrl import atomic
from polyrl.experiments.grid import RunPoint
from polyrl.settings import TrainConfig
from polyrl.settings.explore_config import ExploreConfig
from polyrl.training.run_dir import RunDirectory
from polyrl.training.run_lock import is_locked

MANIFEST = "manifest.json"
EXPLORE = "explore"  # a manifest entry's kind: a coverage run, one strategy alone
RUN_STATES = ("pending", "running", "interrupted", "completed", "failed")


@dataclass(frozen=True)
class RunState:
    name: str
    state: str
    env_step: int | None  # the status's: the last checkpoint of a running run
    last_eval: float | None
    error: str | None
    logged_step: int | None = None  # a running run's last metrics row: how far it trained


class SweepStore:
    """Reads and writes one sweep directory."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def run_path(self, name: str) -> Path:
        return self.path / "runs" / name

    # --- manifest -------------------------------------------------------------------------

    def manifest(self) -> dict[str, Any]:
        """The manifest, or an empty one where the sweep has not started."""
        try:
            return json.loads((self.path / MANIFEST).read_text(encoding="utf-8"))
        except FileNotFoundError:
            return {"runs": {}}
        except (OSError, ValueError) as err:
            raise ValueError(f"{self.path / MANIFEST} cannot be read: {err}") from None

    def record(
        self, runs: list[RunPoint], sweep_file: Path, track: dict[str, Any] | None = None
    ) -> None:
        """Add ``runs`` to the manifest; a name already there must have the same config.
        ``track`` (a sweep file's ``[track]`` table, its group defaulting to the file's
        name) is kept for the workers, which track every run with it."""
        manifest = self.manifest()
        entries = manifest.setdefault("runs", {})
        for run in runs:
            entry = {"point": run.point, "config": run.config.to_dict()}
            if isinstance(run.config, ExploreConfig):  # a study's coverage run
                entry["kind"] = EXPLORE
            old = entries.get(run.name)
            if old is not None and old["config"] != entry["config"]:
                raise ValueError(
                    f"run {run.name!r} already exists in {self.path} with another config; "
                    "use a new sweep directory for a changed sweep"
                )
            entries[run.name] = entry
        manifest["sweep_file"] = str(sweep_file)
        if track is not None:
            manifest["track"] = {"group": Path(sweep_file).stem, **track}
        else:
            manifest.pop("track", None)
        atomic.write_json(self.path / MANIFEST, manifest)

    def tracking(self) -> Any:
        """The ``Tracking`` of the sweep's runs, None where its file has no [track]."""
        table = self.manifest().get("track")
        if table is None:
            return None
        from polyrl.integrations.wandb_tracking import Tracking

        return Tracking.from_table(table, str(self.path / MANIFEST))

    def names(self) -> list[str]:
        return list(self.manifest().get("runs", {}))

    def config_of(self, name: str) -> dict[str, Any]:
        """Run ``name``'s config as the manifest holds it (``to_dict()``)."""
        return self._entry(name)["config"]

    def config(self, name: str) -> TrainConfig | ExploreConfig:
        """Run ``name``'s config, rebuilt and validated: a training run's, or a study's
        coverage run's (pure exploration)."""
        entry = self._entry(name)
        if entry.get("kind") == EXPLORE:
            return ExploreConfig.from_dict(entry["config"])
        return TrainConfig.from_dict(entry["config"])

    def _entry(self, name: str) -> dict[str, Any]:
        try:
            return self.manifest()["runs"][name]
        except KeyError:
            raise ValueError(f"no run {name!r} in {self.path / MANIFEST}") from None

    # --- run states -----------------------------------------------------------------------

    def state(self, name: str) -> RunState:
        run_dir = RunDirectory(self.run_path(name))
        try:
            status = run_dir.status() or {}
        except ValueError:
            status = {}
        state = status.get("state")
        if state in ("completed", "failed"):
            kind = state
        elif self.is_locked(name):
            kind = "running"
        elif state in ("running", "interrupted"):
            kind = "interrupted"
        else:
            kind = "pending"
        return RunState(
            name=name,
            state=kind,
            env_step=status.get("env_step"),
            last_eval=status.get("last_eval"),  # published by the run
            error=status.get("error"),
            # The end of its metrics.csv: the status moves at checkpoints only.
            logged_step=run_dir.logged_step() if kind == "running" else None,
        )

    def states(self, names: list[str] | None = None) -> list[RunState]:
        """The state of each run (of ``names``; by default every run of the manifest)."""
        return [self.state(n) for n in (self.names() if names is None else names)]

    def is_locked(self, name: str) -> bool:
        """Whether a live process holds this run's lock."""
        return is_locked(self.run_path(name))
